"""The Join's reduction, shared by the Join and Instance on Points nodes (its maths: join.py's
docstring). Pure numpy, and the GLSL (guarded: both ops emit it)."""

import numpy as np

MODES = (
    ('UNION', "Union", "The nearest body at every point"),
    ('SMOOTH_UNION', "Smooth Union", "Each body blends into its nearest neighbour"),
)


# Shared with Instance on Points, hence the guard (each op's GLSL is emitted once per use).
GLSL = """
#ifndef SDF_OP_JOIN
#define SDF_OP_JOIN
// The two smallest distances so far, m.x <= m.y, after one more body at distance d.
vec2 opJoinPush(vec2 m, float d) {
    return d < m.x ? vec2(d, m.x) : vec2(m.x, min(m.y, d));
}
float opJoin(vec2 m, int mode, float k) {
    if (mode == 0) {
        return m.x;
    }
    float h = max(k - (m.y - m.x), 0.0) / max(k, 1e-8);
    return m.x - h * h * k * 0.25;
}
float opJoinWeight(vec2 m, int mode, float k) {
    return mode == 0 ? 0.0 : clamp(0.5 - 0.5 * (m.y - m.x) / max(k, 1e-8), 0.0, 0.5);
}
#endif"""


def two_nearest(distances: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K, N) distances -> the smallest and the second smallest per point (1e30 when K = 1)."""
    if len(distances) == 1:
        return distances[0], np.full(distances.shape[1:], 1e30)
    part = np.partition(distances, 1, axis=0)
    return part[0], part[1]


def weight(distances, mode, k):
    """The second nearest body's share of the material: the Smooth Union node's weight."""
    m1, m2 = two_nearest(np.asarray(distances, dtype=np.float64))
    if mode == 0:
        return np.zeros_like(m1)
    return np.clip(0.5 - 0.5 * (m2 - m1) / max(k, 1e-8), 0.0, 0.5)


def reduce(distances, mode, k):
    """(K, N) distances -> (N,): the nearest, or it blended with the second nearest."""
    m1, m2 = two_nearest(np.asarray(distances, dtype=np.float64))
    if mode == 0:
        return m1
    h = np.maximum(k - (m2 - m1), 0.0) / max(k, 1e-8)
    return m1 - h * h * k * 0.25
