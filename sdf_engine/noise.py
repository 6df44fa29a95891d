"""Value noise shared by the ops that use it (displacement, material patterns): a lattice hash
that gives the same bits in GLSL (`glsl/noise.glsl`) and numpy, smooth cubic interpolation,
values in [-1, 1), and fractal sums of octaves. Pure numpy."""

import math

import numpy as np

GRADIENT = 3.0 * math.sqrt(3.0)  # |grad| of one octave at frequency 1: per axis 1.5 * 2 = 3
MAX_OCTAVES = 8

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


def noise(p: np.ndarray, seed: int) -> np.ndarray:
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


def fbm(p: np.ndarray, octaves: int) -> np.ndarray:
    """Sum of octaves i = 0.. with weight 2^-i at frequency 2^i; |grad| <= GRADIENT * octaves."""
    total = np.zeros(len(p))
    weight = 1.0
    q = np.asarray(p, dtype=np.float64)
    for i in range(min(int(octaves), MAX_OCTAVES)):
        total = total + weight * noise(q, i + 1)
        weight *= 0.5
        q = q * 2.0
    return total
