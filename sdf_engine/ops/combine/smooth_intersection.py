"""Smooth intersection with blend radius `k`: the quadratic polynomial smooth maximum (Quilez,
"smooth minimum", mirrored: smax(a, b) = -smin(-a, -b)). A bound: it lies above max(a, b) by at
most k/4, and its gradient is a convex combination of the inputs' gradients, so 1-Lipschitz."""

import numpy as np

from ...bounds import intersect
from ...registry import FLOAT, Kind, Param, op


@op(
    id="smooth_intersection",
    kind=Kind.COMBINE,
    label="Smooth Intersection",
    category="Combine",
    bound=lambda q, ch, ctx: intersect(ch).with_(reach=q["k"]),
    icon='SELECT_INTERSECT',
    description="The common part of two bodies, with the crease rounded over the blend radius",
    inputs=("a", "b"),
    params=[Param("k", FLOAT, 0.25, min=0.0, subtype='DISTANCE', label="Blend Radius")],
    weight_fn=lambda a, b, k: np.clip(0.5 + 0.5 * (b - a) / max(k, 1e-8), 0.0, 1.0),
    lipschitz=1.0,  # d/da = 1 - h/2, d/db = h/2 (h in [0, 1]): weights of a convex combination
    glsl_name="opSmoothIntersection",
    glsl="""
float opSmoothIntersection(float a, float b, float k) {
    float h = max(k - abs(a - b), 0.0) / max(k, 1e-8);
    return max(a, b) + h * h * k * 0.25;
}
float opSmoothIntersectionWeight(float a, float b, float k) {
    return clamp(0.5 + 0.5 * (b - a) / max(k, 1e-8), 0.0, 1.0);
}""",
)
def op_smooth_intersection(a, b, k):
    h = np.maximum(k - np.abs(a - b), 0.0) / max(k, 1e-8)
    return np.maximum(a, b) + h * h * k * 0.25
