"""Torus around the Z axis (Blender's up). Exact: the distance to a circle of radius
`major_radius` in the XY plane, minus the tube radius."""

import numpy as np

from ...bounds import centred
from ...registry import FLOAT, Param, op
from .._np import length


@op(
    id="torus",
    label="Torus",
    category="Primitives",
    bound=lambda q, ch, ctx: centred(
        (q["major_radius"] + q["minor_radius"],) * 2 + (q["minor_radius"],)
    ),
    icon='MESH_TORUS',
    params=[
        Param("major_radius", FLOAT, 0.5, min=0.0, subtype='DISTANCE'),
        Param("minor_radius", FLOAT, 0.15, min=0.0, subtype='DISTANCE'),
    ],
    exact=True,
    glsl_name="sdTorus",
    glsl="""
float sdTorus(vec3 p, float major_radius, float minor_radius) {
    vec2 q = vec2(length(p.xy) - major_radius, p.z);
    return length(q) - minor_radius;
}""",
)
def sd_torus(p, major_radius, minor_radius):
    q = np.stack([length(p[..., :2]) - major_radius, p[..., 2]], axis=-1)
    return length(q) - minor_radius
