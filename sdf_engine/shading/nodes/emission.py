"""Emission: light of Color times Strength, reflecting nothing."""

import numpy as np

from ..types import CLOSURE, COLOR, FLOAT, In, Out, shader_node
from ._np import material


@shader_node(
    id="emission",
    blender="ShaderNodeEmission",
    label="Emission",
    inputs=[In("Color", COLOR, (1.0, 1.0, 1.0)), In("Strength", FLOAT, 1.0)],
    outputs=[Out("Emission", CLOSURE)],
    glsl="""
void sn_emission(vec3 color, float strength, out SdfMaterial bsdf) {
    bsdf = sdf_material(vec3(0.0), 0.0, 1.0, 0.0, 0.0, 0.0, 1.5,
                        max(color, vec3(0.0)) * max(strength, 0.0));
}""",
)
def emission(color, strength):
    n = len(color)
    light = np.maximum(color, 0.0) * np.maximum(strength, 0.0)[:, None]
    return material(np.zeros((n, 3)), 0.0, 1.0, 0.0, 0.0, 1.5, light)
