"""numpy helpers of the shader nodes' twins: the material fields as the Material op returns
them (evaluate.py sums them by weight, as the GLSL material pass does)."""

import numpy as np


def material(base_color, metallic, roughness, specular, transmission, ior, emission) -> dict:
    n = len(base_color)
    return {
        "base_color": np.asarray(base_color, dtype=np.float64),
        "metallic": np.broadcast_to(metallic, n).astype(np.float64),
        "roughness": np.broadcast_to(roughness, n).astype(np.float64),
        "specular": np.broadcast_to(specular, n).astype(np.float64),
        "reflectivity": np.zeros(n),
        "transmission": np.broadcast_to(transmission, n).astype(np.float64),
        "ior": np.broadcast_to(ior, n).astype(np.float64),
        "emission": np.asarray(emission, dtype=np.float64),
    }


def saturate(x):
    return np.clip(x, 0.0, 1.0)
