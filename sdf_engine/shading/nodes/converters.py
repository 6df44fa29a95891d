"""The colour and number converters: Invert, RGB to BW, Gamma, Brightness/Contrast, Clamp and
Map Range (numbers and vectors; every interpolation)."""

import numpy as np

from ..graph import LUMINANCE
from ..types import COLOR, FLOAT, VECTOR, In, Menu, Out, glsl_library, shader_node
from ._np import saturate


@shader_node(
    id="invert",
    blender="ShaderNodeInvert",
    label="Invert Color",
    inputs=[In("Fac", FLOAT, 1.0), In("Color", COLOR, (0.0, 0.0, 0.0))],
    outputs=[Out("Color", COLOR)],
    glsl="""
void sn_invert(float fac, vec3 color, out vec3 result) {
    result = mix(color, vec3(1.0) - color, fac);
}""",
)
def invert(fac, color):
    return color + (1.0 - 2.0 * color) * fac[:, None]


@shader_node(
    id="rgb_to_bw",
    blender="ShaderNodeRGBToBW",
    label="RGB to BW",
    inputs=[In("Color", COLOR, (0.5, 0.5, 0.5))],
    outputs=[Out("Val", FLOAT)],
    glsl=f"""
void sn_rgb_to_bw(vec3 color, out float value) {{
    value = dot(color, vec3({', '.join(map(str, LUMINANCE))}));
}}""",
)
def rgb_to_bw(color):
    return color @ np.asarray(LUMINANCE)


@shader_node(
    id="gamma",
    blender="ShaderNodeGamma",
    label="Gamma",
    inputs=[In("Color", COLOR, (1.0, 1.0, 1.0)), In("Gamma", FLOAT, 1.0)],
    outputs=[Out("Color", COLOR)],
    glsl="""
void sn_gamma(vec3 color, float gamma, out vec3 result) {
    // only positive channels: a power of a negative number is no colour
    result = vec3(color.x > 0.0 ? pow(color.x, gamma) : color.x,
                  color.y > 0.0 ? pow(color.y, gamma) : color.y,
                  color.z > 0.0 ? pow(color.z, gamma) : color.z);
}""",
)
def gamma(color, g):
    positive = np.where(color > 0.0, color, 1.0)
    return np.where(color > 0.0, positive ** g[:, None], color)


@shader_node(
    id="bright_contrast",
    blender="ShaderNodeBrightContrast",
    label="Brightness/Contrast",
    inputs=[
        In("Color", COLOR, (1.0, 1.0, 1.0)),
        In("Bright", FLOAT, 0.0),
        In("Contrast", FLOAT, 0.0),
    ],
    outputs=[Out("Color", COLOR)],
    glsl="""
void sn_bright_contrast(vec3 color, float bright, float contrast, out vec3 result) {
    result = max((1.0 + contrast) * color + vec3(bright - contrast * 0.5), vec3(0.0));
}""",
)
def bright_contrast(color, bright, contrast):
    return np.maximum((1.0 + contrast)[:, None] * color + (bright - contrast * 0.5)[:, None], 0.0)


@shader_node(
    id="clamp",
    blender="ShaderNodeClamp",
    label="Clamp",
    inputs=[In("Value", FLOAT, 1.0), In("Min", FLOAT, 0.0), In("Max", FLOAT, 1.0)],
    outputs=[Out("Result", FLOAT)],
    menus=[Menu("clamp_type", ("MINMAX", "RANGE"))],
    glsl="""
void sn_clamp(int kind, float value, float lo, float hi, out float result) {
    // Range: the two limits either way round; Min Max: Max wins where they cross
    if (kind == 1 && lo > hi) {
        result = min(max(value, hi), lo);
    } else {
        result = min(max(value, lo), hi);
    }
}""",
)
def clamp(kind, value, lo, hi):
    swap = (kind == 1) & (lo > hi)
    return np.where(
        swap, np.minimum(np.maximum(value, hi), lo), np.minimum(np.maximum(value, lo), hi)
    )


INTERPOLATIONS = ("LINEAR", "STEPPED", "SMOOTHSTEP", "SMOOTHERSTEP")


@shader_node(
    id="map_range",
    blender="ShaderNodeMapRange",
    variant=("data_type", "FLOAT"),
    label="Map Range",
    inputs=[
        In("Value", FLOAT, 1.0),
        In("From Min", FLOAT, 0.0),
        In("From Max", FLOAT, 1.0),
        In("To Min", FLOAT, 0.0),
        In("To Max", FLOAT, 1.0),
        In("Steps", FLOAT, 4.0),
    ],
    outputs=[Out("Result", FLOAT), Out("Vector", FLOAT, note="is the vector mode's output")],
    menus=[Menu("interpolation_type", INTERPOLATIONS), Menu("clamp")],
    libraries=(
        glsl_library(
            "map_range",
            """
float sn_smoothstep(float e0, float e1, float x) {
    if (x < e0) return 0.0;
    if (x >= e1) return 1.0;
    float t = (x - e0) / (e1 - e0);
    return t * t * (3.0 - 2.0 * t);
}

float sn_smootherstep(float e0, float e1, float x) {
    float t = clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

float sn_map_range_of(int kind, int use_clamp, float value, float from_min, float from_max,
                      float to_min, float to_max, float steps) {
    float f = from_max != from_min ? (value - from_min) / (from_max - from_min) : 0.0;
    if (kind == 1) {
        f = steps > 0.0 ? floor(f * (steps + 1.0)) / steps : 0.0;
    } else if (kind == 2) {
        f = from_min > from_max ? 1.0 - sn_smoothstep(from_max, from_min, value)
                                : sn_smoothstep(from_min, from_max, value);
    } else if (kind == 3) {
        f = from_min > from_max ? 1.0 - sn_smootherstep(from_max, from_min, value)
                                : sn_smootherstep(from_min, from_max, value);
    }
    float result = to_min + f * (to_max - to_min);
    if (use_clamp != 0 && kind < 2) {
        result = to_min > to_max ? clamp(result, to_max, to_min) : clamp(result, to_min, to_max);
    }
    return result;
}""",
        ),
    ),
    glsl="""
void sn_map_range(int kind, int use_clamp, float value, float from_min, float from_max,
                  float to_min, float to_max, float steps, out float result, out float unused) {
    result = sn_map_range_of(kind, use_clamp, value, from_min, from_max, to_min, to_max, steps);
    unused = 0.0;
}""",
)
def map_range(kind, use_clamp, value, from_min, from_max, to_min, to_max, steps):
    with np.errstate(all="ignore"):
        span = from_max - from_min
        f = np.where(span != 0.0, (value - from_min) / np.where(span != 0.0, span, 1.0), 0.0)
        if kind == 1:
            f = np.where(
                steps > 0.0, np.floor(f * (steps + 1.0)) / np.where(steps > 0.0, steps, 1.0), 0.0
            )
        elif kind in (2, 3):
            lo, hi = np.minimum(from_min, from_max), np.maximum(from_min, from_max)
            t = (value - lo) / np.where(hi != lo, hi - lo, 1.0)
            if kind == 2:
                s = np.where(value < lo, 0.0, np.where(value >= hi, 1.0, t * t * (3.0 - 2.0 * t)))
            else:
                t = saturate(t)
                s = t**3 * (t * (t * 6.0 - 15.0) + 10.0)
            f = np.where(from_min > from_max, 1.0 - s, s)
    result = to_min + f * (to_max - to_min)
    if use_clamp and kind < 2:
        swapped = np.minimum(np.maximum(result, to_max), to_min)
        result = np.where(to_min > to_max, swapped, np.minimum(np.maximum(result, to_min), to_max))
    return result, np.zeros_like(result)


@shader_node(
    id="map_range_vector",
    blender="ShaderNodeMapRange",
    variant=("data_type", "FLOAT_VECTOR"),
    label="Map Range (Vector)",
    inputs=[
        In("Vector", VECTOR, (0.0, 0.0, 0.0)),
        In("From_Min_FLOAT3", VECTOR, (0.0, 0.0, 0.0)),
        In("From_Max_FLOAT3", VECTOR, (1.0, 1.0, 1.0)),
        In("To_Min_FLOAT3", VECTOR, (0.0, 0.0, 0.0)),
        In("To_Max_FLOAT3", VECTOR, (1.0, 1.0, 1.0)),
        In("Steps_FLOAT3", VECTOR, (4.0, 4.0, 4.0)),
    ],
    outputs=[Out("Result", VECTOR, note="is the number mode's output"), Out("Vector", VECTOR)],
    menus=[Menu("interpolation_type", INTERPOLATIONS), Menu("clamp")],
    libraries=("map_range",),
    glsl="""
void sn_map_range_vector(int kind, int use_clamp, vec3 v, vec3 from_min, vec3 from_max,
                         vec3 to_min, vec3 to_max, vec3 steps, out vec3 unused, out vec3 result) {
    result = vec3(
        sn_map_range_of(kind, use_clamp, v.x, from_min.x, from_max.x, to_min.x, to_max.x, steps.x),
        sn_map_range_of(kind, use_clamp, v.y, from_min.y, from_max.y, to_min.y, to_max.y, steps.y),
        sn_map_range_of(kind, use_clamp, v.z, from_min.z, from_max.z, to_min.z, to_max.z, steps.z));
    unused = vec3(0.0);
}""",
)
def map_range_vector(kind, use_clamp, v, from_min, from_max, to_min, to_max, steps):
    axes = [
        map_range(
            kind, use_clamp, *(a[:, i] for a in (v, from_min, from_max, to_min, to_max, steps))
        )[0]
        for i in range(3)
    ]
    result = np.stack(axes, -1)
    return np.zeros_like(result), result
