"""The 12 edges of an axis-aligned box: square bars `thickness` wide, flush with the faces of
the box `half_size` (Quilez, "distance functions": box frame). Exact: outside, the nearest of
three bars after folding into one octant; inside, the box minus three tunnels through it."""

import numpy as np

from ...bounds import centred
from ...registry import FLOAT, VEC3, Param, op
from .._np import length, vec


def _orthant(q):
    # signed distance to {q <= 0}: a box, given q = |p| - half size (2-D or 3-D)
    return length(np.maximum(q, 0.0)) + np.minimum(np.max(q, axis=-1), 0.0)


@op(
    id="box_frame",
    label="Box Frame",
    category="Primitives",
    bound=lambda q, ch, ctx: centred(q["half_size"]),
    icon='MOD_WIREFRAME',
    params=[
        Param("half_size", VEC3, (0.6, 0.6, 0.6), min=0.0, subtype='XYZ'),
        Param("thickness", FLOAT, 0.2, min=0.0, subtype='DISTANCE'),
    ],
    exact=True,
    glsl_name="sdBoxFrame",
    glsl="""
float sdBoxFrameOrthant(vec2 q) {
    return length(max(q, 0.0)) + min(max(q.x, q.y), 0.0);
}

float sdBoxFrameOrthant(vec3 q) {
    return length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0);
}

float sdBoxFrame(vec3 p, vec3 half_size, float thickness) {
    // bars wider than the box would reach past its centre
    float t = min(thickness, min(half_size.x, min(half_size.y, half_size.z)));
    vec3 a = abs(p) - half_size;          // <= 0 inside the box
    vec3 c = abs(a + 0.5 * t) - 0.5 * t;  // <= 0 within a bar's cross-section, per axis
    // outside: the nearest of the bars along x, y, z, each as long as the box
    float outside = min(min(sdBoxFrameOrthant(vec3(a.x, c.y, c.z)),
                            sdBoxFrameOrthant(vec3(c.x, a.y, c.z))),
                        sdBoxFrameOrthant(vec3(c.x, c.y, a.z)));
    // inside: the box minus the tunnels |p.yz| < half_size.yz - t (and along y, z)
    vec3 e = a + t;
    float inside = max(max(sdBoxFrameOrthant(a), -sdBoxFrameOrthant(e.yz)),
                       max(-sdBoxFrameOrthant(e.xz), -sdBoxFrameOrthant(e.xy)));
    // both vanish on the surface and share its sign; each is exact on its own side
    return max(outside, 0.0) + min(inside, 0.0);
}""",
)
def sd_box_frame(p, half_size, thickness):
    t = min(thickness, min(half_size))
    a = np.abs(p) - vec(half_size)
    c = np.abs(a + 0.5 * t) - 0.5 * t
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    cx, cy, cz = c[..., 0], c[..., 1], c[..., 2]
    outside = np.minimum(
        np.minimum(
            _orthant(np.stack([ax, cy, cz], axis=-1)), _orthant(np.stack([cx, ay, cz], axis=-1))
        ),
        _orthant(np.stack([cx, cy, az], axis=-1)),
    )
    e = a + t
    inside = np.maximum(
        np.maximum(_orthant(a), -_orthant(e[..., [1, 2]])),
        np.maximum(-_orthant(e[..., [0, 2]]), -_orthant(e[..., [0, 1]])),
    )
    return np.maximum(outside, 0.0) + np.minimum(inside, 0.0)
