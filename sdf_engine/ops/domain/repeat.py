"""Infinite repetition: copies of the child at every multiple of `spacing` (0 on an axis: no
repetition along it). Each evaluation takes the union of the two nearest cells per axis (eight
copies), so a child that fits within half a cell of its centre gives a continuous, 1-Lipschitz
field (Quilez, "domain repetition", on why the nearest cell alone is not enough)."""

import numpy as np

from ...bounds import unbounded_along
from ...registry import VEC3, GpuArg, Kind, Param, op
from .._np import copy_bits, vec


def _pack(params, ctx):
    # why snapped: a spacing of 1e-6 stored as float32 is just under 1e-6 here and just over
    # the shader's float32 1e-6; the count and the shader must agree on which axes repeat
    spacing = tuple(s if s >= 1e-6 else 0.0 for s in params["spacing"])
    return {"spacing": spacing, "copies": 2 ** sum(s > 0.0 for s in spacing)}


@op(
    id="repeat",
    kind=Kind.DOMAIN,
    label="Repeat",
    category="Deform",
    bound=lambda q, ch, ctx: unbounded_along(ch[0], [s > 0 for s in q["spacing"]]),
    icon='MOD_ARRAY',
    inputs=("shape",),
    params=[Param("spacing", VEC3, (2.0, 2.0, 0.0), min=0.0, subtype='XYZ')],
    copies=8,
    copies_arg="copies",  # 2 per repeating axis
    pack=_pack,
    gpu_args=(GpuArg("spacing", "vec3"), GpuArg("copies", "int")),
    test_ranges={"spacing": (0.8, 3.0)},
    glsl_name="opRepeat",
    glsl="""
vec3 opRepeat(vec3 p, int copy, vec3 spacing, int copies) {
    vec3 on = step(1e-6, spacing);
    vec3 cell = (floor(p / max(spacing, 1e-6)) + sdf_copy_bits(copy, on)) * on;
    return p - spacing * cell;
}""",
)
def op_repeat(p, copy, spacing, copies):
    s = vec(spacing)
    on = (s >= 1e-6).astype(np.float64)
    bits = copy_bits(copy, on)
    cell = (np.floor(p / np.maximum(s, 1e-6)) + bits) * on
    return p - s * cell
