"""A chain link in the XY plane: a torus stretched along Y, i.e. a tube of radius
`minor_radius` around a stadium (two half circles of radius `major_radius` joined by straight
sides of length 2 * `half_length`). Exact while minor_radius <= major_radius (Quilez,
"distance functions": link)."""

import numpy as np

from ...bounds import centred
from ...registry import FLOAT, Param, op
from .._np import length


@op(
    id="link",
    label="Link",
    category="Primitives",
    bound=lambda q, ch, ctx: centred(
        (
            q["major_radius"] + q["minor_radius"],
            q["half_length"] + q["major_radius"] + q["minor_radius"],
            q["minor_radius"],
        )
    ),
    icon='LINKED',
    params=[
        Param("half_length", FLOAT, 0.3, min=0.0, subtype='DISTANCE'),
        Param("major_radius", FLOAT, 0.3, min=0.0, subtype='DISTANCE'),
        Param("minor_radius", FLOAT, 0.12, min=0.0, subtype='DISTANCE'),
    ],
    exact=True,
    glsl_name="sdLink",
    glsl="""
float sdLink(vec3 p, float half_length, float major_radius, float minor_radius) {
    // beside the straight part the nearest spine point is level with p; beyond it, on a half
    // circle centred at y = +-half_length
    vec2 q = vec2(p.x, max(abs(p.y) - half_length, 0.0));
    return length(vec2(length(q) - major_radius, p.z)) - minor_radius;
}""",
)
def sd_link(p, half_length, major_radius, minor_radius):
    q = np.stack([p[..., 0], np.maximum(np.abs(p[..., 1]) - half_length, 0.0)], axis=-1)
    return length(np.stack([length(q) - major_radius, p[..., 2]], axis=-1)) - minor_radius
