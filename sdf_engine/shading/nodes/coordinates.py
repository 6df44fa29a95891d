"""Texture Coordinate and Geometry: where the shaded point is. Object is the point in the
Material node's own space (under a Transform: the body's, so a texture moves with its body);
Generated maps the body's box to [0, 1]^3, as Blender's Generated coordinates of a mesh; UV is
Generated's XY (bodies have no UV map yet). Position is the world-space point; Normal (the
field's, facing the ray), Incoming (back along the ray), Reflection and Backfacing are where
the point is shaded, as Cycles has them."""

import numpy as np

from ..types import FLOAT, VECTOR, Menu, Out, shader_node

OBJECT_NORMAL = "needs the normal in the body's own space, which the material pass lacks yet"


@shader_node(
    id="texture_coordinate",
    blender="ShaderNodeTexCoord",
    label="Texture Coordinate",
    context=True,
    shading=True,
    outputs=[
        Out("Generated", VECTOR),
        Out("Normal", VECTOR, note=OBJECT_NORMAL),
        Out("UV", VECTOR),
        Out("Object", VECTOR),
        Out("Camera", VECTOR, note="needs the camera, which the material pass does not have yet"),
        Out("Window", VECTOR, note="needs the camera, which the material pass does not have yet"),
        Out("Reflection", VECTOR),
    ],
    menus=[Menu("from_instancer")],
    glsl="""
void sn_texture_coordinate(int from_instancer, vec3 p, vec3 q, vec3 generated,
                           out vec3 gen, out vec3 normal, out vec3 uv, out vec3 obj,
                           out vec3 camera, out vec3 window, out vec3 reflection) {
    gen = generated;
    normal = vec3(0.0);
    uv = vec3(generated.x, generated.y, 0.0);
    obj = q;
    camera = vec3(0.0);
    window = vec3(0.0);
    vec3 n = sdf_shading_normal;
    reflection = 2.0 * dot(n, sdf_shading_incoming) * n - sdf_shading_incoming;
}""",
)
def texture_coordinate(from_instancer, p, q, generated, normal, incoming, backfacing):
    zero = np.zeros_like(q)
    uv = np.stack([generated[:, 0], generated[:, 1], np.zeros(len(q))], axis=-1)
    reflection = 2.0 * (normal * incoming).sum(-1)[:, None] * normal - incoming
    return generated, zero, uv, q, zero, zero, reflection


@shader_node(
    id="geometry",
    blender="ShaderNodeNewGeometry",
    label="Geometry",
    context=True,
    shading=True,
    outputs=[
        Out("Position", VECTOR),
        Out("Normal", VECTOR),
        Out("Tangent", VECTOR, note="needs a direction along the surface, which a body lacks"),
        Out("True Normal", VECTOR),
        Out("Incoming", VECTOR),
        Out("Parametric", VECTOR, note="has no meaning on a body (it has no triangles)"),
        Out("Backfacing", FLOAT),
        Out("Pointiness", FLOAT, note="is not computed for bodies"),
        Out("Random Per Island", FLOAT, note="is not computed for bodies"),
    ],
    glsl="""
void sn_geometry(vec3 p, vec3 q, vec3 generated, out vec3 position, out vec3 normal,
                 out vec3 tangent, out vec3 true_normal, out vec3 incoming,
                 out vec3 parametric, out float backfacing, out float pointiness,
                 out float random_per_island) {
    position = p;
    normal = sdf_shading_normal;
    tangent = vec3(0.0);
    true_normal = sdf_shading_normal;  // (the field's normal is also its shading normal)
    incoming = sdf_shading_incoming;
    parametric = vec3(0.0);
    backfacing = sdf_shading_backfacing;
    pointiness = 0.0;
    random_per_island = 0.0;
}""",
)
def geometry(p, q, generated, normal, incoming, backfacing):
    zero, none = np.zeros_like(p), np.zeros(len(p))
    return p, normal, zero, normal, incoming, zero, backfacing, none, none
