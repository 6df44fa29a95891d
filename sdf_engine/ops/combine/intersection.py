"""Intersection: the farther of two bodies. A bound (exact only inside); takes the material of
the body whose surface bounds the result."""

import numpy as np

from ...bounds import intersect
from ...registry import Kind, op


@op(
    id="intersection",
    kind=Kind.COMBINE,
    label="Intersection",
    category="Combine",
    bound=lambda q, ch, ctx: intersect(ch),
    icon='SELECT_INTERSECT',
    inputs=("a", "b"),
    weight_fn=lambda a, b, *_: (b > a).astype(float),
    glsl_name="opIntersection",
    glsl="""
float opIntersection(float a, float b) {
    return max(a, b);
}
float opIntersectionWeight(float a, float b) {
    return b > a ? 1.0 : 0.0;
}""",
)
def op_intersection(a, b):
    return np.maximum(a, b)
