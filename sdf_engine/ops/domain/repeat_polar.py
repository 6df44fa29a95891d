"""Polar repetition: `count` copies of the child around the Z axis, the first on +X. The union
of the two nearest sectors, so a child that fits its sector keeps the field continuous;
rotations are isometries, so it stays 1-Lipschitz."""

import math

import numpy as np

from ...bounds import around_axis
from ...registry import INT, Kind, Param, op


@op(
    id="repeat_polar",
    kind=Kind.DOMAIN,
    label="Repeat Polar",
    category="Deform",
    bound=lambda q, ch, ctx: around_axis(ch[0]),
    icon='MOD_SCREW',
    inputs=("shape",),
    params=[Param("count", INT, 6, min=1, max=10000)],
    copies=2,
    glsl_name="opRepeatPolar",
    glsl="""
vec3 opRepeatPolar(vec3 p, int copy, int count) {
    float sector = 6.28318530718 / float(max(count, 1));
    float k = floor(atan(p.y, p.x) / sector) + float(copy);
    float c = cos(k * sector);
    float s = sin(k * sector);
    return vec3(c * p.x + s * p.y, -s * p.x + c * p.y, p.z);
}""",
)
def op_repeat_polar(p, copy, count):
    sector = 2.0 * math.pi / max(count, 1)
    k = np.floor(np.arctan2(p[:, 1], p[:, 0]) / sector) + copy
    c, s = np.cos(k * sector), np.sin(k * sector)
    return np.stack([c * p[:, 0] + s * p[:, 1], -s * p[:, 0] + c * p[:, 1], p[:, 2]], axis=-1)
