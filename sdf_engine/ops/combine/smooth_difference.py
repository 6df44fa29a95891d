"""Smooth difference: `base` with `cutter` carved out and the cut edge rounded over the blend
radius `k`, the quadratic smooth maximum of base and -cutter (Quilez, "smooth minimum"). A bound:
its gradient is a convex combination of the inputs' gradients, so it stays 1-Lipschitz."""

import numpy as np

from ...registry import FLOAT, Kind, Param, op


@op(
    id="smooth_difference",
    kind=Kind.COMBINE,
    label="Smooth Difference",
    category="Combine",
    bound=lambda q, ch, ctx: ch[0].with_(reach=q["k"]),
    icon='SELECT_SUBTRACT',
    description="Carves the cutter out of the base, rounding the cut edge over the blend radius",
    inputs=("base", "cutter"),
    params=[Param("k", FLOAT, 0.25, min=0.0, subtype='DISTANCE', label="Blend Radius")],
    weight_fn=lambda base, cutter, k: np.clip(
        0.5 + 0.5 * (-cutter - base) / max(k, 1e-8), 0.0, 1.0
    ),
    lipschitz=1.0,  # smax(base, -cutter): weights 1 - h/2 and h/2 on the two gradients
    glsl_name="opSmoothSubtract",
    glsl="""
float opSmoothSubtract(float base, float cutter, float k) {
    float h = max(k - abs(base + cutter), 0.0) / max(k, 1e-8);
    return max(base, -cutter) + h * h * k * 0.25;
}
float opSmoothSubtractWeight(float base, float cutter, float k) {
    return clamp(0.5 + 0.5 * (-cutter - base) / max(k, 1e-8), 0.0, 1.0);
}""",
)
def op_smooth_subtract(base, cutter, k):
    h = np.maximum(k - np.abs(base + cutter), 0.0) / max(k, 1e-8)
    return np.maximum(base, -cutter) + h * h * k * 0.25
