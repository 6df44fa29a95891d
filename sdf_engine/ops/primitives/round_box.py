"""Box with rounded edges, centred at the origin: the box shrunk by `radius`, then offset by it,
so `half_size` stays the outer extent. Exact: offsetting a convex set subtracts the radius from
its distance everywhere (Quilez, "distance functions": round box)."""

import numpy as np

from ...bounds import centred
from ...registry import FLOAT, VEC3, Param, op
from .._np import length, vec


@op(
    id="round_box",
    label="Rounded Box",
    category="Primitives",
    bound=lambda q, ch, ctx: centred(q["half_size"]),
    icon='MESH_CUBE',
    params=[
        Param("half_size", VEC3, (0.5, 0.4, 0.3), min=0.0, subtype='XYZ'),
        Param("radius", FLOAT, 0.1, min=0.0, subtype='DISTANCE'),
    ],
    exact=True,
    glsl_name="sdRoundBox",
    glsl="""
float sdRoundBox(vec3 p, vec3 half_size, float radius) {
    // a radius beyond the smallest half size would need a box of negative size
    float r = min(radius, min(half_size.x, min(half_size.y, half_size.z)));
    vec3 q = abs(p) - (half_size - r);
    return length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0) - r;
}""",
)
def sd_round_box(p, half_size, radius):
    r = min(radius, min(half_size))
    q = np.abs(p) - (vec(half_size) - r)
    return length(np.maximum(q, 0.0)) + np.minimum(np.max(q, axis=-1), 0.0) - r
