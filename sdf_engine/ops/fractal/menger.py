"""Menger sponge: a box with, at every level, the three axis-aligned square beams through the
middle third of each cell carved out (cells shrink by 3 per level). The beams use the Chebyshev
distance in the plane across them (exact inside, a bound outside) and the folding into cells is
continuous, so the field is a 1-Lipschitz bound. After Quilez, "Menger fractal"."""

import numpy as np

from ...bounds import centred
from ...registry import FLOAT, INT, Param, op

MAX_ITERATIONS = 15  # why: level 15 cells are 1e-7 of the box, below float32 resolution


@op(
    id="menger",
    label="Menger Sponge",
    category="Fractals",
    cost=10.0,  # an iterated loop per evaluation
    bound=lambda q, ch, ctx: centred(q["half_size"]),
    icon='MOD_BUILD',
    params=[
        Param("half_size", FLOAT, 1.0, min=0.0, subtype='DISTANCE'),
        Param("iterations", INT, 4, min=0, max=MAX_ITERATIONS),
    ],
    glsl_name="sdMenger",
    glsl="""
float sdMenger(vec3 p, float half_size, int iterations) {
    vec3 q = abs(p) - vec3(half_size);
    float d = length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0);
    float cell = 2.0 * half_size;
    float per_cell = 1.0 / max(cell, 1e-20);  // why: a multiply per level, not a divide
    int n = min(iterations, 15);  // why the cap: a wild value must not stall the GPU
    for (int i = 0; i < n; i++) {
        vec3 r = abs(p - cell * floor(p * per_cell + 0.5));
        float beams = min(max(r.x, r.y), min(max(r.y, r.z), max(r.z, r.x))) - cell * (1.0 / 6.0);
        d = max(d, -beams);
        cell *= 1.0 / 3.0;
        per_cell *= 3.0;
    }
    return d;
}""",
)
def sd_menger(p, half_size, iterations):
    q = np.abs(p) - half_size
    d = np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(np.max(q, axis=-1), 0.0)
    cell = 2.0 * half_size
    for _ in range(min(iterations, MAX_ITERATIONS)):
        r = np.abs(p - cell * np.floor(p / max(cell, 1e-20) + 0.5))
        x, y, z = r[:, 0], r[:, 1], r[:, 2]
        beams = np.minimum(np.maximum(x, y), np.minimum(np.maximum(y, z), np.maximum(z, x)))
        d = np.maximum(d, -(beams - cell / 6.0))
        cell /= 3.0
    return d
