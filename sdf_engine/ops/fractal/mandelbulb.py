"""Mandelbulb: z -> z^power + p in spherical coordinates (polar angle from +Z), with the
distance estimate 0.5 log(r) r / dr (Hart, Sandin and Kauffman 1989; White and Nylander's
power formula). A heuristic, not a proven bound: points that never escape count as surface (0),
far away it is capped by |p| - 0.5, and between them it is 1-Lipschitz up to jumps towards
zero where the escape count changes (measured below 0.09 over the parameter ranges)."""

import numpy as np

from ...bounds import centred
from ...registry import FLOAT, INT, Param, op


@op(
    id="mandelbulb",
    label="Mandelbulb",
    category="Fractals",
    cost=10.0,  # an iterated loop per evaluation
    bound=lambda q, ch, ctx: centred(2.0, rate=0.5),
    icon='MOD_PARTICLES',
    params=[
        Param("power", FLOAT, 8.0, min=2.0, max=16.0),
        Param("iterations", INT, 8, min=4, max=64),
        Param("bailout", FLOAT, 256.0, min=4.0, max=1e4),
    ],
    lipschitz=1.0,
    lipschitz_tolerance=0.1,
    glsl_name="sdMandelbulb",
    glsl="""
float sdMandelbulb(vec3 p, float power, int iterations, float bailout) {
    vec3 z = p;
    float dr = 1.0;
    float r = length(z);
    for (int i = 0; i < 64; i++) {
        if (i >= iterations || r > bailout) {
            break;
        }
        float theta = acos(clamp(z.z / max(r, 1e-12), -1.0, 1.0)) * power;
        float phi = (length(z.xy) > 1e-12 ? atan(z.y, z.x) : 0.0) * power;
        dr = power * pow(r, power - 1.0) * dr + 1.0;
        z = pow(r, power) * vec3(sin(theta) * cos(phi), sin(theta) * sin(phi), cos(theta)) + p;
        r = length(z);
    }
    float estimate = r > bailout ? 0.5 * log(r) * r / dr : 0.0;
    return min(estimate, length(p) - 0.5);
}""",
)
def sd_mandelbulb(p, power, iterations, bailout):
    z = np.array(p, dtype=np.float64)
    dr = np.ones(len(z))
    r = np.linalg.norm(z, axis=-1)
    for _ in range(min(iterations, 64)):
        live = r <= bailout
        if not live.any():
            break
        zl, rl = z[live], r[live]
        theta = np.arccos(np.clip(zl[:, 2] / np.maximum(rl, 1e-12), -1.0, 1.0)) * power
        xy = np.linalg.norm(zl[:, :2], axis=-1)
        phi = np.where(xy > 1e-12, np.arctan2(zl[:, 1], zl[:, 0]), 0.0) * power
        dr[live] = power * rl ** (power - 1.0) * dr[live] + 1.0
        zr = rl**power
        z[live] = (
            zr[:, None]
            * np.stack(
                [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1
            )
            + p[live]
        )
        r[live] = np.linalg.norm(z[live], axis=-1)
    estimate = np.where(r > bailout, 0.5 * np.log(np.maximum(r, 1e-12)) * r / dr, 0.0)
    return np.minimum(estimate, np.linalg.norm(p, axis=-1) - 0.5)
