"""Intersection: the farther of two bodies. A bound (exact only inside); takes the material of
the body whose surface bounds the result."""

import numpy as np

from ...registry import Kind, op


@op(
    id="intersection",
    kind=Kind.COMBINE,
    label="Intersection",
    category="Combine",
    icon='SELECT_INTERSECT',
    inputs=("a", "b"),
    pick_fn=lambda a, b, *_: b > a,
    glsl_name="opIntersection",
    glsl="""
float opIntersection(float a, float b) {
    return max(a, b);
}
bool opIntersectionPick(float a, float b) {
    return b > a;
}""",
)
def op_intersection(a, b):
    return np.maximum(a, b)
