"""An arc of a torus in the XY plane, symmetric about +Y, spanning `angle` radians to each
side (Quilez, "distance functions": capped torus). Exact while the tube does not overlap
itself: the distance to the arc of radius `major_radius`, minus the tube radius."""

import math

import numpy as np

from ...bounds import centred
from ...registry import FLOAT, Param, op
from .._np import length


@op(
    id="capped_torus",
    label="Capped Torus",
    category="Primitives",
    bound=lambda q, ch, ctx: centred(
        (q["major_radius"] + q["minor_radius"],) * 2 + (q["minor_radius"],)
    ),
    icon='MESH_TORUS',
    params=[
        Param("major_radius", FLOAT, 0.5, min=0.0, subtype='DISTANCE'),
        Param("minor_radius", FLOAT, 0.15, min=0.0, subtype='DISTANCE'),
        Param(
            "angle",
            FLOAT,
            2.0,
            min=0.0,
            max=math.pi,
            subtype='ANGLE',
            description="Half the opening angle, measured from +Y",
        ),
    ],
    exact=True,
    glsl_name="sdCappedTorus",
    glsl="""
float sdCappedTorus(vec3 p, float major_radius, float minor_radius, float angle) {
    vec2 q = vec2(abs(p.x), p.y);  // the arc is symmetric about the YZ plane
    vec2 end = vec2(sin(angle), cos(angle));
    float rho = length(q);
    // within the arc's wedge iff the angle from +Y is at most `angle` (cos is monotonic on
    // [0, pi], so this holds for angle 0 and pi too): nearest is straight out, else the end
    float spine = q.y >= rho * end.y
        ? length(vec2(rho - major_radius, p.z))
        : length(vec3(q - major_radius * end, p.z));
    return spine - minor_radius;
}""",
)
def sd_capped_torus(p, major_radius, minor_radius, angle):
    q = np.stack([np.abs(p[..., 0]), p[..., 1]], axis=-1)
    end = np.array([math.sin(angle), math.cos(angle)])
    rho = length(q)
    spine = np.where(
        q[..., 1] >= rho * end[1],
        length(np.stack([rho - major_radius, p[..., 2]], axis=-1)),
        length(np.concatenate([q - major_radius * end, p[..., 2:3]], axis=-1)),
    )
    return spine - minor_radius
