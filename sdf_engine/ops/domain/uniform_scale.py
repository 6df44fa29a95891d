"""Uniform scale: the child scaled by `scale` about the origin, evaluated at p / s and its
distance multiplied by s. Exact when the child is: distances scale with the body. The map
shrinks by 1/s and the correction stretches by s, so L = 1."""

import numpy as np

from ...bounds import affine
from ...registry import FLOAT, Kind, Param, op

MIN_SCALE = 1e-4  # why: a zero scale collapses the body and divides by zero


@op(
    id="uniform_scale",
    kind=Kind.DOMAIN,
    label="Uniform Scale",
    category="Deform",
    bound=lambda q, ch, ctx: affine(
        ch[0], np.eye(3) * max(q["scale"], 1e-4), (0.0, 0.0, 0.0)
    ).with_(scale=max(q["scale"], 1e-4)),
    icon='CON_SIZELIKE',
    description="Scales the body by the same factor on every axis, keeping exact distances",
    inputs=("shape",),
    params=[Param("scale", FLOAT, 1.0, min=MIN_SCALE)],
    exact=True,
    lipschitz=1.0,
    glsl_name="opUniformScale",
    post_glsl_name="opUniformScalePost",
    glsl="""
vec3 opUniformScale(vec3 p, float scale) {
    return p / max(scale, 1e-4);
}
float opUniformScalePost(float d, float scale) {
    return d * max(scale, 1e-4);
}""",
    post_fn=lambda d, scale: d * max(scale, MIN_SCALE),
)
def op_uniform_scale(p, scale):
    return np.asarray(p, dtype=np.float64) / max(scale, MIN_SCALE)
