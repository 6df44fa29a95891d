"""Mix: a linear blend of two fields, (1 - t) a + t b, morphing one body into the other as the
factor t goes from 0 to 1. A bound, not a distance. Its gradient is a convex combination of the
inputs' gradients for t in [0, 1], so it stays 1-Lipschitz. Takes b's material when t > 0.5."""

import numpy as np

from ...bounds import BIG, hull
from ...registry import FLOAT, Kind, Param, op


@op(
    id="mix",
    kind=Kind.COMBINE,
    label="Mix",
    category="Combine",
    # why the unlimited reach: a linear blend feels a child however far it is, so neither child
    # may stand in for itself by its box (that moved the surface and mixed in a wrong material)
    bound=lambda q, ch, ctx: hull(ch).with_(reach=BIG),
    icon='IPO_LINEAR',
    description="Blends the two fields linearly: 0 gives the first body, 1 the second",
    inputs=("a", "b"),
    params=[Param("factor", FLOAT, 0.5, min=0.0, max=1.0, subtype='FACTOR')],
    # The numpy evaluator passes only the distances today; factor defaults to the param default.
    weight_fn=lambda a, b, factor: np.full(np.shape(a), min(max(factor, 0.0), 1.0)),
    lipschitz=1.0,  # weights 1 - t and t, both in [0, 1], summing to 1
    glsl_name="opMix",
    glsl="""
float opMix(float a, float b, float factor) {
    return a * (1.0 - factor) + b * factor;
}
float opMixWeight(float a, float b, float factor) {
    return clamp(factor, 0.0, 1.0);
}""",
)
def op_mix(a, b, factor):
    return a * (1.0 - factor) + b * factor
