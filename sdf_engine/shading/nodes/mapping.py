"""Mapping and Vector Rotate: moving, turning and scaling a vector. Rotations are Blender's
Euler XYZ (about X, then Y, then Z) or about an axis (Rodrigues' formula)."""

import numpy as np

from ..types import FLOAT, VECTOR, In, Menu, Out, glsl_library, shader_node

ROTATION = glsl_library(
    "rotation",
    """
// Blender's Euler XYZ rotation: about X first, then Y, then Z
mat3 sn_euler(vec3 e) {
    vec3 c = cos(e);
    vec3 s = sin(e);
    // (columns)
    return mat3(c.y * c.z, c.y * s.z, -s.y,
                s.y * s.x * c.z - c.x * s.z, s.y * s.x * s.z + c.x * c.z, c.y * s.x,
                s.y * c.x * c.z + s.x * s.z, s.y * c.x * s.z - s.x * c.z, c.y * c.x);
}

vec3 sn_about_axis(vec3 p, vec3 axis, float angle) {
    float c = cos(angle);
    float s = sin(angle);
    return p * c + cross(axis, p) * s + axis * (dot(axis, p) * (1.0 - c));
}
""",
)
TYPES = ("POINT", "TEXTURE", "VECTOR", "NORMAL")
ROTATIONS = ("AXIS_ANGLE", "X_AXIS", "Y_AXIS", "Z_AXIS", "EULER_XYZ")


@shader_node(
    id="mapping",
    blender="ShaderNodeMapping",
    label="Mapping",
    inputs=[
        In("Vector", VECTOR, (0.0, 0.0, 0.0)),
        In("Location", VECTOR, (0.0, 0.0, 0.0)),
        In("Rotation", VECTOR, (0.0, 0.0, 0.0)),
        In("Scale", VECTOR, (1.0, 1.0, 1.0)),
    ],
    outputs=[Out("Vector", VECTOR)],
    menus=[Menu("vector_type", TYPES)],
    libraries=(ROTATION,),
    glsl="""
vec3 sn_divided_by(vec3 a, vec3 b) {
    return vec3(b.x != 0.0 ? a.x / b.x : 0.0, b.y != 0.0 ? a.y / b.y : 0.0,
                b.z != 0.0 ? a.z / b.z : 0.0);
}

void sn_mapping(int kind, vec3 v, vec3 location, vec3 rotation, vec3 scale, out vec3 result) {
    mat3 r = sn_euler(rotation);
    if (kind == 0) {
        result = r * (v * scale) + location;
    } else if (kind == 1) {  // the inverse of Point: the texture moves the other way
        result = sn_divided_by(transpose(r) * (v - location), scale);
    } else if (kind == 2) {
        result = r * (v * scale);
    } else {
        vec3 n = r * sn_divided_by(v, scale);
        float l = length(n);
        result = l != 0.0 ? n / l : vec3(0.0);
    }
}""",
)
def mapping(kind, v, location, rotation, scale):
    r = euler(rotation)  # (N, 3, 3)

    def divided(a, b):
        return np.where(b != 0.0, a / np.where(b != 0.0, b, 1.0), 0.0)

    if kind == 0:
        return np.einsum("nij,nj->ni", r, v * scale) + location
    if kind == 1:
        return divided(np.einsum("nji,nj->ni", r, v - location), scale)
    if kind == 2:
        return np.einsum("nij,nj->ni", r, v * scale)
    n = np.einsum("nij,nj->ni", r, divided(v, scale))
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    return np.where(length != 0.0, n / np.where(length != 0.0, length, 1.0), 0.0)


def euler(e):
    """(N, 3) Euler XYZ angles -> (N, 3, 3) matrices Rz Ry Rx."""
    cx, cy, cz = (np.cos(e[:, i]) for i in range(3))
    sx, sy, sz = (np.sin(e[:, i]) for i in range(3))
    rows = [
        [cy * cz, sy * sx * cz - cx * sz, sy * cx * cz + sx * sz],
        [cy * sz, sy * sx * sz + cx * cz, sy * cx * sz - sx * cz],
        [-sy, cy * sx, cy * cx],
    ]
    return np.stack([np.stack(row, -1) for row in rows], -2)


@shader_node(
    id="vector_rotate",
    blender="ShaderNodeVectorRotate",
    label="Vector Rotate",
    inputs=[
        In("Vector", VECTOR, (0.0, 0.0, 0.0)),
        In("Center", VECTOR, (0.0, 0.0, 0.0)),
        In("Axis", VECTOR, (0.0, 0.0, 1.0)),
        In("Angle", FLOAT, 0.0),
        In("Rotation", VECTOR, (0.0, 0.0, 0.0)),
    ],
    outputs=[Out("Vector", VECTOR)],
    menus=[Menu("rotation_type", ROTATIONS), Menu("invert")],
    libraries=(ROTATION,),
    glsl="""
void sn_vector_rotate(int kind, int invert, vec3 v, vec3 center, vec3 axis, float angle,
                      vec3 rotation, out vec3 result) {
    if (kind == 4) {
        mat3 r = sn_euler(rotation);
        result = (invert != 0 ? transpose(r) : r) * (v - center) + center;
        return;
    }
    vec3 a = kind == 1 ? vec3(1.0, 0.0, 0.0) : (kind == 2 ? vec3(0.0, 1.0, 0.0)
           : (kind == 3 ? vec3(0.0, 0.0, 1.0) : axis));
    float l = length(a);
    result = l != 0.0 ? sn_about_axis(v - center, a / l, invert != 0 ? -angle : angle) + center
                      : v;
}""",
)
def vector_rotate(kind, invert, v, center, axis, angle, rotation):
    if kind == 4:
        r = euler(rotation)
        turned = np.einsum("nji,nj->ni" if invert else "nij,nj->ni", r, v - center)
        return turned + center
    fixed = {1: (1.0, 0.0, 0.0), 2: (0.0, 1.0, 0.0), 3: (0.0, 0.0, 1.0)}
    a = np.broadcast_to(np.asarray(fixed[kind]), v.shape) if kind in fixed else axis
    length = np.linalg.norm(a, axis=-1, keepdims=True)
    a = a / np.where(length != 0.0, length, 1.0)
    t = (-angle if invert else angle)[:, None]
    p = v - center
    turned = (
        p * np.cos(t)
        + np.cross(a, p) * np.sin(t)
        + a * np.sum(a * p, -1, keepdims=True) * (1.0 - np.cos(t))
    )
    return np.where(length != 0.0, turned + center, v)
