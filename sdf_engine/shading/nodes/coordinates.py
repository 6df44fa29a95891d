"""Texture Coordinate and Geometry: where the shaded point is. Object is the point in the
Material node's own space (under a Transform: the body's, so a texture moves with its body);
Generated maps the body's box to [0, 1]^3, as Blender's Generated coordinates of a mesh; UV is
Generated's XY (bodies have no UV map yet); Camera the point in Cycles' camera space and
Window where it falls in the frame (a panorama's too, by its view plane: not yet its
mapping). Position is the world-space point; Normal (the field's, facing the ray), Incoming
(back along the ray), Reflection and Backfacing are where the point is shaded, as Cycles has
them."""

import numpy as np

from ..types import FLOAT, VECTOR, Menu, Out, shader_node

OBJECT_NORMAL = "needs the normal in the body's own space, which the material pass lacks yet"


@shader_node(
    id="texture_coordinate",
    blender="ShaderNodeTexCoord",
    label="Texture Coordinate",
    context=True,
    shading=True,
    camera=True,
    outputs=[
        Out("Generated", VECTOR),
        Out("Normal", VECTOR, note=OBJECT_NORMAL),
        Out("UV", VECTOR),
        Out("Object", VECTOR),
        Out("Camera", VECTOR),
        Out("Window", VECTOR),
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
    // Camera: the point in Cycles' camera space (+Z ahead of the lens); Window: where it
    // falls in the frame, [0, 1] across it
    vec3 d = p - vec3(F.camera[0].w, F.camera[1].w, F.camera[2].w);
    vec3 local = vec3(dot(vec3(F.camera[0].x, F.camera[1].x, F.camera[2].x), d),
                      dot(vec3(F.camera[0].y, F.camera[1].y, F.camera[2].y), d),
                      dot(vec3(F.camera[0].z, F.camera[1].z, F.camera[2].z), d));
    camera = vec3(local.xy, -local.z);
    vec2 plane = F.lens.x > 0.5 && F.lens.x < 1.5 ? local.xy : local.xy / max(-local.z, 1e-20);
    window = vec3((plane - F.view_plane.xz) / (F.view_plane.yw - F.view_plane.xz), 0.0);
    vec3 n = sdf_shading_normal;
    reflection = 2.0 * dot(n, sdf_shading_incoming) * n - sdf_shading_incoming;
}""",
)
def texture_coordinate(from_instancer, p, q, generated, normal, incoming, backfacing, camera):
    zero = np.zeros_like(q)
    uv = np.stack([generated[:, 0], generated[:, 1], np.zeros(len(q))], axis=-1)
    reflection = 2.0 * (normal * incoming).sum(-1)[:, None] * normal - incoming
    seen, window = zero, zero
    if camera is not None:
        rows, (xmin, xmax, ymin, ymax), projection = camera
        rows = np.asarray(rows, dtype=np.float64)
        local = (p - rows[:, 3]) @ rows[:, :3]
        seen = local * np.array([1.0, 1.0, -1.0])
        ortho = 0.5 < projection < 1.5
        plane = local[:, :2] if ortho else local[:, :2] / np.maximum(-local[:, 2:], 1e-20)
        lo, span = np.array([xmin, ymin]), np.array([xmax - xmin, ymax - ymin])
        window = np.concatenate([(plane - lo) / span, np.zeros((len(p), 1))], axis=-1)
    return generated, zero, uv, q, seen, window, reflection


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
