"""Capsule along Z: the points within `radius` of the segment from (0, 0, -half_height) to
(0, 0, half_height). Exact: the distance to the segment minus the radius (Quilez, "distance
functions": capsule)."""

import numpy as np

from ...bounds import centred
from ...registry import FLOAT, Param, op
from .._np import length


@op(
    id="capsule",
    label="Capsule",
    category="Primitives",
    bound=lambda q, ch, ctx: centred((q["radius"], q["radius"], q["half_height"] + q["radius"])),
    icon='MESH_CAPSULE',
    params=[
        Param("half_height", FLOAT, 0.4, min=0.0, subtype='DISTANCE'),
        Param("radius", FLOAT, 0.3, min=0.0, subtype='DISTANCE'),
    ],
    exact=True,
    glsl_name="sdCapsule",
    glsl="""
float sdCapsule(vec3 p, float half_height, float radius) {
    // the nearest point of the segment: p's height, clamped to the ends
    vec3 q = vec3(p.xy, p.z - clamp(p.z, -half_height, half_height));
    return length(q) - radius;
}""",
)
def sd_capsule(p, half_height, radius):
    q = np.stack(
        [p[..., 0], p[..., 1], p[..., 2] - np.clip(p[..., 2], -half_height, half_height)], axis=-1
    )
    return length(q) - radius
