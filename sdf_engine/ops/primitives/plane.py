"""Infinite plane through `normal * offset`, solid below. Exact: the signed height above it.
The normal is normalised on the CPU (pack), so the GPU never divides by a zero length."""

import numpy as np

from ...bounds import halfspace
from ...registry import FLOAT, VEC3, GpuArg, Param, op
from .._np import vec


def _pack(params, ctx):
    n = vec(params["normal"])
    norm = float(np.linalg.norm(n))
    n = n / norm if norm > 1e-12 else np.array([0.0, 0.0, 1.0])
    return {"normal": tuple(n), "offset": float(params["offset"])}


@op(
    id="plane",
    label="Plane",
    category="Primitives",
    bound=lambda q, ch, ctx: halfspace(**_pack(q, ctx)),
    icon='MESH_PLANE',
    params=[
        Param("normal", VEC3, (0.0, 0.0, 1.0), subtype='XYZ'),
        Param("offset", FLOAT, 0.0, subtype='DISTANCE'),
    ],
    exact=True,
    pack=_pack,
    gpu_args=(GpuArg("normal", "vec3"), GpuArg("offset", "float")),
    glsl_name="sdPlane",
    glsl="""
float sdPlane(vec3 p, vec3 normal, float offset) {
    return dot(p, normal) - offset;
}""",
)
def sd_plane(p, normal, offset):
    return p @ vec(normal) - offset
