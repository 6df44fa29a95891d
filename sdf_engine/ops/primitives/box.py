"""Axis-aligned box centred at the origin. Exact (Quilez, "distance functions": box):
outside, the length of the positive part of |p| - b; inside, the largest (negative) component."""

import numpy as np

from ...bounds import centred
from ...registry import VEC3, Param, op
from .._np import length, vec


@op(
    id="box",
    label="Box",
    category="Primitives",
    bound=lambda q, ch, ctx: centred(q["half_size"]),
    icon='MESH_CUBE',
    params=[Param("half_size", VEC3, (0.5, 0.5, 0.5), min=0.0, subtype='XYZ')],
    exact=True,
    glsl_name="sdBox",
    glsl="""
float sdBox(vec3 p, vec3 half_size) {
    vec3 q = abs(p) - half_size;
    return length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0);
}""",
)
def sd_box(p, half_size):
    q = np.abs(p) - vec(half_size)
    return length(np.maximum(q, 0.0)) + np.minimum(np.max(q, axis=-1), 0.0)
