"""Union: the nearer of two bodies. Exact outside both (Hart 1996); takes the nearer material."""

import numpy as np

from ...bounds import hull
from ...registry import Kind, op


@op(
    id="union",
    kind=Kind.COMBINE,
    label="Union",
    category="Combine",
    bound=lambda q, ch, ctx: hull(ch),
    icon='SELECT_EXTEND',
    inputs=("a", "b"),
    join_mode=0,  # a tree of unions is one Join (joins.flatten): min is associative
    weight_fn=lambda a, b, *_: (b < a).astype(float),
    glsl_name="opUnion",
    glsl="""
float opUnion(float a, float b) {
    return min(a, b);
}
float opUnionWeight(float a, float b) {
    return b < a ? 1.0 : 0.0;
}""",
)
def op_union(a, b):
    return np.minimum(a, b)
