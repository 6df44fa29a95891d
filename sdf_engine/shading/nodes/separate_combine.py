"""Separate and Combine XYZ, Separate and Combine Color (RGB mode; HSV and HSL are named in a
warning and read as RGB)."""

import numpy as np

from ..types import COLOR, FLOAT, VECTOR, In, Menu, Out, shader_node

MODES = ("RGB", "HSV", "HSL")


@shader_node(
    id="separate_xyz",
    blender="ShaderNodeSeparateXYZ",
    label="Separate XYZ",
    inputs=[In("Vector", VECTOR, (0.0, 0.0, 0.0))],
    outputs=[Out("X", FLOAT), Out("Y", FLOAT), Out("Z", FLOAT)],
    glsl="""
void sn_separate_xyz(vec3 v, out float x, out float y, out float z) {
    x = v.x;
    y = v.y;
    z = v.z;
}""",
)
def separate_xyz(v):
    return v[:, 0], v[:, 1], v[:, 2]


@shader_node(
    id="combine_xyz",
    blender="ShaderNodeCombineXYZ",
    label="Combine XYZ",
    inputs=[In("X", FLOAT, 0.0), In("Y", FLOAT, 0.0), In("Z", FLOAT, 0.0)],
    outputs=[Out("Vector", VECTOR)],
    glsl="""
void sn_combine_xyz(float x, float y, float z, out vec3 v) {
    v = vec3(x, y, z);
}""",
)
def combine_xyz(x, y, z):
    return np.stack([x, y, z], axis=-1)


@shader_node(
    id="separate_color",
    blender="ShaderNodeSeparateColor",
    label="Separate Color",
    inputs=[In("Color", COLOR, (0.8, 0.8, 0.8))],
    outputs=[Out("Red", FLOAT), Out("Green", FLOAT), Out("Blue", FLOAT)],
    menus=[Menu("mode", MODES, ("RGB",))],
    glsl="""
void sn_separate_color(int mode, vec3 c, out float r, out float g, out float b) {
    r = c.x;
    g = c.y;
    b = c.z;
}""",
)
def separate_color(mode, c):
    return c[:, 0], c[:, 1], c[:, 2]


@shader_node(
    id="combine_color",
    blender="ShaderNodeCombineColor",
    label="Combine Color",
    inputs=[In("Red", FLOAT, 0.0), In("Green", FLOAT, 0.0), In("Blue", FLOAT, 0.0)],
    outputs=[Out("Color", COLOR)],
    menus=[Menu("mode", MODES, ("RGB",))],
    glsl="""
void sn_combine_color(int mode, float r, float g, float b, out vec3 c) {
    c = vec3(r, g, b);
}""",
)
def combine_color(mode, r, g, b):
    return np.stack([r, g, b], axis=-1)
