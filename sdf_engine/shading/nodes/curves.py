"""RGB Curves and Float Curve, as Cycles looks them up: a table of the curve at TABLE evenly
spaced points over the curves' range (Blender's own evaluation, node_tree/curves.py makes it),
the two entries around the input blended, and past the range the line through the last two
entries (Extrapolated; Horizontal: the end entry); the result mixed with the input by Fac.
The table lives in the image pool (shading/images.py) as a one-row image whose first texel
holds the range, so dragging a curve point swaps a value (its slot) and compiles nothing. RGB
Curves' table holds each channel's curve after the combined curve (C), as Blender composes
them."""

import hashlib

import numpy as np

from .. import images
from ..types import COLOR, FLOAT, In, Out, glsl_library, shader_node
from .image_texture import SAMPLING

TABLE = 257  # Cycles: RAMP_TABLE_SIZE (256) intervals

LOOKUP = glsl_library(
    "curve_table",
    """
// The table of slot at x: (min x, 1 / range, extrapolated) in its first texel, the entries
// after it. (A slot that holds no table: x itself.)
vec4 sn_curve_lookup(float slot, float x) {
    vec4 e = sn_image_entry(slot);
    ivec3 row = sn_image_level(e, 0);
    int size = row.y - 1;
    if (size < 2) {
        return vec4(x);
    }
    vec4 range = sn_image_texel(e, row, 0, 0);
    float f = (x - range.x) * range.y;
    if ((f < 0.0 || f > 1.0) && range.z > 0.5) {  // the line through the two end entries
        bool low = f < 0.0;
        vec4 end = sn_image_texel(e, row, low ? 1 : size, 0);
        vec4 next = sn_image_texel(e, row, low ? 2 : size - 1, 0);
        return end + (end - next) * (low ? -f : f - 1.0) * float(size - 1);
    }
    f *= float(size - 1);
    int i = clamp(int(f), 0, size - 1);
    float t = f - float(i);
    vec4 a = sn_image_texel(e, row, i + 1, 0);
    return t > 0.0 ? mix(a, sn_image_texel(e, row, min(i + 2, size), 0), t) : a;
}""",
    requires=(SAMPLING,),
)


def table_slot(table: np.ndarray, name: str) -> float:
    """(1, TABLE + 1, 4): the range texel (min x, 1 / range, extrapolated), then the entries
    -> its pool slot (one a shape of
    curve: the same curve on many nodes is one table)."""
    key = ("curve table", hashlib.sha1(np.round(table, 6).tobytes()).hexdigest())
    return float(images.POOL.add(key, name, table, alpha='CHANNEL_PACKED'))


def lookup(slot, x: np.ndarray) -> np.ndarray:
    """The twin of sn_curve_lookup, per point: (N,) -> (N, 4)."""
    row = images.POOL.entry(int(slot)).pixels[0].astype(np.float64)
    if len(row) < 3:
        return np.repeat(np.asarray(x, np.float64)[:, None], 4, axis=-1)
    lo, scale, extrapolated = row[0, 0], row[0, 1], row[0, 2] > 0.5
    table = row[1:]
    size = len(table)
    f = (x - lo) * scale
    i = np.clip(np.floor(np.clip(f, 0.0, 1.0) * (size - 1)).astype(np.int64), 0, size - 1)
    t = (np.clip(f, 0.0, 1.0) * (size - 1) - i)[:, None]
    inside = (1.0 - t) * table[i] + t * table[np.minimum(i + 1, size - 1)]
    low = table[0] + (table[0] - table[1]) * (-f)[:, None] * (size - 1)
    high = table[-1] + (table[-1] - table[-2]) * (f - 1.0)[:, None] * (size - 1)
    if not extrapolated:  # (Horizontal: the end entries)
        return inside
    return np.where((f < 0.0)[:, None], low, np.where((f > 1.0)[:, None], high, inside))


@shader_node(
    id="rgb_curves",
    blender="ShaderNodeRGBCurve",
    label="RGB Curves",
    inputs=[In("Fac", FLOAT, 1.0), In("Color", COLOR, (1.0, 1.0, 1.0))],
    properties=[In("mapping", FLOAT, 0.0)],
    table="mapping",
    outputs=[Out("Color", COLOR)],
    libraries=(LOOKUP,),
    glsl="""
void sn_rgb_curves(float fac, vec3 color, float slot, out vec3 result) {
    vec3 curved = vec3(sn_curve_lookup(slot, color.r).r, sn_curve_lookup(slot, color.g).g,
                       sn_curve_lookup(slot, color.b).b);
    result = mix(color, curved, fac);
}""",
)
def rgb_curves(fac, color, slot):
    curved = np.stack([lookup(slot[0], color[:, c])[:, c] for c in range(3)], axis=-1)
    return color + fac[:, None] * (curved - color)


@shader_node(
    id="float_curve",
    blender="ShaderNodeFloatCurve",
    label="Float Curve",
    inputs=[In("Factor", FLOAT, 1.0), In("Value", FLOAT, 1.0)],
    properties=[In("mapping", FLOAT, 0.0)],
    table="mapping",
    outputs=[Out("Value", FLOAT)],
    libraries=(LOOKUP,),
    glsl="""
void sn_float_curve(float fac, float value, float slot, out float result) {
    result = mix(value, sn_curve_lookup(slot, value).x, fac);
}""",
)
def float_curve(fac, value, slot):
    return value + fac * (lookup(slot[0], value)[:, 0] - value)
