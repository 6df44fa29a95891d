"""Axis-aligned ellipsoid with semi-axes `radii`. A bound: (|p / r| - 1) * min(r) has gradient
at most 1, so it never overshoots. Quilez's tighter |p/r| (|p/r| - 1) / |p/r^2| ("distance
functions": ellipsoid) is not proven 1-Lipschitz, so a sphere tracer could step through."""

import numpy as np

from ...bounds import centred
from ...registry import VEC3, Param, op
from .._np import length, vec


@op(
    id="ellipsoid",
    label="Ellipsoid",
    category="Primitives",
    bound=lambda q, ch, ctx: centred(
        np.maximum(q["radii"], 1e-8), rate=max(min(q["radii"]), 1e-8) / max(max(q["radii"]), 1e-8)
    ),
    icon='MESH_UVSPHERE',
    params=[Param("radii", VEC3, (0.6, 0.4, 0.3), min=0.0, subtype='XYZ')],
    exact=False,
    glsl_name="sdEllipsoid",
    glsl="""
float sdEllipsoid(vec3 p, vec3 radii) {
    vec3 r = max(radii, 1e-8);  // a flat axis would divide by zero
    // |grad length(p / r)| <= 1 / min(r), so scaling by min(r) keeps it 1-Lipschitz
    return (length(p / r) - 1.0) * min(r.x, min(r.y, r.z));
}""",
)
def sd_ellipsoid(p, radii):
    r = np.maximum(vec(radii), 1e-8)
    return (length(p / r) - 1.0) * np.min(r)
