"""Displace: adds fractal value noise to its child, d + amplitude * fbm(p * frequency) with gain
1/2 and lacunarity 2. A bound. One octave's per-axis slope is <= 1.5 (smoothstep) * 2 (value
range) = 3, so |grad| <= 3√3, and each octave adds frequency * 3√3: L = 1 + a f 3√3 octaves."""

import math

import numpy as np

from ...registry import FLOAT, INT, Kind, Param, op

MAX_OCTAVES = 8
GRADIENT = 3.0 * math.sqrt(3.0)  # bound on |grad| of one octave of noise at frequency 1

# The lattice hash, the same bits in GLSL (uint) and numpy (np.uint32, wrapping): the corner's
# coordinates times the spatial-hash primes of Teschner et al. (2003), xor'ed, then a xorshift-
# multiply finaliser (constants of C. Wellons' public-domain "lowbias32"). The top 23 bits, times
# 2^-22, minus 1, are exact in float32 as in float64: lattice values in [-1, 1). Octave i uses
# seed i + 1 (seed 0 would leave the origin's corner at hash 0 in every octave).
_U = np.uint32


def _hash(c: np.ndarray, seed: int) -> np.ndarray:
    h = (c[:, 0] * _U(73856093)) ^ (c[:, 1] * _U(19349663)) ^ (c[:, 2] * _U(83492791))
    h = h ^ _U((seed * 0x9E3779B9) & 0xFFFFFFFF)
    h = h ^ (h >> _U(16))
    h = h * _U(0x7FEB352D)
    h = h ^ (h >> _U(15))
    h = h * _U(0x846CA68B)
    h = h ^ (h >> _U(16))
    return h


def _lattice(c: np.ndarray, seed: int) -> np.ndarray:
    return (_hash(c, seed) >> _U(9)).astype(np.float64) * (1.0 / 4194304.0) - 1.0


def _mix(x, y, t):
    return x * (1.0 - t) + y * t


def _noise(p: np.ndarray, seed: int) -> np.ndarray:
    i = np.floor(p)
    f = p - i
    u = f * f * (3.0 - 2.0 * f)
    c = i.astype(np.int64).astype(np.uint32)  # two's complement wrap, as uvec3(ivec3(i))
    v000 = _lattice(c, seed)
    v100 = _lattice(c + np.array([1, 0, 0], dtype=np.uint32), seed)
    v010 = _lattice(c + np.array([0, 1, 0], dtype=np.uint32), seed)
    v110 = _lattice(c + np.array([1, 1, 0], dtype=np.uint32), seed)
    v001 = _lattice(c + np.array([0, 0, 1], dtype=np.uint32), seed)
    v101 = _lattice(c + np.array([1, 0, 1], dtype=np.uint32), seed)
    v011 = _lattice(c + np.array([0, 1, 1], dtype=np.uint32), seed)
    v111 = _lattice(c + np.array([1, 1, 1], dtype=np.uint32), seed)
    x00 = _mix(v000, v100, u[:, 0])
    x10 = _mix(v010, v110, u[:, 0])
    x01 = _mix(v001, v101, u[:, 0])
    x11 = _mix(v011, v111, u[:, 0])
    return _mix(_mix(x00, x10, u[:, 1]), _mix(x01, x11, u[:, 1]), u[:, 2])


def _lipschitz(params) -> float:
    octaves = min(max(int(params["octaves"]), 1), MAX_OCTAVES)
    return 1.0 + abs(params["amplitude"]) * abs(params["frequency"]) * GRADIENT * octaves


@op(
    id="displace",
    kind=Kind.COMBINE,
    label="Displace",
    category="Deform",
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
    lipschitz=_lipschitz,
    glsl_name="opDisplace",
    glsl="""
uint opDisplaceHash(uvec3 c, uint seed) {
    uint h = (c.x * 73856093u) ^ (c.y * 19349663u) ^ (c.z * 83492791u);
    h = h ^ (seed * 0x9E3779B9u);
    h = h ^ (h >> 16u);
    h = h * 0x7FEB352Du;
    h = h ^ (h >> 15u);
    h = h * 0x846CA68Bu;
    h = h ^ (h >> 16u);
    return h;
}
float opDisplaceLattice(uvec3 c, uint seed) {
    return float(opDisplaceHash(c, seed) >> 9u) * (1.0 / 4194304.0) - 1.0;
}
float opDisplaceNoise(vec3 p, uint seed) {
    vec3 i = floor(p);
    vec3 f = p - i;
    vec3 u = f * f * (3.0 - 2.0 * f);
    uvec3 c = uvec3(ivec3(i));
    float v000 = opDisplaceLattice(c, seed);
    float v100 = opDisplaceLattice(c + uvec3(1u, 0u, 0u), seed);
    float v010 = opDisplaceLattice(c + uvec3(0u, 1u, 0u), seed);
    float v110 = opDisplaceLattice(c + uvec3(1u, 1u, 0u), seed);
    float v001 = opDisplaceLattice(c + uvec3(0u, 0u, 1u), seed);
    float v101 = opDisplaceLattice(c + uvec3(1u, 0u, 1u), seed);
    float v011 = opDisplaceLattice(c + uvec3(0u, 1u, 1u), seed);
    float v111 = opDisplaceLattice(c + uvec3(1u, 1u, 1u), seed);
    float x00 = mix(v000, v100, u.x);
    float x10 = mix(v010, v110, u.x);
    float x01 = mix(v001, v101, u.x);
    float x11 = mix(v011, v111, u.x);
    return mix(mix(x00, x10, u.y), mix(x01, x11, u.y), u.z);
}
float opDisplace(float d, vec3 p, float amplitude, float frequency, int octaves) {
    float sum = 0.0;
    float weight = 1.0;
    vec3 q = p * frequency;
    for (int i = 0; i < 8; i++) {
        if (i >= octaves) break;
        sum += weight * opDisplaceNoise(q, uint(i + 1));
        weight *= 0.5;
        q *= 2.0;
    }
    return d + amplitude * sum;
}""",
)
def op_displace(d, p, amplitude, frequency, octaves):
    total = np.zeros(len(p))
    weight = 1.0
    q = np.asarray(p, dtype=np.float64) * frequency
    for i in range(MAX_OCTAVES):
        if i >= octaves:
            break
        total = total + weight * _noise(q, i + 1)
        weight *= 0.5
        q = q * 2.0
    return d + amplitude * total
