"""Hue/Saturation/Value: the colour in HSV, its hue turned, saturation and value scaled, and
blended with the input by Fac, as Blender's."""

import numpy as np

from ..types import COLOR, FLOAT, In, Out, glsl_library, shader_node

HSV = glsl_library(
    "hsv",
    """
vec3 sn_rgb_to_hsv(vec3 c) {
    float cmax = max(c.x, max(c.y, c.z));
    float cmin = min(c.x, min(c.y, c.z));
    float delta = cmax - cmin;
    float s = cmax != 0.0 ? delta / cmax : 0.0;
    float h = 0.0;
    if (s != 0.0) {
        vec3 d = (vec3(cmax) - c) / delta;
        if (c.x == cmax) {
            h = d.z - d.y;
        } else if (c.y == cmax) {
            h = 2.0 + d.x - d.z;
        } else {
            h = 4.0 + d.y - d.x;
        }
        h /= 6.0;
        if (h < 0.0) {
            h += 1.0;
        }
    }
    return vec3(h, s, cmax);
}

vec3 sn_hsv_to_rgb(vec3 hsv) {
    float h = hsv.x;
    float s = hsv.y;
    float v = hsv.z;
    if (s == 0.0) {
        return vec3(v);
    }
    h = h == 1.0 ? 0.0 : h;
    h *= 6.0;
    float i = floor(h);
    float f = h - i;
    float p = v * (1.0 - s);
    float q = v * (1.0 - s * f);
    float t = v * (1.0 - s * (1.0 - f));
    if (i == 0.0) return vec3(v, t, p);
    if (i == 1.0) return vec3(q, v, p);
    if (i == 2.0) return vec3(p, v, t);
    if (i == 3.0) return vec3(p, q, v);
    if (i == 4.0) return vec3(t, p, v);
    return vec3(v, p, q);
}
""",
)


@shader_node(
    id="hue_saturation",
    blender="ShaderNodeHueSaturation",
    label="Hue/Saturation/Value",
    inputs=[
        In("Hue", FLOAT, 0.5),
        In("Saturation", FLOAT, 1.0),
        In("Value", FLOAT, 1.0),
        In("Fac", FLOAT, 1.0),
        In("Color", COLOR, (0.8, 0.8, 0.8)),
    ],
    outputs=[Out("Color", COLOR)],
    libraries=(HSV,),
    glsl="""
void sn_hue_saturation(float hue, float saturation, float value, float fac, vec3 color,
                       out vec3 result) {
    vec3 hsv = sn_rgb_to_hsv(color);
    hsv.x = fract(hsv.x + hue + 0.5);
    hsv.y = clamp(hsv.y * saturation, 0.0, 1.0);
    hsv.z *= value;
    result = max(mix(color, sn_hsv_to_rgb(hsv), fac), vec3(0.0));
}""",
)
def hue_saturation(hue, saturation, value, fac, color):
    hsv = rgb_to_hsv(color)
    h = hsv[:, 0] + hue + 0.5
    hsv = np.stack(
        [h - np.floor(h), np.clip(hsv[:, 1] * saturation, 0.0, 1.0), hsv[:, 2] * value], -1
    )
    rgb = hsv_to_rgb(hsv)
    return np.maximum(color + (rgb - color) * fac[:, None], 0.0)


def rgb_to_hsv(c):
    cmax, cmin = c.max(-1), c.min(-1)
    delta = cmax - cmin
    s = np.where(cmax != 0.0, delta / np.where(cmax != 0.0, cmax, 1.0), 0.0)
    d = (cmax[:, None] - c) / np.where(delta != 0.0, delta, 1.0)[:, None]
    h = np.where(
        c[:, 0] == cmax,
        d[:, 2] - d[:, 1],
        np.where(c[:, 1] == cmax, 2.0 + d[:, 0] - d[:, 2], 4.0 + d[:, 1] - d[:, 0]),
    )
    h = h / 6.0
    h = np.where(h < 0.0, h + 1.0, h)
    return np.stack([np.where(s != 0.0, h, 0.0), s, cmax], -1)


def hsv_to_rgb(hsv):
    h, s, v = hsv[:, 0], hsv[:, 1], hsv[:, 2]
    h = np.where(h == 1.0, 0.0, h) * 6.0
    i = np.floor(h)
    f = h - i
    p, q, t = v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f))
    choices = [
        np.stack(x, -1) for x in ((v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q))
    ]
    out = choices[5]
    for k in range(4, -1, -1):
        out = np.where((i == k)[:, None], choices[k], out)
    return np.where((s == 0.0)[:, None], np.stack([v, v, v], -1), out)
