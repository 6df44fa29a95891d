"""Material: gives its subtree a surface: its own values, or a Blender material's node tree
(Blender Material; shading/ compiles it, and the values here are then not used). Inner
materials win over outer ones, so a Material node over a group colours only the bodies that
have none yet. The distance passes through.
The colour can vary over space (checker, gradient along Z, noise), measured in world space or
in the space of the material node's point (put the node under a Transform: object space)."""

import numpy as np

from ...noise import fbm
from ...registry import BOOL, COLOR, FLOAT, INT, SURFACE, Kind, Param, op
from .._np import vec

PATTERNS = (
    ('NONE', "Plain", "One colour"),
    ('CHECKER', "Checker", "Alternating cubes of the two colours, Pattern Scale wide"),
    ('GRADIENT', "Gradient", "From Base Color at -Pattern Scale to Color 2 at +Pattern Scale on Z"),
    ('NOISE', "Noise", "Fractal noise between the two colours, features Pattern Scale wide"),
)


@op(
    id="material",
    kind=Kind.MATERIAL,
    label="Material",
    category="Material",
    cost=0.0,  # the distance passes through
    icon='MATERIAL',
    inputs=("shape",),
    params=[
        Param(
            "blender_material",
            SURFACE,
            None,
            description="A material of Blender's Shader Editor: its nodes shade the bodies "
            "(the values below are then not used)",
        ),
        Param("base_color", COLOR, (0.8, 0.8, 0.8), min=0.0, subtype='COLOR'),
        Param("pattern", INT, 0, min=0, max=len(PATTERNS) - 1, items=PATTERNS),
        Param("color_2", COLOR, (0.2, 0.2, 0.2), min=0.0, subtype='COLOR', label="Color 2"),
        Param("pattern_scale", FLOAT, 0.5, min=1e-4, subtype='DISTANCE'),
        Param(
            "object_space",
            BOOL,
            True,
            description="Measure the pattern at the point this node sees (under a Transform: "
            "the body's own space) instead of in world space",
        ),
        Param("metallic", FLOAT, 0.0, min=0.0, max=1.0, subtype='FACTOR'),
        Param("roughness", FLOAT, 0.5, min=0.0, max=1.0, subtype='FACTOR'),
        Param(
            "specular",
            FLOAT,
            0.5,
            min=0.0,
            max=1.0,
            subtype='FACTOR',
            description="Reflectance at normal incidence of non-metals, as Blender's Specular "
            "IOR Level: 0.5 is 4%",
        ),
        Param(
            "reflectivity",
            FLOAT,
            0.0,
            min=0.0,
            max=1.0,
            subtype='FACTOR',
            description="Mirror reflection: the share of light that follows the reflected ray "
            "(Direct integrator; Path Tracing reflects by Roughness and Specular)",
        ),
        Param(
            "transmission",
            FLOAT,
            0.0,
            min=0.0,
            max=1.0,
            subtype='FACTOR',
            description="Share of the non-metallic part that is glass: light refracts through "
            "the body, as Principled BSDF's Transmission Weight",
        ),
        Param(
            "ior",
            FLOAT,
            1.5,
            min=1.0,
            max=10.0,
            label="IOR",
            description="Index of refraction of the body (glass 1.5, water 1.33, diamond 2.42)",
        ),
        Param("emission", COLOR, (0.0, 0.0, 0.0), min=0.0, subtype='COLOR'),
        Param("emission_strength", FLOAT, 0.0, min=0.0),
    ],
    glsl_name="opMaterial",
    glsl="""
SdfMaterial opMaterial(vec3 p, vec3 q, vec3 base_color, int pattern, vec3 color_2,
                       float pattern_scale, bool object_space, float metallic, float roughness,
                       float specular, float reflectivity, float transmission, float ior,
                       vec3 emission, float emission_strength) {
    vec3 x = (object_space ? q : p) / max(pattern_scale, 1e-4);
    float t = 0.0;
    if (pattern == 1) {
        vec3 cell = floor(x);
        t = mod(cell.x + cell.y + cell.z, 2.0);
    } else if (pattern == 2) {
        t = clamp(0.5 * x.z + 0.5, 0.0, 1.0);
    } else if (pattern == 3) {
        t = clamp(0.5 + 0.5 * sdf_fbm(x, 4), 0.0, 1.0);
    }
    return sdf_material(mix(base_color, color_2, t), metallic, roughness, specular, reflectivity,
                        transmission, ior, emission * emission_strength);
}""",
)
def op_material(
    p,
    q,
    base_color,
    pattern,
    color_2,
    pattern_scale,
    object_space,
    metallic,
    roughness,
    specular,
    reflectivity,
    transmission,
    ior,
    emission,
    emission_strength,
):
    x = (q if object_space else p) / max(pattern_scale, 1e-4)
    t = np.zeros(len(x))
    if pattern == 1:
        t = np.mod(np.floor(x).sum(axis=-1), 2.0)
    elif pattern == 2:
        t = np.clip(0.5 * x[:, 2] + 0.5, 0.0, 1.0)
    elif pattern == 3:
        t = np.clip(0.5 + 0.5 * fbm(x, 4), 0.0, 1.0)
    n = len(x)
    color = vec(base_color) * (1.0 - t[:, None]) + vec(color_2) * t[:, None]
    return {
        "base_color": color,
        "metallic": np.full(n, metallic),
        "roughness": np.full(n, roughness),
        "specular": np.full(n, specular),
        "reflectivity": np.full(n, reflectivity),
        "transmission": np.full(n, transmission),
        "ior": np.full(n, ior),
        "emission": np.broadcast_to(vec(emission) * emission_strength, (n, 3)).copy(),
    }
