"""Difference: `base` with `cutter` carved out, max(base, -cutter). A bound. The carved faces
take the cutter's material, the rest keeps the base's."""

import numpy as np

from ...registry import Kind, op


@op(
    id="difference",
    kind=Kind.COMBINE,
    label="Difference",
    category="Combine",
    icon='SELECT_SUBTRACT',
    inputs=("base", "cutter"),
    pick_fn=lambda a, b, *_: -b > a,
    glsl_name="opSubtract",
    glsl="""
float opSubtract(float base, float cutter) {
    return max(base, -cutter);
}
bool opSubtractPick(float base, float cutter) {
    return -cutter > base;
}""",
)
def op_subtract(base, cutter):
    return np.maximum(base, -cutter)
