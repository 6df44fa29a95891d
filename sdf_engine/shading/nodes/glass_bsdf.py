"""Glass BSDF: GGX reflection and refraction by Fresnel's law at its IOR (a Principled
surface that is all transmission). Cycles tints the reflection by Color too; here, as in
Principled, the refraction takes Color and the reflection stays white."""

import numpy as np

from ..types import CLOSURE, COLOR, FLOAT, In, Out, shader_node
from ._np import material, saturate


@shader_node(
    id="glass_bsdf",
    blender="ShaderNodeBsdfGlass",
    label="Glass BSDF",
    inputs=[
        In("Color", COLOR, (1.0, 1.0, 1.0)),
        In("Roughness", FLOAT, 0.0),
        In("IOR", FLOAT, 1.5),
    ],
    outputs=[Out("BSDF", CLOSURE)],
    ignored=(("Normal", None), ("Thin Film Thickness", 0.0)),
    glsl="""
void sn_glass_bsdf(vec3 color, float roughness, float ior, out SdfMaterial bsdf) {
    bsdf = sdf_material(max(color, vec3(0.0)), 0.0, clamp(roughness, 0.0, 1.0), 0.5, 0.0, 1.0,
                        clamp(ior, 1.0, 10.0), vec3(0.0));
}""",
)
def glass_bsdf(color, roughness, ior):
    n = len(color)
    return material(
        np.maximum(color, 0.0), 0.0, saturate(roughness), 0.5, 1.0, np.clip(ior, 1.0, 10.0),
        np.zeros((n, 3)),
    )  # fmt: skip
