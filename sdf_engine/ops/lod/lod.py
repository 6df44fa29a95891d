"""The LOD operator of the seed paper (section 4.3): lod(x) = (f(x) - p |x - o|) / (1 + p) with
o the view origin. It grows the distance with the distance from the viewer, so detail finer
than about p * |x - o| melts away and fractals stop aliasing. Theorem 4.5 of the paper: if f is
1-Lipschitz, so is lod (the triangle inequality bounds p |x - o| by p |x - y|, and 1 + p
divides it back), so it stays a distance bound. p comes from one pixel's angle times `factor`
(or is set directly), times the engine-wide LOD scale; o is the camera position."""

import numpy as np

from ...bounds import lod_grown
from ...registry import BOOL, FLOAT, GpuArg, Kind, Param, op


def _pack(params, ctx):
    base = ctx.pixel_angle * params["factor"] if params["pixel_footprint"] else params["strength"]
    return {"origin": ctx.view_origin, "k": base * ctx.lod_scale}


@op(
    id="lod",
    kind=Kind.COMBINE,
    label="Level of Detail",
    category="LOD",
    bound=lambda q, ch, ctx: lod_grown(ch[0], _pack(q, ctx)["k"], ctx),
    reads_frame=True,
    icon='MOD_DECIM',
    inputs=("shape",),
    params=[
        Param(
            "pixel_footprint",
            BOOL,
            True,
            label="From Pixel Size",
            description="Derive p from the angle one pixel covers, times Factor",
        ),
        Param(
            "factor",
            FLOAT,
            1.0,
            min=0.0,
            max=1000.0,
            description="How many pixels of detail to remove (with From Pixel Size)",
        ),
        Param(
            "strength",
            FLOAT,
            0.001,
            min=0.0,
            max=10.0,
            label="P",
            description="The operator's p when it is not derived from the pixel size",
        ),
    ],
    point_arg=True,
    pack=_pack,
    gpu_args=(GpuArg("origin", "vec3"), GpuArg("k", "float")),
    glsl_name="opLod",
    glsl="""
float opLod(float d, vec3 p, vec3 origin, float k) {
    k *= sdf_lod_share();  // (a panorama's narrower pixels; coverage's exact surface)
    return (d - k * length(p - origin)) / (1.0 + k);
}""",
)
def op_lod(d, p, origin, k):
    return (d - k * np.linalg.norm(p - np.asarray(origin), axis=-1)) / (1.0 + k)
