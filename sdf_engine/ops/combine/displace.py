"""Displace: adds fractal value noise to its child, d + amplitude * fbm(p * frequency) with gain
1/2 and lacunarity 2. A bound. One octave's per-axis slope is <= 1.5 (smoothstep) * 2 (value
range) = 3, so |grad| <= 3√3, and each octave adds frequency * 3√3: L = 1 + a f 3√3 octaves.
The result is divided by L, so only this body takes the shorter steps, not the scene."""

import numpy as np

from ...noise import GRADIENT, MAX_OCTAVES, fbm
from ...registry import FLOAT, INT, GpuArg, Kind, Param, op


def lipschitz_factor(params) -> float:
    octaves = min(max(int(params["octaves"]), 1), MAX_OCTAVES)
    return 1.0 + abs(params["amplitude"]) * abs(params["frequency"]) * GRADIENT * octaves


def _pack(params, ctx):
    return {**params, "inv_l": 1.0 / lipschitz_factor(params)}


@op(
    id="displace",
    kind=Kind.COMBINE,
    label="Displace",
    category="Deform",
    bound=lambda q, ch, ctx: ch[0].lowered(2.0 * q["amplitude"]).divided(lipschitz_factor(q)),
    icon='MOD_DISPLACE',
    description="Roughens the surface with fractal noise",
    inputs=("shape",),
    point_arg=True,
    params=[
        Param("amplitude", FLOAT, 0.05, min=0.0, subtype='DISTANCE'),
        Param("frequency", FLOAT, 4.0, min=0.0, description="Noise features per unit length"),
        Param("octaves", INT, 3, min=1, max=MAX_OCTAVES, description="Layers of finer noise"),
    ],
    # Octave i has weight 2^-i and frequency 2^i f: each contributes f * 3√3 to the slope.
    pack=_pack,
    gpu_args=(
        GpuArg("amplitude", "float"),
        GpuArg("frequency", "float"),
        GpuArg("octaves", "int"),
        GpuArg("inv_l", "float"),
    ),
    step_factor=lipschitz_factor,  # divided out below
    glsl_name="opDisplace",
    glsl="""
float opDisplace(float d, vec3 p, float amplitude, float frequency, int octaves, float inv_l) {
    return (d + amplitude * sdf_fbm(p * frequency, octaves)) * inv_l;
}""",
)
def op_displace(d, p, amplitude, frequency, octaves, inv_l):
    return (d + amplitude * fbm(np.asarray(p, dtype=np.float64) * frequency, octaves)) * inv_l
