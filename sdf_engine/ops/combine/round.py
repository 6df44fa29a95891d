"""Round: inflates its child by `radius`, d - r, rounding every edge (Quilez, "distance
functions": rounding). Exact outside when the child is exact, a bound inside; subtracting a
constant leaves the gradient as it is, so 1-Lipschitz."""

from ...registry import FLOAT, Kind, Param, op


@op(
    id="round",
    kind=Kind.COMBINE,
    label="Round",
    category="Deform",
    bound=lambda q, ch, ctx: ch[0].lowered(q["radius"]),
    icon='MOD_SMOOTH',
    description="Grows the body by the radius, rounding its edges and corners",
    inputs=("shape",),
    params=[Param("radius", FLOAT, 0.1, min=0.0, subtype='DISTANCE')],
    lipschitz=1.0,
    glsl_name="opRound",
    glsl="""
float opRound(float d, float radius) {
    return d - radius;
}""",
)
def op_round(d, radius):
    return d - radius
