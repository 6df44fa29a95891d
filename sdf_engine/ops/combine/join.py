"""Join: any number of bodies in one node, as Geometry Nodes' Join Geometry, by union or by
smooth union. Where many inputs share a topology the tracer loops over their values and asks a
grid which of them can matter at a point (joins.py), so a thousand bodies cost about one.

Union is min over the inputs (exact outside them). Smooth Union blends the nearest body with
the second nearest: with m1 <= m2 the two smallest distances, m1 - k/4 h^2 where
h = max(k - (m2 - m1), 0) / k (Quilez's quadratic smooth minimum of the two). For two inputs
that is exactly the Smooth Union node. It does not depend on the order of the links, bodies
farther than m1 + k have no effect (so a grid may leave them out and the field stays exactly
the same), it lies at most k/4 below the union, and its gradient (1 - h/2) grad m1 +
h/2 grad m2 is a convex combination: the field stays 1-Lipschitz, however many bodies meet."""

import numpy as np

from ...bounds import hull
from ...registry import FLOAT, INT, Kind, Param, op

MODES = (
    ('UNION', "Union", "The nearest body at every point"),
    ('SMOOTH_UNION', "Smooth Union", "Each body blends into its nearest neighbour"),
)


def two_nearest(distances: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K, N) distances -> the smallest and the second smallest per point (1e30 when K = 1)."""
    if len(distances) == 1:
        return distances[0], np.full(distances.shape[1:], 1e30)
    part = np.partition(distances, 1, axis=0)
    return part[0], part[1]


def _bound(q, children, ctx):
    box = hull(children)
    return box.lowered(q["k"] / 4.0, reach=q["k"]) if q["mode"] == 1 else box


def _weight(distances, mode, k):
    """The second nearest body's share of the material: the Smooth Union node's weight."""
    m1, m2 = two_nearest(np.asarray(distances, dtype=np.float64))
    if mode == 0:
        return np.zeros_like(m1)
    return np.clip(0.5 - 0.5 * (m2 - m1) / max(k, 1e-8), 0.0, 0.5)


@op(
    id="join",
    kind=Kind.COMBINE,
    label="Join",
    category="Combine",
    bound=_bound,
    icon='NODE_COMPOSITING',
    description="Any number of bodies in one node, by union or by smooth union",
    inputs=("shapes",),
    variadic=True,
    params=[
        Param("mode", INT, 0, min=0, max=len(MODES) - 1, items=MODES),
        Param("k", FLOAT, 0.25, min=0.0, subtype='DISTANCE', label="Blend Radius"),
    ],
    weight_fn=_weight,
    glsl_name="opJoin",
    glsl="""
// The two smallest distances so far, m.x <= m.y, after one more body at distance d.
vec2 opJoinPush(vec2 m, float d) {
    return d < m.x ? vec2(d, m.x) : vec2(m.x, min(m.y, d));
}
float opJoin(vec2 m, int mode, float k) {
    if (mode == 0) {
        return m.x;
    }
    float h = max(k - (m.y - m.x), 0.0) / max(k, 1e-8);
    return m.x - h * h * k * 0.25;
}
float opJoinWeight(vec2 m, int mode, float k) {
    return mode == 0 ? 0.0 : clamp(0.5 - 0.5 * (m.y - m.x) / max(k, 1e-8), 0.0, 0.5);
}""",
)
def op_join(distances, mode, k):
    """(K, N) distances of the K inputs -> (N,)."""
    m1, m2 = two_nearest(np.asarray(distances, dtype=np.float64))
    if mode == 0:
        return m1
    h = np.maximum(k - (m2 - m1), 0.0) / max(k, 1e-8)
    return m1 - h * h * k * 0.25
