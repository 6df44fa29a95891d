"""Elongate: stretches the child by cutting it at the origin's planes and inserting straight
sections, p - clamp(p, -h, h) (Quilez, "distance functions": elongation). Exact outside when the
child is exact, a bound inside. Each component has slope 0 or 1, so L = 1."""

import numpy as np

from ...registry import VEC3, Kind, Param, op
from .._np import vec


@op(
    id="elongate",
    kind=Kind.DOMAIN,
    label="Elongate",
    category="Deform",
    bound=lambda q, ch, ctx: ch[0].grow(np.abs(q["half_length"])),
    icon='FULLSCREEN_ENTER',
    description="Stretches the body along each axis by twice the half length, keeping its ends",
    inputs=("shape",),
    params=[Param("half_length", VEC3, (0.25, 0.0, 0.0), min=0.0, subtype='XYZ')],
    lipschitz=1.0,
    glsl_name="opElongate",
    glsl="""
vec3 opElongate(vec3 p, vec3 half_length) {
    return p - clamp(p, -half_length, half_length);
}""",
)
def op_elongate(p, half_length):
    h = vec(half_length)
    return p - np.clip(p, -h, h)
