"""Chamfer difference: `base` with `cutter` carved out and the cut edge bevelled at 45 degrees,
the chamfer intersection of base and -cutter: max(base, -cutter, (base - cutter + r)/√2). A
bound. The bevel term's gradient (∇base - ∇cutter)/√2 has norm up to √2, so L = √2."""

import math

import numpy as np

from ...registry import FLOAT, Kind, Param, op


@op(
    id="chamfer_difference",
    kind=Kind.COMBINE,
    label="Chamfer Difference",
    category="Combine",
    bound=lambda q, ch, ctx: ch[0].with_(reach=q["radius"]),
    icon='MOD_BEVEL',
    description="Carves the cutter out of the base with a flat 45-degree bevel on the cut edge",
    inputs=("base", "cutter"),
    params=[Param("radius", FLOAT, 0.1, min=0.0, subtype='DISTANCE')],
    weight_fn=lambda base, cutter, *_: (-cutter > base).astype(float),
    lipschitz=math.sqrt(2.0),  # tight where ∇base and -∇cutter align
    glsl_name="opChamferSubtract",
    glsl="""
float opChamferSubtract(float base, float cutter, float radius) {
    return max(max(base, -cutter), (base - cutter + radius) * 0.70710678118654752);
}
float opChamferSubtractWeight(float base, float cutter, float radius) {
    return -cutter > base ? 1.0 : 0.0;
}""",
)
def op_chamfer_subtract(base, cutter, radius):
    return np.maximum(np.maximum(base, -cutter), (base - cutter + radius) * 0.70710678118654752)
