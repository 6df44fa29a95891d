"""Onion: hollows its child into a shell of half-thickness `thickness` around its surface,
|d| - t (Quilez, "distance functions": onion). Exact outside the shell when the child is exact, a
bound inside; |.| is 1-Lipschitz, so the op is too."""

import numpy as np

from ...registry import FLOAT, Kind, Param, op


@op(
    id="onion",
    kind=Kind.COMBINE,
    label="Onion",
    category="Deform",
    bound=lambda q, ch, ctx: ch[0].lowered(q["thickness"]),
    icon='MOD_SOLIDIFY',
    description="Turns the body into a shell that reaches the thickness to either side of it",
    inputs=("shape",),
    params=[Param("thickness", FLOAT, 0.05, min=0.0, subtype='DISTANCE')],
    lipschitz=1.0,
    glsl_name="opOnion",
    glsl="""
float opOnion(float d, float thickness) {
    return abs(d) - thickness;
}""",
)
def op_onion(d, thickness):
    return np.abs(d) - thickness
