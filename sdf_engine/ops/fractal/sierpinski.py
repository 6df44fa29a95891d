"""Sierpinski tetrahedron: fold the point towards the vertex (1,1,1) across the three bisector
planes, scale by 2 about that vertex, repeat; then the distance to the base tetrahedron divided
by 2^n. Folds are continuous and distance-preserving and the scale is undone, so 1-Lipschitz;
the base tetrahedron's plane bound makes it a bound."""

import numpy as np

from ...registry import FLOAT, INT, Param, op


@op(
    id="sierpinski",
    label="Sierpinski Tetrahedron",
    category="Fractals",
    cost=10.0,  # an iterated loop per evaluation
    icon='MESH_CONE',
    params=[
        Param(
            "size",
            FLOAT,
            1.0,
            min=0.0,
            subtype='DISTANCE',
            description="Each vertex sits at (±size, ±size, ±size)",
        ),
        Param("iterations", INT, 6, min=0, max=30),
    ],
    glsl_name="sdSierpinski",
    glsl="""
float sdSierpinski(vec3 p, float size, int iterations) {
    vec3 z = p;
    float scale = 1.0;
    int n = min(iterations, 30);  // why the cap: see sdMenger
    for (int i = 0; i < n; i++) {
        if (z.x + z.y < 0.0) z.xy = -z.yx;
        if (z.x + z.z < 0.0) z.xz = -z.zx;
        if (z.y + z.z < 0.0) z.yz = -z.zy;
        z = 2.0 * z - vec3(size);
        scale *= 2.0;
    }
    float faces = max(max(-z.x - z.y - z.z, z.x + z.y - z.z),
                      max(-z.x + z.y + z.z, z.x - z.y + z.z));
    return (faces - size) / (1.7320508 * scale);
}""",
)
def sd_sierpinski(p, size, iterations):
    z = np.array(p, dtype=np.float64)
    scale = 1.0
    for _ in range(min(iterations, 30)):
        x, y = z[:, 0].copy(), z[:, 1].copy()
        fold = x + y < 0
        z[fold, 0], z[fold, 1] = -y[fold], -x[fold]
        x, w = z[:, 0].copy(), z[:, 2].copy()
        fold = x + w < 0
        z[fold, 0], z[fold, 2] = -w[fold], -x[fold]
        y, w = z[:, 1].copy(), z[:, 2].copy()
        fold = y + w < 0
        z[fold, 1], z[fold, 2] = -w[fold], -y[fold]
        z = 2.0 * z - size
        scale *= 2.0
    x, y, w = z[:, 0], z[:, 1], z[:, 2]
    faces = np.maximum(np.maximum(-x - y - w, x + y - w), np.maximum(-x + y + w, x - y + w))
    return (faces - size) / (np.sqrt(3.0) * scale)
