"""Separate and Combine XYZ, Separate and Combine Color (RGB, HSV and HSL, converted as
Blender converts them)."""

import numpy as np

from ..types import COLOR, FLOAT, VECTOR, In, Menu, Out, glsl_library, shader_node
from .hue_saturation import HSV, hsv_to_rgb, rgb_to_hsv

MODES = ("RGB", "HSV", "HSL")
HSL = glsl_library(
    "hsl",
    """
vec3 sn_rgb_to_hsl(vec3 c) {
    float cmax = max(c.x, max(c.y, c.z));
    float cmin = min(c.x, min(c.y, c.z));
    float l = min(1.0, (cmax + cmin) / 2.0);
    float h = 0.0;
    float s = 0.0;
    if (cmax != cmin) {
        float d = cmax - cmin;
        s = l > 0.5 ? d / (2.0 - cmax - cmin) : d / (cmax + cmin);
        if (cmax == c.x) {
            h = (c.y - c.z) / d + (c.y < c.z ? 6.0 : 0.0);
        } else if (cmax == c.y) {
            h = (c.z - c.x) / d + 2.0;
        } else {
            h = (c.x - c.y) / d + 4.0;
        }
    }
    return vec3(h / 6.0, s, l);
}

vec3 sn_hsl_to_rgb(vec3 hsl) {
    vec3 n = clamp(vec3(abs(hsl.x * 6.0 - 3.0) - 1.0, 2.0 - abs(hsl.x * 6.0 - 2.0),
                        2.0 - abs(hsl.x * 6.0 - 4.0)), 0.0, 1.0);
    float chroma = (1.0 - abs(2.0 * hsl.z - 1.0)) * hsl.y;
    return (n - 0.5) * chroma + hsl.z;
}""",
    requires=(HSV,),
)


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
    menus=[Menu("mode", MODES)],
    libraries=(HSL,),
    glsl="""
void sn_separate_color(int mode, vec3 c, out float r, out float g, out float b) {
    c = mode == 1 ? sn_rgb_to_hsv(c) : (mode == 2 ? sn_rgb_to_hsl(c) : c);
    r = c.x;
    g = c.y;
    b = c.z;
}""",
)
def separate_color(mode, c):
    c = (c, rgb_to_hsv(c), rgb_to_hsl(c))[mode]
    return c[:, 0], c[:, 1], c[:, 2]


@shader_node(
    id="combine_color",
    blender="ShaderNodeCombineColor",
    label="Combine Color",
    inputs=[In("Red", FLOAT, 0.0), In("Green", FLOAT, 0.0), In("Blue", FLOAT, 0.0)],
    outputs=[Out("Color", COLOR)],
    menus=[Menu("mode", MODES)],
    libraries=(HSL,),
    glsl="""
void sn_combine_color(int mode, float r, float g, float b, out vec3 c) {
    c = vec3(r, g, b);
    c = mode == 1 ? sn_hsv_to_rgb(c) : (mode == 2 ? sn_hsl_to_rgb(c) : c);
}""",
)
def combine_color(mode, r, g, b):
    c = np.stack([r, g, b], axis=-1)
    return (c, hsv_to_rgb(c), hsl_to_rgb(c))[mode]


def rgb_to_hsl(c):
    cmax, cmin = c.max(-1), c.min(-1)
    lightness = np.minimum(1.0, (cmax + cmin) / 2.0)
    d = cmax - cmin
    grey = d == 0.0
    with np.errstate(all="ignore"):
        s = np.where(lightness > 0.5, d / (2.0 - cmax - cmin), d / (cmax + cmin))
        h = np.where(
            cmax == c[:, 0],
            (c[:, 1] - c[:, 2]) / d + np.where(c[:, 1] < c[:, 2], 6.0, 0.0),
            np.where(cmax == c[:, 1], (c[:, 2] - c[:, 0]) / d + 2.0, (c[:, 0] - c[:, 1]) / d + 4.0),
        )
    return np.stack([np.where(grey, 0.0, h) / 6.0, np.where(grey, 0.0, s), lightness], -1)


def hsl_to_rgb(hsl):
    h, s, lightness = hsl[:, 0], hsl[:, 1], hsl[:, 2]
    n = np.clip(
        np.stack([np.abs(h * 6 - 3) - 1, 2 - np.abs(h * 6 - 2), 2 - np.abs(h * 6 - 4)], -1), 0, 1
    )
    chroma = (1.0 - np.abs(2.0 * lightness - 1.0)) * s
    return (n - 0.5) * chroma[:, None] + lightness[:, None]
