"""Material Info: the values of a Blender material's Principled BSDF (unlinked inputs only),
to link into a Material node, so artists reuse the materials they already have."""

from ...registry import BLEND_MATERIAL, COLOR, FLOAT, Kind, Param, op

# Output -> the Principled BSDF input it reads (names as in Blender 4.x and 5.x).
INPUTS = {
    "base_color": "Base Color",
    "metallic": "Metallic",
    "roughness": "Roughness",
    "specular": "Specular IOR Level",
    "transmission": "Transmission Weight",
    "ior": "IOR",
    "emission": "Emission Color",
    "emission_strength": "Emission Strength",
}


def _principled(material):
    tree = material.node_tree if material is not None else None
    for node in tree.nodes if tree is not None else ():
        if node.type == 'BSDF_PRINCIPLED':
            return node
    return None


@op(
    id="material_info",
    kind=Kind.INPUT,
    label="Material Info",
    category="Input",
    icon='MATERIAL',
    params=[Param("material", BLEND_MATERIAL, None)],
    outputs=(
        ("base_color", COLOR),
        ("metallic", FLOAT),
        ("roughness", FLOAT),
        ("specular", FLOAT),
        ("transmission", FLOAT),
        ("ior", FLOAT),
        ("emission", COLOR),
        ("emission_strength", FLOAT),
    ),
)
def input_material_info(params, scene):
    material = params["material"]
    if material is None:
        raise ValueError("no material is chosen")
    bsdf = _principled(material)
    if bsdf is None:  # no Principled BSDF: its viewport colour, as Blender's Solid mode shows it
        color = tuple(material.diffuse_color[:3])
        return {
            "base_color": color,
            "metallic": material.metallic,
            "roughness": material.roughness,
            "specular": 0.5,
            "transmission": 0.0,
            "ior": 1.5,
            "emission": (0.0, 0.0, 0.0),
            "emission_strength": 0.0,
        }
    values = {}
    for name, socket_name in INPUTS.items():
        socket = bsdf.inputs.get(socket_name)
        value = socket.default_value if socket is not None else 0.0
        values[name] = tuple(value[:3]) if hasattr(value, "__len__") else float(value)
    return values
