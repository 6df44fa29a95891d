"""Difference: `base` with `cutter` carved out, max(base, -cutter). A bound. The carved faces
take the cutter's material, the rest keeps the base's."""

import numpy as np

from ...registry import Kind, op


@op(
    id="difference",
    kind=Kind.COMBINE,
    label="Difference",
    category="Combine",
    bound=lambda q, ch, ctx: ch[0],
    icon='SELECT_SUBTRACT',
    inputs=("base", "cutter"),
    weight_fn=lambda base, cutter, *_: (-cutter > base).astype(float),
    glsl_name="opSubtract",
    glsl="""
float opSubtract(float base, float cutter) {
    return max(base, -cutter);
}
float opSubtractWeight(float base, float cutter) {
    return -cutter > base ? 1.0 : 0.0;
}""",
)
def op_subtract(base, cutter):
    return np.maximum(base, -cutter)
