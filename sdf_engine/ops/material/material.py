"""Material: gives its subtree a surface. Inner materials win over outer ones, so a Material
node over a group colours only the bodies that have none yet. The distance passes through."""

from ...registry import COLOR, FLOAT, Kind, Param, op


@op(
    id="material",
    kind=Kind.MATERIAL,
    label="Material",
    category="Material",
    icon='MATERIAL',
    inputs=("shape",),
    params=[
        Param("base_color", COLOR, (0.8, 0.8, 0.8), min=0.0, subtype='COLOR'),
        Param("metallic", FLOAT, 0.0, min=0.0, max=1.0, subtype='FACTOR'),
        Param("roughness", FLOAT, 0.5, min=0.0, max=1.0, subtype='FACTOR'),
        Param(
            "reflectivity",
            FLOAT,
            0.0,
            min=0.0,
            max=1.0,
            subtype='FACTOR',
            description="Mirror reflection: the share of light that follows the reflected ray",
        ),
    ],
    glsl_name="opMaterial",
    glsl="""
SdfMaterial opMaterial(vec3 base_color, float metallic, float roughness, float reflectivity) {
    return SdfMaterial(base_color, metallic, roughness, reflectivity);
}""",
)
def op_material(base_color, metallic, roughness, reflectivity):
    return {
        "base_color": tuple(base_color),
        "metallic": metallic,
        "roughness": roughness,
        "reflectivity": reflectivity,
    }
