"""Glossy BSDF: GGX reflection tinted by its colour (a Principled surface that is all metal)."""

import numpy as np

from ..types import CLOSURE, COLOR, FLOAT, In, Out, shader_node
from ._np import material, saturate


@shader_node(
    id="glossy_bsdf",
    blender="ShaderNodeBsdfAnisotropic",  # (Glossy and Anisotropic are one node since 4.0)
    aliases=("ShaderNodeBsdfGlossy",),
    label="Glossy BSDF",
    inputs=[In("Color", COLOR, (0.8, 0.8, 0.8)), In("Roughness", FLOAT, 0.5)],
    outputs=[Out("BSDF", CLOSURE)],
    ignored=(("Anisotropy", 0.0), ("Normal", None)),
    glsl="""
void sn_glossy_bsdf(vec3 color, float roughness, out SdfMaterial bsdf) {
    bsdf = sdf_material(max(color, vec3(0.0)), 1.0, clamp(roughness, 0.0, 1.0), 0.5, 0.0, 0.0,
                        1.5, vec3(0.0));
}""",
)
def glossy_bsdf(color, roughness):
    n = len(color)
    return material(
        np.maximum(color, 0.0), 1.0, saturate(roughness), 0.5, 0.0, 1.5, np.zeros((n, 3))
    )
