"""Equilateral triangular prism along Z, centred at the origin: `size` is the apothem (centre
to the middle of a side) in XY, with a corner on +Y and the opposite side at y = -size.
Exact: the 2-D triangle distance, extruded (Quilez, "distance functions", gives a bound)."""

import numpy as np

from ...bounds import centred
from ...registry import FLOAT, Param, op
from .._np import length

# Normal of the mirror line at -30 degrees from +X, pointing towards +Y.
_MIRROR = np.array([0.5, 0.8660254037844386])
# The right-hand side's outward normal and its direction, from the lower corner to the top.
_NORMAL = np.array([0.8660254037844386, 0.5])
_ALONG = np.array([-0.5, 0.8660254037844386])


@op(
    id="triangular_prism",
    label="Triangular Prism",
    category="Primitives",
    bound=lambda q, ch, ctx: centred((2.0 * q["size"],) * 2 + (q["half_height"],)),
    icon='MESH_CONE',
    params=[
        Param(
            "size",
            FLOAT,
            0.3,
            min=0.0,
            subtype='DISTANCE',
            description="Distance from the centre to the middle of a side (apothem)",
        ),
        Param("half_height", FLOAT, 0.4, min=0.0, subtype='DISTANCE'),
    ],
    exact=True,
    glsl_name="sdTriPrism",
    glsl="""
float sdTriPrism(vec3 p, float size, float half_height) {
    // fold by the triangle's mirrors into the wedge facing the right-hand side: x, then the
    // line through the lower right corner
    const vec2 mirror = vec2(0.5, 0.8660254037844386);
    vec2 q = vec2(abs(p.x), p.y);
    q -= 2.0 * min(dot(q, mirror), 0.0) * mirror;
    // signed distance to that side: centred at size * normal, half as long as sqrt(3) * size
    float along = dot(q, vec2(-0.5, 0.8660254037844386));
    float across = dot(q, vec2(0.8660254037844386, 0.5)) - size;
    float half_side = size * 1.7320508075688772;
    float d = length(vec2(along - clamp(along, -half_side, half_side), across));
    vec2 w = vec2(across < 0.0 ? -d : d, abs(p.z) - half_height);
    // extrude: the 2-D box combination of the triangle and the slab |z| <= half_height
    return min(max(w.x, w.y), 0.0) + length(max(w, 0.0));
}""",
)
def sd_triangular_prism(p, size, half_height):
    q = np.stack([np.abs(p[..., 0]), p[..., 1]], axis=-1)
    q = q - 2.0 * np.minimum(q @ _MIRROR, 0.0)[..., None] * _MIRROR
    along = q @ _ALONG
    across = q @ _NORMAL - size
    half_side = size * 1.7320508075688772
    d = length(np.stack([along - np.clip(along, -half_side, half_side), across], axis=-1))
    w = np.stack([np.where(across < 0.0, -d, d), np.abs(p[..., 2]) - half_height], axis=-1)
    return np.minimum(np.max(w, axis=-1), 0.0) + length(np.maximum(w, 0.0))
