"""Mandelbox (Lowe 2010): per iteration a box fold (reflect what passes folding_limit), a
sphere fold (invert within the fixed radius, scale up inside the minimum radius), then
z = scale z + p, with the distance estimate |z| / |dr|. A heuristic like every escape-time
estimate: its Lipschitz factor was measured (below 2, up to 0.003, over the parameter ranges
with 4 or more iterations), so the tracer steps at half the estimate."""

import numpy as np

from ...registry import FLOAT, INT, Param, op


@op(
    id="mandelbox",
    label="Mandelbox",
    category="Fractals",
    cost=10.0,  # an iterated loop per evaluation
    icon='MOD_LATTICE',
    params=[
        Param("scale", FLOAT, -1.5, min=-4.0, max=4.0),
        Param("iterations", INT, 10, min=4, max=64),
        Param("folding_limit", FLOAT, 1.0, min=0.0, max=4.0, subtype='DISTANCE'),
        Param("min_radius", FLOAT, 0.5, min=0.01, max=4.0, subtype='DISTANCE'),
        Param("fixed_radius", FLOAT, 1.0, min=0.01, max=4.0, subtype='DISTANCE'),
    ],
    lipschitz=2.0,
    lipschitz_tolerance=0.01,
    test_ranges={"scale": (-2.5, -1.2)},
    glsl_name="sdMandelbox",
    glsl="""
float sdMandelbox(vec3 p, float scale, int iterations, float folding_limit, float min_radius,
                  float fixed_radius) {
    vec3 z = p;
    float dr = 1.0;
    float min2 = min_radius * min_radius;
    float fixed2 = max(fixed_radius * fixed_radius, min2);
    int n = min(iterations, 64);  // why the cap: see sdMenger
    for (int i = 0; i < n; i++) {
        z = clamp(z, -folding_limit, folding_limit) * 2.0 - z;
        float r2 = dot(z, z);
        float f = r2 < min2 ? fixed2 / min2 : (r2 < fixed2 ? fixed2 / r2 : 1.0);
        z *= f;
        dr = dr * f * abs(scale) + 1.0;
        z = scale * z + p;
    }
    return length(z) / abs(dr);
}""",
)
def sd_mandelbox(p, scale, iterations, folding_limit, min_radius, fixed_radius):
    z = np.array(p, dtype=np.float64)
    dr = np.ones(len(z))
    min2 = min_radius * min_radius
    fixed2 = max(fixed_radius * fixed_radius, min2)
    for _ in range(min(iterations, 64)):
        z = np.clip(z, -folding_limit, folding_limit) * 2.0 - z
        r2 = np.sum(z * z, axis=-1)
        f = np.where(
            r2 < min2, fixed2 / min2, np.where(r2 < fixed2, fixed2 / np.maximum(r2, 1e-30), 1.0)
        )
        z = z * f[:, None]
        dr = dr * f * abs(scale) + 1.0
        z = scale * z + p
    return np.linalg.norm(z, axis=-1) / np.abs(dr)
