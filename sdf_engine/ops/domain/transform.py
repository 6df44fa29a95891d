"""Transform: moves, rotates (Euler XYZ, as Blender's default rotation mode) and scales its
child. The child is evaluated at the inverse-transformed point; a non-uniform scale makes that a
bound, corrected by the smallest scale factor (the inverse map stretches by at most 1/min(s)).
The inverse matrix is built on the CPU, so the GPU does one 3x4 multiply per evaluation."""

import math

import numpy as np

from ...bounds import affine
from ...registry import VEC3, GpuArg, Kind, Param, op
from .._np import vec

MIN_SCALE = 1e-4  # why: a zero scale collapses the body and divides by zero


def euler_xyz_matrix(rx: float, ry: float, rz: float) -> np.ndarray:
    """3x3 rotation for Blender's 'XYZ' Euler order: X first, then Y, then Z (R = Rz Ry Rx)."""
    cx, sx = math.cos(rx), math.sin(rx)
    cy, sy = math.cos(ry), math.sin(ry)
    cz, sz = math.cos(rz), math.sin(rz)
    rot_x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    rot_y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rot_z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rot_z @ rot_y @ rot_x


def _scale(scale) -> np.ndarray:
    return np.maximum(np.abs(vec(scale)), MIN_SCALE) * np.where(vec(scale) < 0, -1.0, 1.0)


def inverse_rows(location, rotation, scale) -> tuple[np.ndarray, float]:
    """The inverse affine map as a (3, 4) array [R^T/s | -R^T t / s] and the distance factor."""
    s = _scale(scale)
    r = euler_xyz_matrix(*vec(rotation))
    inv = (r.T) / s[:, None]  # S^-1 R^T
    t = -inv @ vec(location)
    return np.concatenate([inv, t[:, None]], axis=1), float(np.min(np.abs(s)))


def _bound(params, children, ctx):
    """The child's box under the forward map R S + t (bounds.inverse_mapped's, in closed form:
    R is a rotation, so the map stretches by at most max |s|; measured: inverting and
    decomposing each matrix was half of packing 1,024 transformed bodies)."""
    s = _scale(params["scale"])
    forward = euler_xyz_matrix(*vec(params["rotation"])) * s[None, :]
    low, high = float(np.min(np.abs(s))), float(np.max(np.abs(s)))
    return affine(children[0], forward, vec(params["location"]), low / high).with_(scale=low)


def _pack(params, ctx):
    rows, s = inverse_rows(params["location"], params["rotation"], params["scale"])
    return {"r0": tuple(rows[0]), "r1": tuple(rows[1]), "r2": tuple(rows[2]), "s": s}


@op(
    id="transform",
    kind=Kind.DOMAIN,
    label="Transform",
    category="Deform",
    bound=_bound,
    icon='OBJECT_ORIGIN',
    inputs=("shape",),
    params=[
        Param("location", VEC3, (0.0, 0.0, 0.0), subtype='TRANSLATION'),
        Param("rotation", VEC3, (0.0, 0.0, 0.0), subtype='EULER'),
        Param("scale", VEC3, (1.0, 1.0, 1.0), subtype='XYZ'),
    ],
    pack=_pack,
    gpu_args=(
        GpuArg("r0", "vec4"),
        GpuArg("r1", "vec4"),
        GpuArg("r2", "vec4"),
        GpuArg("s", "float"),
    ),
    lipschitz=1.0,  # the inverse map stretches by 1/min(s); the post factor min(s) undoes it
    # why: nested near-zero scales (1e-4, the clamp) put points near 1e8 and float32 loses the
    # distance (found by tests/gpu/test_fuzz.py); differential tests keep scales ordinary
    test_ranges={"scale": (0.05, 3.0)},
    glsl_name="opTransform",
    post_glsl_name="opTransformPost",
    glsl="""
vec3 opTransform(vec3 p, vec4 r0, vec4 r1, vec4 r2, float s) {
    return vec3(dot(r0.xyz, p) + r0.w, dot(r1.xyz, p) + r1.w, dot(r2.xyz, p) + r2.w);
}
float opTransformPost(float d, vec4 r0, vec4 r1, vec4 r2, float s) {
    return d * s;
}""",
    post_fn=lambda d, r0, r1, r2, s: d * s,
)
def op_transform(p, r0, r1, r2, s):
    m = np.array([r0, r1, r2], dtype=np.float64)
    return p @ m[:, :3].T + m[:, 3]
