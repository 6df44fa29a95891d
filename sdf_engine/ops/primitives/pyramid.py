"""Square pyramid: base |x|, |y| <= half_base on z = 0, apex at (0, 0, height). A bound: the
largest of the signed distances to the base plane and the four side planes (exact inside,
an underestimate outside near edges and corners); each is a unit-normal plane, so 1-Lipschitz."""

import numpy as np

from ...bounds import box
from ...registry import FLOAT, Param, op
from .._np import length


def _bound(q, ch, ctx):
    """A maximum of planes grows away from the box no slower than along the direction where it
    grows slowest: straight over the apex (hb / slant), or diagonally below the base, where
    the base and two sides rise together, -z = c and (h a - hb c) / slant = c, 2a^2 + c^2 = 1."""
    hb, h = q["half_base"], q["height"]
    slant = max(float(np.hypot(hb, h)), 1e-8)
    if h <= 1e-6:  # flat: the field is 0 everywhere above the base, no box helps
        return box((-hb, -hb, 0.0), (hb, hb, h), rate=0.0)
    ratio = (slant + hb) / h
    below = 1.0 / float(np.sqrt(1.0 + 2.0 * ratio**2))
    return box((-hb, -hb, 0.0), (hb, hb, h), rate=min(below, hb / slant))


@op(
    id="pyramid",
    label="Pyramid",
    category="Primitives",
    bound=_bound,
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
