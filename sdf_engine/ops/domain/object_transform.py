"""Object Transform: places the child with a Blender object's world matrix (link an Object
Info node), so artists move and animate bodies with the usual gizmos and keyframes. The same
inverse-matrix evaluation and minimum-scale correction as Transform, so 1-Lipschitz."""

import numpy as np

from ...bounds import inverse_mapped
from ...registry import IDENTITY, MATRIX, GpuArg, Kind, Param, op
from . import transform
from .transform import MIN_SCALE


def _pack(params, ctx):
    m = np.asarray(params["matrix"], dtype=np.float64).reshape(4, 4)
    scales = np.maximum(np.linalg.norm(m[:3, :3], axis=0), MIN_SCALE)
    try:
        inv = np.linalg.inv(m)
    except np.linalg.LinAlgError:  # a degenerate matrix: keep the child where it is
        inv, scales = np.eye(4), np.ones(3)
    return {"r0": tuple(inv[0]), "r1": tuple(inv[1]), "r2": tuple(inv[2]), "s": float(scales.min())}


@op(
    id="object_transform",
    kind=Kind.DOMAIN,
    label="Object Transform",
    category="Deform",
    bound=lambda q, ch, ctx: inverse_mapped(ch[0], **_pack(q, ctx)),
    icon='OBJECT_DATA',
    inputs=("shape",),
    params=[Param("matrix", MATRIX, IDENTITY)],
    pack=_pack,
    gpu_args=(
        GpuArg("r0", "vec4"),
        GpuArg("r1", "vec4"),
        GpuArg("r2", "vec4"),
        GpuArg("s", "float"),
    ),
    glsl_name="opObjectTransform",
    post_glsl_name="opObjectTransformPost",
    glsl="""
vec3 opObjectTransform(vec3 p, vec4 r0, vec4 r1, vec4 r2, float s) {
    return vec3(dot(r0.xyz, p) + r0.w, dot(r1.xyz, p) + r1.w, dot(r2.xyz, p) + r2.w);
}
float opObjectTransformPost(float d, vec4 r0, vec4 r1, vec4 r2, float s) {
    return d * s;
}""",
    post_fn=lambda d, r0, r1, r2, s: d * s,
)
def op_object_transform(p, r0, r1, r2, s):
    return transform.op_transform(p, r0, r1, r2, s)  # the same inverse rows as Transform
