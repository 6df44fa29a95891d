"""Square pyramid: base |x|, |y| <= half_base on z = 0, apex at (0, 0, height). A bound: the
largest of the signed distances to the base plane and the four side planes (exact inside,
an underestimate outside near edges and corners); each is a unit-normal plane, so 1-Lipschitz."""

import numpy as np

from ...registry import FLOAT, Param, op
from .._np import length


@op(
    id="pyramid",
    label="Pyramid",
    category="Primitives",
    icon='CONE',
    params=[
        Param("half_base", FLOAT, 0.5, min=0.0, subtype='DISTANCE'),
        Param("height", FLOAT, 0.8, min=0.0, subtype='DISTANCE'),
    ],
    exact=False,
    glsl_name="sdPyramid",
    glsl="""
float sdPyramid(vec3 p, float half_base, float height) {
    vec2 q = abs(p.xy);  // the four sides mirror into the +x and +y ones
    // the +x side holds the base edge x = half_base and the apex: its normal is
    // (height, 0, half_base) / slant; the +y side is the same with y, so take the larger
    float slant = max(length(vec2(half_base, height)), 1e-8);
    float sides = (height * max(q.x, q.y) + half_base * p.z - height * half_base) / slant;
    return max(-p.z, sides);
}""",
)
def sd_pyramid(p, half_base, height):
    q = np.abs(p[..., :2])
    slant = max(float(length(np.array([half_base, height]))), 1e-8)
    sides = (height * np.max(q, axis=-1) + half_base * p[..., 2] - height * half_base) / slant
    return np.maximum(-p[..., 2], sides)
