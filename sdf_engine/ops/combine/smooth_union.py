"""Smooth union with blend radius `k`: the quadratic polynomial smooth minimum (Quilez,
"smooth minimum"). A bound: it lies below min(a, b) by at most k/4, and its gradient is a
convex combination of the inputs' gradients, so it stays 1-Lipschitz. k = 0 is the union."""

import numpy as np

from ...bounds import hull
from ...registry import FLOAT, Kind, Param, op


@op(
    id="smooth_union",
    kind=Kind.COMBINE,
    label="Smooth Union",
    category="Combine",
    bound=lambda q, ch, ctx: hull(ch).lowered(q["k"] / 4.0, reach=q["k"]),
    icon='MOD_FLUIDSIM',
    inputs=("a", "b"),
    params=[Param("k", FLOAT, 0.25, min=0.0, subtype='DISTANCE', label="Blend Radius")],
    weight_fn=lambda a, b, k: np.clip(0.5 + 0.5 * (a - b) / max(k, 1e-8), 0.0, 1.0),
    glsl_name="opSmoothUnion",
    glsl="""
float opSmoothUnion(float a, float b, float k) {
    float h = max(k - abs(a - b), 0.0) / max(k, 1e-8);
    return min(a, b) - h * h * k * 0.25;
}
float opSmoothUnionWeight(float a, float b, float k) {
    return clamp(0.5 + 0.5 * (a - b) / max(k, 1e-8), 0.0, 1.0);
}""",
)
def op_smooth_union(a, b, k):
    h = np.maximum(k - np.abs(a - b), 0.0) / max(k, 1e-8)
    return np.minimum(a, b) - h * h * k * 0.25
