"""Chamfer union: the union with its crease cut by a 45-degree bevel, min(a, b, (a + b - r)/√2)
(for two perpendicular planes the last term is the distance to the bevel plane). A bound. The
bevel term's gradient is (∇a + ∇b)/√2, of norm up to √2 where the gradients align, so L = √2."""

import math

import numpy as np

from ...bounds import hull
from ...registry import FLOAT, Kind, Param, op


@op(
    id="chamfer_union",
    kind=Kind.COMBINE,
    label="Chamfer Union",
    category="Combine",
    bound=lambda q, ch, ctx: hull(ch).lowered(q["radius"]),
    icon='MOD_BEVEL',
    description="The union of two bodies with a flat 45-degree bevel along their crease",
    inputs=("a", "b"),
    params=[Param("radius", FLOAT, 0.1, min=0.0, subtype='DISTANCE')],
    weight_fn=lambda a, b, *_: (b < a).astype(float),
    lipschitz=math.sqrt(2.0),  # tight: two parallel half-spaces make the bevel term √2-steep
    glsl_name="opChamferUnion",
    glsl="""
float opChamferUnion(float a, float b, float radius) {
    return min(min(a, b), (a + b - radius) * 0.70710678118654752);
}
float opChamferUnionWeight(float a, float b, float radius) {
    return b < a ? 1.0 : 0.0;
}""",
)
def op_chamfer_union(a, b, radius):
    return np.minimum(np.minimum(a, b), (a + b - radius) * 0.70710678118654752)
