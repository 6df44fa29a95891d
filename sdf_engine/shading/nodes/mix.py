"""Mix: numbers, vectors (by one factor or one per axis) and colours by each of Blender's
blend modes."""

import numpy as np

from ..types import COLOR, FLOAT, VECTOR, In, Menu, Out, glsl_library, shader_node
from ._np import saturate
from .hue_saturation import HSV, hsv_to_rgb, rgb_to_hsv

BLENDS = (
    "MIX", "DARKEN", "MULTIPLY", "BURN", "LIGHTEN", "SCREEN", "DODGE", "ADD", "OVERLAY",
    "SOFT_LIGHT", "LINEAR_LIGHT", "DIFFERENCE", "EXCLUSION", "SUBTRACT", "DIVIDE", "HUE",
    "SATURATION", "COLOR", "VALUE",
)  # fmt: skip
SUPPORTED = BLENDS
# Each supported mode's colour of a and b by t (u = 1 - t).
BLEND_GLSL = (
    "mix(a, b, t)",
    "mix(a, min(a, b), t)",
    "a * (u + t * b)",
    "vec3(sn_burn(a.x, b.x, t), sn_burn(a.y, b.y, t), sn_burn(a.z, b.z, t))",
    "mix(a, max(a, b), t)",
    "vec3(1.0) - (vec3(u) + t * (vec3(1.0) - b)) * (vec3(1.0) - a)",
    "vec3(sn_dodge(a.x, b.x, t), sn_dodge(a.y, b.y, t), sn_dodge(a.z, b.z, t))",
    "a + t * b",
    "vec3(sn_overlay(a.x, b.x, t), sn_overlay(a.y, b.y, t), sn_overlay(a.z, b.z, t))",
    "u * a + t * ((vec3(1.0) - a) * b * a + a * (vec3(1.0) - (vec3(1.0) - b) * (vec3(1.0) - a)))",
    "a + t * (2.0 * b - vec3(1.0))",
    "mix(a, abs(a - b), t)",
    "max(mix(a, a + b - 2.0 * a * b, t), vec3(0.0))",
    "a - t * b",
    "vec3(sn_divide(a.x, b.x, t), sn_divide(a.y, b.y, t), sn_divide(a.z, b.z, t))",
    "sn_mix_hsv(t, a, b, 0)",
    "sn_mix_hsv(t, a, b, 1)",
    "sn_mix_hsv(t, a, b, 2)",
    "sn_mix_hsv(t, a, b, 3)",
)
assert len(BLEND_GLSL) == len(SUPPORTED)


def _color_glsl(mode: int, clamp_factor: int, clamp_result: int) -> str:
    result = BLEND_GLSL[mode] if mode < len(BLEND_GLSL) else BLEND_GLSL[0]
    if clamp_result:
        result = f"clamp({result}, 0.0, 1.0)"
    t = "clamp(factor, 0.0, 1.0)" if clamp_factor else "factor"
    return f"""
void sn_mix_color_{mode}_{clamp_factor}_{clamp_result}(float factor, vec3 a, vec3 b,
                                                        out vec3 result) {{
    float t = {t};
    float u = 1.0 - t;
    result = {result};
}}"""


@shader_node(
    id="mix_float",
    blender="ShaderNodeMix",
    variant=("data_type", "FLOAT"),
    label="Mix (Float)",
    inputs=[In("Factor_Float", FLOAT, 0.5), In("A_Float", FLOAT, 0.0), In("B_Float", FLOAT, 0.0)],
    outputs=[Out("Result_Float", FLOAT)],
    menus=[Menu("clamp_factor")],
    glsl="""
void sn_mix_float(int clamp_factor, float t, float a, float b, out float result) {
    result = mix(a, b, clamp_factor != 0 ? clamp(t, 0.0, 1.0) : t);
}""",
)
def mix_float(clamp_factor, t, a, b):
    t = saturate(t) if clamp_factor else t
    return a * (1.0 - t) + b * t


@shader_node(
    id="mix_vector",
    blender="ShaderNodeMix",
    variant=("data_type", "VECTOR"),
    label="Mix (Vector)",
    inputs=[
        In("Factor_Float", FLOAT, 0.5),
        In("Factor_Vector", VECTOR, (0.5, 0.5, 0.5)),
        In("A_Vector", VECTOR, (0.0, 0.0, 0.0)),
        In("B_Vector", VECTOR, (0.0, 0.0, 0.0)),
    ],
    outputs=[Out("Result_Vector", VECTOR)],
    menus=[Menu("factor_mode", ("UNIFORM", "NON_UNIFORM")), Menu("clamp_factor")],
    glsl="""
void sn_mix_vector(int mode, int clamp_factor, float t, vec3 t3, vec3 a, vec3 b,
                   out vec3 result) {
    vec3 f = mode == 1 ? t3 : vec3(t);
    result = mix(a, b, clamp_factor != 0 ? clamp(f, 0.0, 1.0) : f);
}""",
)
def mix_vector(mode, clamp_factor, t, t3, a, b):
    f = t3 if mode == 1 else t[:, None]
    f = saturate(f) if clamp_factor else f
    return a * (1.0 - f) + b * f


@shader_node(
    id="mix_color",
    blender="ShaderNodeMix",
    variant=("data_type", "RGBA"),
    label="Mix (Color)",
    inputs=[
        In("Factor_Float", FLOAT, 0.5),
        In("A_Color", COLOR, (0.5, 0.5, 0.5)),
        In("B_Color", COLOR, (0.5, 0.5, 0.5)),
    ],
    outputs=[Out("Result_Color", COLOR)],
    menus=[Menu("blend_type", BLENDS, SUPPORTED), Menu("clamp_factor"), Menu("clamp_result")],
    libraries=(
        glsl_library(
            "blend",
            """
float sn_dodge(float a, float b, float t) {
    if (a == 0.0) return 0.0;
    float d = 1.0 - t * b;
    return d <= 0.0 ? 1.0 : min(a / d, 1.0);
}

float sn_burn(float a, float b, float t) {
    float d = 1.0 - t + t * b;
    return d <= 0.0 ? 0.0 : clamp(1.0 - (1.0 - a) / d, 0.0, 1.0);
}

float sn_overlay(float a, float b, float t) {
    float u = 1.0 - t;
    return a < 0.5 ? a * (u + 2.0 * t * b) : 1.0 - (u + 2.0 * t * (1.0 - b)) * (1.0 - a);
}

float sn_divide(float a, float b, float t) {
    return b != 0.0 ? (1.0 - t) * a + t * a / b : a;
}

// Hue (0), Saturation (1), Color (2) and Value (3): b's hue, saturation or value given to a
vec3 sn_mix_hsv(float t, vec3 a, vec3 b, int kind) {
    vec3 hsv = sn_rgb_to_hsv(a);
    vec3 hsv2 = sn_rgb_to_hsv(b);
    if (kind == 3) {
        hsv.z = mix(hsv.z, hsv2.z, t);
        return sn_hsv_to_rgb(hsv);
    }
    if (kind == 1) {
        if (hsv.y == 0.0) return a;
        hsv.y = mix(hsv.y, hsv2.y, t);
        return sn_hsv_to_rgb(hsv);
    }
    if (hsv2.y == 0.0) return a;
    hsv.x = hsv2.x;
    if (kind == 2) hsv.y = hsv2.y;
    return mix(a, sn_hsv_to_rgb(hsv), t);
}
""",
            requires=(HSV,),
        ),
    ),
    glsl=_color_glsl,
    per_menus=True,
)
def mix_color(mode, clamp_factor, clamp_result, t, a, b):
    t = (saturate(t) if clamp_factor else t)[:, None]
    result = _blend(BLENDS[mode] if BLENDS[mode] in SUPPORTED else "MIX", t, a, b)
    return saturate(result) if clamp_result else result


def _blend(name, t, a, b):
    u = 1.0 - t
    with np.errstate(all="ignore"):
        if name == "DARKEN":
            return a * u + np.minimum(a, b) * t
        if name == "MULTIPLY":
            return a * (u + t * b)
        if name == "BURN":
            d = 1.0 - t + t * b
            burnt = np.clip(1.0 - (1.0 - a) / np.where(d > 0.0, d, 1.0), 0.0, 1.0)
            return np.where(d <= 0.0, 0.0, burnt)
        if name == "LIGHTEN":
            return a * u + np.maximum(a, b) * t
        if name == "SCREEN":
            return 1.0 - (u + t * (1.0 - b)) * (1.0 - a)
        if name == "DODGE":
            d = 1.0 - t * b
            dodged = np.where(d <= 0.0, 1.0, np.minimum(a / np.where(d > 0.0, d, 1.0), 1.0))
            return np.where(a == 0.0, 0.0, dodged)
        if name == "ADD":
            return a + t * b
        if name == "OVERLAY":
            low = a * (u + 2.0 * t * b)
            return np.where(a < 0.5, low, 1.0 - (u + 2.0 * t * (1.0 - b)) * (1.0 - a))
        if name == "SOFT_LIGHT":
            screen = 1.0 - (1.0 - b) * (1.0 - a)
            return u * a + t * ((1.0 - a) * b * a + a * screen)
        if name == "LINEAR_LIGHT":
            return a + t * (2.0 * b - 1.0)
        if name == "DIFFERENCE":
            return a * u + np.abs(a - b) * t
        if name == "EXCLUSION":
            return np.maximum(a * u + (a + b - 2.0 * a * b) * t, 0.0)
        if name == "SUBTRACT":
            return a - t * b
        if name == "DIVIDE":
            return np.where(b != 0.0, u * a + t * a / np.where(b != 0.0, b, 1.0), a)
        if name in ("HUE", "SATURATION", "COLOR", "VALUE"):
            return _mix_hsv(name, t, a, b)
    return a * u + b * t


def _mix_hsv(name, t, a, b):
    hsv, hsv2 = rgb_to_hsv(a), rgb_to_hsv(b)
    t = t[:, 0]
    if name == "VALUE":
        hsv[:, 2] = hsv[:, 2] + (hsv2[:, 2] - hsv[:, 2]) * t
        return hsv_to_rgb(hsv)
    if name == "SATURATION":
        hsv[:, 1] = hsv[:, 1] + (hsv2[:, 1] - hsv[:, 1]) * t
        return np.where((rgb_to_hsv(a)[:, 1] == 0.0)[:, None], a, hsv_to_rgb(hsv))
    hsv[:, 0] = hsv2[:, 0]
    if name == "COLOR":
        hsv[:, 1] = hsv2[:, 1]
    mixed = a + (hsv_to_rgb(hsv) - a) * t[:, None]
    return np.where((hsv2[:, 1] == 0.0)[:, None], a, mixed)
