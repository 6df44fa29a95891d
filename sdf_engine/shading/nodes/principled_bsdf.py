"""Principled BSDF: the inputs the integrators model (bsdf.glsl's lobes: base colour, metallic,
roughness, IOR with Specular IOR Level, transmission, emission); the others are named in a
warning where they would change Blender's result."""

import numpy as np

from ..types import CLOSURE, COLOR, FLOAT, In, Out, shader_node
from ._np import material, saturate


@shader_node(
    id="principled_bsdf",
    blender="ShaderNodeBsdfPrincipled",
    label="Principled BSDF",
    inputs=[
        In("Base Color", COLOR, (0.8, 0.8, 0.8)),
        In("Metallic", FLOAT, 0.0),
        In("Roughness", FLOAT, 0.5),
        In("IOR", FLOAT, 1.5),
        In("Specular IOR Level", FLOAT, 0.5),
        In("Transmission Weight", FLOAT, 0.0),
        In("Emission Color", COLOR, (1.0, 1.0, 1.0)),
        In("Emission Strength", FLOAT, 0.0),
    ],
    outputs=[Out("BSDF", CLOSURE)],
    ignored=(
        ("Alpha", 1.0),
        ("Normal", None),
        ("Diffuse Roughness", 0.0),
        ("Subsurface Weight", 0.0),
        ("Specular Tint", (1.0, 1.0, 1.0)),
        ("Anisotropic", 0.0),
        ("Coat Weight", 0.0),
        ("Sheen Weight", 0.0),
        ("Thin Film Thickness", 0.0),
    ),
    glsl="""
void sn_principled_bsdf(vec3 base_color, float metallic, float roughness, float ior,
                        float specular, float transmission, vec3 emission_color,
                        float emission_strength, out SdfMaterial bsdf) {
    // the ranges Cycles clamps to, and the Material node's IOR range
    bsdf = sdf_material(max(base_color, vec3(0.0)), clamp(metallic, 0.0, 1.0),
                        clamp(roughness, 0.0, 1.0), max(specular, 0.0), 0.0,
                        clamp(transmission, 0.0, 1.0), clamp(ior, 1.0, 10.0),
                        max(emission_color, vec3(0.0)) * max(emission_strength, 0.0));
}""",
)
def principled_bsdf(base_color, metallic, roughness, ior, specular, transmission, color, strength):
    return material(
        np.maximum(base_color, 0.0),
        saturate(metallic),
        saturate(roughness),
        np.maximum(specular, 0.0),
        saturate(transmission),
        np.clip(ior, 1.0, 10.0),
        np.maximum(color, 0.0) * np.maximum(strength, 0.0)[:, None],
    )
