"""Diffuse BSDF: Lambert's reflection (a Principled surface without its specular layer)."""

import numpy as np

from ..types import CLOSURE, COLOR, In, Out, shader_node
from ._np import material


@shader_node(
    id="diffuse_bsdf",
    blender="ShaderNodeBsdfDiffuse",
    label="Diffuse BSDF",
    inputs=[In("Color", COLOR, (0.8, 0.8, 0.8))],
    outputs=[Out("BSDF", CLOSURE)],
    ignored=(("Roughness", 0.0), ("Normal", None)),  # Roughness: Oren-Nayar's, not modelled
    glsl="""
void sn_diffuse_bsdf(vec3 color, out SdfMaterial bsdf) {
    bsdf = sdf_material(max(color, vec3(0.0)), 0.0, 1.0, 0.0, 0.0, 0.0, 1.5, vec3(0.0));
}""",
)
def diffuse_bsdf(color):
    n = len(color)
    return material(np.maximum(color, 0.0), 0.0, 1.0, 0.0, 0.0, 1.5, np.zeros((n, 3)))
