"""Bend in the XZ plane, about the Y axis: the slice at x turned by rate * x in the XZ plane, so
a bar lying along X curls both ends towards +Z for a positive rate. A bound. The Jacobian is the
rotation plus a rank-one term of norm |rate| r (r = |(x, z)| <= radius): L = 1 + |rate| radius.
The distance is divided by L here, so only this body takes the shorter steps, not the scene."""

import numpy as np

from ...bounds import around_axis
from ...registry import FLOAT, GpuArg, Kind, Param, op


def lipschitz_factor(params) -> float:
    # Tight: at x = 0 the Jacobian is diag(1 + rate z, 1, 1) in (x, y, z).
    return 1.0 + abs(params["rate"]) * params["radius"]


def _pack(params, ctx):
    return {"rate": params["rate"], "inv_l": 1.0 / lipschitz_factor(params)}


@op(
    id="bend",
    kind=Kind.DOMAIN,
    label="Bend",
    category="Deform",
    # the box of its rotations about Y
    bound=lambda q, ch, ctx: around_axis(ch[0], 1).divided(lipschitz_factor(q)),
    icon='MOD_SIMPLEDEFORM',
    description="Bends the body along X towards +Z, turning each slice by the rate times its x",
    inputs=("shape",),
    params=[
        Param("rate", FLOAT, 0.5, subtype='ANGLE', description="Angle turned per unit along X"),
        Param(
            "radius",
            FLOAT,
            1.0,
            min=0.01,
            subtype='DISTANCE',
            description="How far from the Y axis the body reaches; the step bound holds within it",
        ),
    ],
    pack=_pack,
    gpu_args=(GpuArg("rate", "float"), GpuArg("inv_l", "float")),  # radius only sets L
    step_factor=lipschitz_factor,  # divided out in opBendPost
    bound_region=lambda params: params["radius"],
    glsl_name="opBend",
    post_glsl_name="opBendPost",
    glsl="""
vec3 opBend(vec3 p, float rate, float inv_l) {
    float angle = rate * p.x;
    float c = cos(angle);
    float s = sin(angle);
    return vec3(c * p.x + s * p.z, p.y, c * p.z - s * p.x);
}
float opBendPost(float d, float rate, float inv_l) {
    return d * inv_l;
}""",
    post_fn=lambda d, rate, inv_l: d * inv_l,
)
def op_bend(p, rate, inv_l):
    angle = rate * p[:, 0]
    c = np.cos(angle)
    s = np.sin(angle)
    return np.stack([c * p[:, 0] + s * p[:, 2], p[:, 1], c * p[:, 2] - s * p[:, 0]], axis=-1)
