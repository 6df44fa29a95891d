"""Chamfer intersection: the intersection with its edge cut by a 45-degree bevel,
max(a, b, (a + b + r)/√2). A bound. The bevel term's gradient is (∇a + ∇b)/√2, of norm up to
√2 where the two gradients align, so L = √2."""

import math

import numpy as np

from ...bounds import intersect
from ...registry import FLOAT, Kind, Param, op


@op(
    id="chamfer_intersection",
    kind=Kind.COMBINE,
    label="Chamfer Intersection",
    category="Combine",
    bound=lambda q, ch, ctx: intersect(ch).with_(reach=q["radius"]),
    icon='MOD_BEVEL',
    description="The common part of two bodies with a flat 45-degree bevel along their edge",
    inputs=("a", "b"),
    params=[Param("radius", FLOAT, 0.1, min=0.0, subtype='DISTANCE')],
    weight_fn=lambda a, b, *_: (b > a).astype(float),
    lipschitz=math.sqrt(2.0),  # tight: two parallel half-spaces make the bevel term √2-steep
    glsl_name="opChamferIntersection",
    glsl="""
float opChamferIntersection(float a, float b, float radius) {
    return max(max(a, b), (a + b + radius) * 0.70710678118654752);
}
float opChamferIntersectionWeight(float a, float b, float radius) {
    return b > a ? 1.0 : 0.0;
}""",
)
def op_chamfer_intersection(a, b, radius):
    return np.maximum(np.maximum(a, b), (a + b + radius) * 0.70710678118654752)
