"""Small numpy helpers shared by the numpy twins (kept GLSL-shaped so twins read line by line)."""

import numpy as np


def length(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.sum(v * v, axis=-1))


def vec(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def copy_bits(copy: int, on) -> np.ndarray:
    """sdf_copy_bits (glsl/prelude.glsl): copy `copy` numbered over the repeating axes."""
    bits, k = [], copy
    for flag in on:
        bits.append(float(k & 1) if flag else 0.0)
        k >>= 1 if flag else 0
    return np.array(bits)
