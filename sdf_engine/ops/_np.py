"""Small numpy helpers shared by the numpy twins (kept GLSL-shaped so twins read line by line)."""

import numpy as np


def length(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.sum(v * v, axis=-1))


def vec(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)
