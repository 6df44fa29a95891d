"""Limited repetition: count_x by count_y by count_z copies of the child, `spacing` apart and
centred on the origin. Like Repeat, the union of the two nearest cells per axis, clamped to the
grid, so a child that fits its cell keeps the field continuous and 1-Lipschitz."""

import numpy as np

from ...registry import INT, VEC3, GpuArg, Kind, Param, op
from .._np import copy_bits, vec

MAX_COUNT = 10000  # why: more copies than this cannot be told apart on screen


def _pack(params, ctx):
    counts = (params["count_x"], params["count_y"], params["count_z"])
    copies = 2 ** sum(c > 1 for c in counts)  # 2 per axis with more than one cell
    return {
        "spacing": params["spacing"],
        "counts": tuple(float(c) for c in counts),
        "copies": copies,
    }


@op(
    id="repeat_limited",
    kind=Kind.DOMAIN,
    label="Repeat Limited",
    category="Deform",
    bound=lambda q, ch, ctx: ch[0].grow(
        np.abs(q["spacing"]) * 0.5 * (np.array([q["count_x"], q["count_y"], q["count_z"]]) - 1)
    ),
    icon='MOD_ARRAY',
    inputs=("shape",),
    params=[
        Param("spacing", VEC3, (1.5, 1.5, 1.5), min=0.0, subtype='XYZ'),
        Param("count_x", INT, 3, min=1, max=MAX_COUNT),
        Param("count_y", INT, 1, min=1, max=MAX_COUNT),
        Param("count_z", INT, 1, min=1, max=MAX_COUNT),
    ],
    copies=8,
    copies_arg="copies",
    pack=_pack,
    gpu_args=(GpuArg("spacing", "vec3"), GpuArg("counts", "vec3"), GpuArg("copies", "int")),
    test_ranges={"spacing": (0.8, 3.0), "count_x": (1, 5), "count_y": (1, 5), "count_z": (1, 5)},
    glsl_name="opRepeatLimited",
    glsl="""
vec3 opRepeatLimited(vec3 p, int copy, vec3 spacing, vec3 counts, int copies) {
    vec3 bits = sdf_copy_bits(copy, step(1.5, counts));
    vec3 s = max(spacing, 1e-6);
    vec3 half_span = 0.5 * (counts - 1.0);
    vec3 cell = clamp(floor(p / s + half_span) + bits, vec3(0.0), counts - 1.0);
    return p - spacing * (cell - half_span);
}""",
)
def op_repeat_limited(p, copy, spacing, counts, copies):
    bits = copy_bits(copy, vec(counts) > 1.5)
    s = np.maximum(vec(spacing), 1e-6)
    n = vec(counts)
    half_span = 0.5 * (n - 1.0)
    cell = np.clip(np.floor(p / s + half_span) + bits, 0.0, n - 1.0)
    return p - vec(spacing) * (cell - half_span)
