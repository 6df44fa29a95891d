"""Checker Texture: cubes of the two colours, 1 / Scale wide, alternating along every axis."""

import numpy as np

from ..types import COLOR, FLOAT, GENERATED, VECTOR, In, Out, shader_node


@shader_node(
    id="checker_texture",
    blender="ShaderNodeTexChecker",
    label="Checker Texture",
    inputs=[
        In("Vector", VECTOR, implicit=GENERATED),
        In("Color1", COLOR, (0.8, 0.8, 0.8)),
        In("Color2", COLOR, (0.2, 0.2, 0.2)),
        In("Scale", FLOAT, 5.0),
    ],
    outputs=[Out("Color", COLOR), Out("Fac", FLOAT)],
    glsl="""
void sn_checker_texture(vec3 v, vec3 color1, vec3 color2, float scale, out vec3 color,
                        out float fac) {
    // nudged, as Blender does, so that whole coordinates (a unit cube's faces) fall inside
    vec3 x = (v * scale + vec3(1e-6)) * 0.999999;
    ivec3 cell = abs(ivec3(floor(x)));
    bool same = (cell.x % 2) == (cell.y % 2);
    fac = (same ? 1 : 0) == (cell.z % 2) ? 1.0 : 0.0;
    color = fac == 1.0 ? color1 : color2;
}""",
)
def checker_texture(v, color1, color2, scale):
    x = (v * scale[:, None] + 1e-6) * 0.999999
    cell = np.abs(np.floor(x).astype(np.int64))
    same = (cell[:, 0] % 2) == (cell[:, 1] % 2)
    fac = (same.astype(np.int64) == cell[:, 2] % 2).astype(np.float64)
    return np.where(fac[:, None] == 1.0, color1, color2), fac
