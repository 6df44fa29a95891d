"""Cone frustum along Z, centred at the origin: radius `radius_bottom` at z = -half_height,
`radius_top` at z = +half_height. Exact: the distance to a trapezoid in the (radial, z)
half-plane, revolved (Quilez, "distance functions": capped cone)."""

import numpy as np

from ...bounds import centred
from ...registry import FLOAT, Param, op
from .._np import length


@op(
    id="capped_cone",
    label="Capped Cone",
    category="Primitives",
    bound=lambda q, ch, ctx: centred(
        (max(q["radius_bottom"], q["radius_top"]),) * 2 + (q["half_height"],)
    ),
    icon='MESH_CONE',
    params=[
        Param("half_height", FLOAT, 0.5, min=0.0, subtype='DISTANCE'),
        Param("radius_bottom", FLOAT, 0.5, min=0.0, subtype='DISTANCE'),
        Param("radius_top", FLOAT, 0.2, min=0.0, subtype='DISTANCE'),
    ],
    exact=True,
    glsl_name="sdCappedCone",
    glsl="""
float sdCappedCone(vec3 p, float half_height, float radius_bottom, float radius_top) {
    vec2 q = vec2(length(p.xy), p.z);
    // the nearer cap is the one on p's side of z = 0: a segment from the axis to its rim
    float cap_radius = q.y < 0.0 ? radius_bottom : radius_top;
    vec2 to_cap = vec2(max(q.x - cap_radius, 0.0), abs(q.y) - half_height);
    // the slanted side: the segment from the bottom rim a to a + side
    vec2 a = vec2(radius_bottom, -half_height);
    vec2 side = vec2(radius_top - radius_bottom, 2.0 * half_height);
    float t = clamp(dot(q - a, side) / max(dot(side, side), 1e-8), 0.0, 1.0);
    vec2 to_side = q - a - t * side;
    // inside iff between the caps and on the axis side of the slanted line
    bool inside = abs(q.y) < half_height && side.y * (q.x - a.x) < side.x * (q.y - a.y);
    float d = sqrt(min(dot(to_cap, to_cap), dot(to_side, to_side)));
    return inside ? -d : d;
}""",
)
def sd_capped_cone(p, half_height, radius_bottom, radius_top):
    q = np.stack([length(p[..., :2]), p[..., 2]], axis=-1)
    cap_radius = np.where(q[..., 1] < 0.0, radius_bottom, radius_top)
    to_cap = np.stack(
        [np.maximum(q[..., 0] - cap_radius, 0.0), np.abs(q[..., 1]) - half_height], axis=-1
    )
    a = np.array([radius_bottom, -half_height])
    side = np.array([radius_top - radius_bottom, 2.0 * half_height])
    t = np.clip((q - a) @ side / max(side @ side, 1e-8), 0.0, 1.0)
    to_side = q - a - t[..., None] * side
    inside = (np.abs(q[..., 1]) < half_height) & (
        side[1] * (q[..., 0] - a[0]) < side[0] * (q[..., 1] - a[1])
    )
    d = np.sqrt(np.minimum(np.sum(to_cap * to_cap, axis=-1), np.sum(to_side * to_side, axis=-1)))
    return np.where(inside, -d, d)
