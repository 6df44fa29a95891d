"""Sphere at the origin. Exact (Quilez, "distance functions": sphere)."""

from ...bounds import centred
from ...registry import FLOAT, Param, op
from .._np import length


@op(
    id="sphere",
    label="Sphere",
    category="Primitives",
    bound=lambda q, ch, ctx: centred(q["radius"]),
    icon='MESH_UVSPHERE',
    params=[Param("radius", FLOAT, 0.5, min=0.0, subtype='DISTANCE')],
    exact=True,
    glsl_name="sdSphere",
    glsl="""
float sdSphere(vec3 p, float radius) {
    return length(p) - radius;
}""",
)
def sd_sphere(p, radius):
    return length(p) - radius
