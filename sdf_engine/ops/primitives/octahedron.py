"""Regular octahedron |x| + |y| + |z| <= size (`size`: centre to a vertex). Exact, derived
here rather than the (|x|+|y|+|z| - size) / sqrt(3) bound (Quilez, "distance functions":
octahedron): inside, the nearest face plane; outside, the projection onto the nearest face."""

import numpy as np

from ...bounds import centred
from ...registry import FLOAT, Param, op
from .._np import length


@op(
    id="octahedron",
    label="Octahedron",
    category="Primitives",
    bound=lambda q, ch, ctx: centred(q["size"]),
    icon='MESH_ICOSPHERE',
    params=[
        Param(
            "size",
            FLOAT,
            0.6,
            min=0.0,
            subtype='DISTANCE',
            description="Distance from the centre to a vertex",
        )
    ],
    exact=True,
    glsl_name="sdOctahedron",
    glsl="""
float sdOctahedron(vec3 p, float size) {
    vec3 q = abs(p);  // symmetric in each axis: the face in the + octant is the nearest
    float m = q.x + q.y + q.z - size;
    // outside, the nearest point is q projected onto the face {u >= 0, sum(u) = size}:
    // u = max(q - t, 0), where t is the largest (sum of any k of q's coordinates - size) / k,
    // so q - u = min(q, t)
    float t = max(max(max(q.x, max(q.y, q.z)) - size, 0.5 * (m - min(q.x, min(q.y, q.z)))),
                  m / 3.0);
    // inside, the distance to the face's plane, whose normal is (1, 1, 1) / sqrt(3)
    return m > 0.0 ? length(min(q, vec3(t))) : m * 0.5773502691896258;
}""",
)
def sd_octahedron(p, size):
    q = np.abs(p)
    m = q[..., 0] + q[..., 1] + q[..., 2] - size
    t = np.maximum(
        np.maximum(np.max(q, axis=-1) - size, 0.5 * (m - np.min(q, axis=-1))),
        m / 3.0,
    )
    return np.where(m > 0.0, length(np.minimum(q, t[..., None])), m * 0.5773502691896258)
