"""Gradient Texture: each of Blender's seven gradients of the coordinate, clamped to [0, 1]."""

import numpy as np

from ..types import COLOR, FLOAT, GENERATED, VECTOR, In, Menu, Out, shader_node

TYPES = ("LINEAR", "QUADRATIC", "EASING", "DIAGONAL", "SPHERICAL", "QUADRATIC_SPHERE", "RADIAL")


@shader_node(
    id="gradient_texture",
    blender="ShaderNodeTexGradient",
    label="Gradient Texture",
    inputs=[In("Vector", VECTOR, implicit=GENERATED)],
    outputs=[Out("Color", COLOR), Out("Fac", FLOAT)],
    menus=[Menu("gradient_type", TYPES)],
    glsl="""
float sn_gradient_of(int kind, vec3 v) {
    if (kind == 1) {
        float r = max(v.x, 0.0);
        return r * r;
    }
    if (kind == 2) {
        float r = clamp(v.x, 0.0, 1.0);
        return r * r * (3.0 - 2.0 * r);
    }
    if (kind == 3) return (v.x + v.y) * 0.5;
    if (kind == 4) return max(0.999999 - length(v), 0.0);
    if (kind == 5) {
        float r = max(0.999999 - length(v), 0.0);
        return r * r;
    }
    if (kind == 6) return atan(v.y, v.x) / (2.0 * SDF_PI) + 0.5;
    return v.x;
}

void sn_gradient_texture(int kind, vec3 v, out vec3 color, out float fac) {
    fac = clamp(sn_gradient_of(kind, v), 0.0, 1.0);
    color = vec3(fac);
}""",
)
def gradient_texture(kind, v):
    x, y = v[:, 0], v[:, 1]
    sphere = np.maximum(0.999999 - np.sqrt(np.sum(v * v, axis=-1)), 0.0)
    r = np.clip(x, 0.0, 1.0)
    f = {
        "LINEAR": x,
        "QUADRATIC": np.maximum(x, 0.0) ** 2,
        "EASING": r * r * (3.0 - 2.0 * r),
        "DIAGONAL": (x + y) * 0.5,
        "SPHERICAL": sphere,
        "QUADRATIC_SPHERE": sphere**2,
        "RADIAL": np.arctan2(y, x) / (2.0 * np.pi) + 0.5,
    }[TYPES[kind]]
    fac = np.clip(f, 0.0, 1.0)
    return np.repeat(fac[:, None], 3, axis=-1), fac
