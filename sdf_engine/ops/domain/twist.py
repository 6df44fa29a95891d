"""Twist about Z: the cross-section at height z turned by rate * z (right-handed about +Z); the
child is read at the point turned back. A bound. The Jacobian is the rotation plus a rank-one
column of norm w = |rate| r (r = distance to the axis <= radius); its norm L is w/2 + √(1 + w²/4).
The distance is divided by L here, so only this body takes the shorter steps, not the scene."""

import math

import numpy as np

from ...bounds import around_axis
from ...registry import FLOAT, GpuArg, Kind, Param, op


def lipschitz_factor(params) -> float:
    # J^T J = [[I2, R^T u], [u^T R, 1 + w^2]] with |u| = w: its largest eigenvalue is
    # (w/2 + sqrt(1 + w^2/4))^2 (<= (1 + w)^2, the triangle inequality's bound).
    w = abs(params["rate"]) * params["radius"]
    return w / 2.0 + math.sqrt(1.0 + w * w / 4.0)


def _pack(params, ctx):
    return {"rate": params["rate"], "inv_l": 1.0 / lipschitz_factor(params)}


@op(
    id="twist",
    kind=Kind.DOMAIN,
    label="Twist",
    category="Deform",
    bound=lambda q, ch, ctx: around_axis(ch[0]).divided(lipschitz_factor(q)),
    icon='MOD_SCREW',
    description="Twists the body about the Z axis, turning each slice by the rate times its height",
    inputs=("shape",),
    params=[
        Param("rate", FLOAT, 1.0, subtype='ANGLE', description="Angle turned per unit of height"),
        Param(
            "radius",
            FLOAT,
            1.0,
            min=0.01,
            subtype='DISTANCE',
            description="How far from the Z axis the body reaches; the step bound holds within it",
        ),
    ],
    pack=_pack,
    gpu_args=(GpuArg("rate", "float"), GpuArg("inv_l", "float")),  # radius only sets L
    step_factor=lipschitz_factor,  # divided out in opTwistPost
    bound_region=lambda params: params["radius"],
    glsl_name="opTwist",
    post_glsl_name="opTwistPost",
    glsl="""
vec3 opTwist(vec3 p, float rate, float inv_l) {
    float angle = rate * p.z;
    float c = cos(angle);
    float s = sin(angle);
    return vec3(c * p.x + s * p.y, c * p.y - s * p.x, p.z);
}
float opTwistPost(float d, float rate, float inv_l) {
    return d * inv_l;
}""",
    post_fn=lambda d, rate, inv_l: d * inv_l,
)
def op_twist(p, rate, inv_l):
    angle = rate * p[:, 2]
    c = np.cos(angle)
    s = np.sin(angle)
    return np.stack([c * p[:, 0] + s * p[:, 1], c * p[:, 1] - s * p[:, 0], p[:, 2]], axis=-1)
