"""Capped cylinder along Z, centred at the origin. Exact: the 2-D box distance in the
(radial, axial) half-plane (Quilez, "distance functions": capped cylinder)."""

import numpy as np

from ...bounds import centred
from ...registry import FLOAT, Param, op
from .._np import length


@op(
    id="cylinder",
    label="Cylinder",
    category="Primitives",
    bound=lambda q, ch, ctx: centred((q["radius"], q["radius"], q["half_height"])),
    icon='MESH_CYLINDER',
    params=[
        Param("radius", FLOAT, 0.4, min=0.0, subtype='DISTANCE'),
        Param("half_height", FLOAT, 0.5, min=0.0, subtype='DISTANCE'),
    ],
    exact=True,
    glsl_name="sdCylinder",
    glsl="""
float sdCylinder(vec3 p, float radius, float half_height) {
    vec2 d = abs(vec2(length(p.xy), p.z)) - vec2(radius, half_height);
    return min(max(d.x, d.y), 0.0) + length(max(d, 0.0));
}""",
)
def sd_cylinder(p, radius, half_height):
    d = np.abs(np.stack([length(p[..., :2]), p[..., 2]], axis=-1)) - np.array([radius, half_height])
    return np.minimum(np.max(d, axis=-1), 0.0) + length(np.maximum(d, 0.0))
