"""Regular hexagonal prism along Z, centred at the origin: `radius` is the apothem (centre to
the middle of a side) in XY, with flat sides facing +-Y and corners on +-X. Exact: the 2-D
hexagon distance, extruded (Quilez, "distance functions": hexagonal prism)."""

import numpy as np

from ...bounds import centred
from ...registry import FLOAT, Param, op
from .._np import length

# Normal of the mirror line at 60 degrees from +X, pointing towards +Y.
_MIRROR = np.array([-0.8660254037844386, 0.5])


@op(
    id="hexagonal_prism",
    label="Hexagonal Prism",
    category="Primitives",
    bound=lambda q, ch, ctx: centred((1.1547006 * q["radius"],) * 2 + (q["half_height"],)),
    icon='MESH_CYLINDER',
    params=[
        Param(
            "radius",
            FLOAT,
            0.4,
            min=0.0,
            subtype='DISTANCE',
            description="Distance from the centre to the middle of a side (apothem)",
        ),
        Param("half_height", FLOAT, 0.4, min=0.0, subtype='DISTANCE'),
    ],
    exact=True,
    glsl_name="sdHexPrism",
    glsl="""
float sdHexPrism(vec3 p, float radius, float half_height) {
    // fold by the hexagon's mirrors into the wedge facing the +Y side: both axes, then the
    // line at 60 degrees from +X
    const vec2 mirror = vec2(-0.8660254037844386, 0.5);
    vec2 q = abs(p.xy);
    q -= 2.0 * min(dot(q, mirror), 0.0) * mirror;
    // signed distance to that side: the segment y = radius, |x| <= radius / sqrt(3)
    float half_side = radius * 0.5773502691896258;
    float across = q.y - radius;
    float d = length(vec2(q.x - clamp(q.x, -half_side, half_side), across));
    vec2 w = vec2(across < 0.0 ? -d : d, abs(p.z) - half_height);
    // extrude: the 2-D box combination of the hexagon and the slab |z| <= half_height
    return min(max(w.x, w.y), 0.0) + length(max(w, 0.0));
}""",
)
def sd_hexagonal_prism(p, radius, half_height):
    q = np.abs(p[..., :2])
    q = q - 2.0 * np.minimum(q @ _MIRROR, 0.0)[..., None] * _MIRROR
    half_side = radius * 0.5773502691896258
    across = q[..., 1] - radius
    d = length(np.stack([q[..., 0] - np.clip(q[..., 0], -half_side, half_side), across], axis=-1))
    w = np.stack([np.where(across < 0.0, -d, d), np.abs(p[..., 2]) - half_height], axis=-1)
    return np.minimum(np.max(w, axis=-1), 0.0) + length(np.maximum(w, 0.0))
