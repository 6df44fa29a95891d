"""The numpy reference tracer: primary rays only, float32, step for step the loop of
`glsl/march.glsl`. It gives the hit mask, planar depth and step counts that GPU renders are
tested against. Pure numpy; meant for small images (64x36 takes well under a second)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import evaluate, ir
from .camera import Camera, Film, rays
from .frame import Settings, frame_context


@dataclass(frozen=True)
class Trace:
    hit: np.ndarray  # (H, W) bool
    depth: np.ndarray  # (H, W) float32, planar depth along the view axis; 1e10 where missed
    steps: np.ndarray  # (H, W) int32
    material: np.ndarray  # (H, W) int32 material index at the hit, 0 where missed


MISS_DEPTH = 1e10  # why: what Cycles writes into the Depth pass for the background


def trace(root: ir.Node, camera: Camera, film: Film, settings: Settings | None = None) -> Trace:
    settings = settings or Settings()
    ctx = frame_context(camera, film, settings)
    f32 = np.float32
    origins, dirs, t_start, depth_per_t = rays(camera, film)
    ro, rd = origins.reshape(-1, 3).astype(f32), dirs.reshape(-1, 3).astype(f32)
    t = t_start.reshape(-1).astype(f32)
    t_end = np.minimum(f32(camera.clip_end) / depth_per_t.reshape(-1), settings.max_distance)
    t_end = t_end.astype(f32)
    scale = f32(1.0 / ir.lipschitz(root))
    eps = f32(settings.epsilon)
    n = len(t)
    hit = np.zeros(n, bool)
    steps = np.zeros(n, np.int32)
    active = np.ones(n, bool)
    for _ in range(settings.max_steps):
        idx = np.nonzero(active)[0]
        if idx.size == 0:
            break
        p = ro[idx] + rd[idx] * t[idx, None]
        d = evaluate.distance(root, p, ctx).astype(f32) * scale
        steps[idx] += 1
        now_hit = d < eps * t[idx]
        hit[idx[now_hit]] = True
        moving = idx[~now_hit]
        t[moving] += d[~now_hit]
        escaped = moving[t[moving] > t_end[moving]]
        active[idx[now_hit]] = False
        active[escaped] = False
    depth = np.where(hit, t * depth_per_t.reshape(-1).astype(f32), f32(MISS_DEPTH))
    material = np.zeros(n, np.int32)
    if hit.any():
        p_hit = ro[hit] + rd[hit] * t[hit, None]
        material[hit] = evaluate.material_id(root, p_hit, ctx)
    shape = (film.height, film.width)
    return Trace(
        hit.reshape(shape),
        depth.reshape(shape).astype(f32),
        steps.reshape(shape),
        material.reshape(shape),
    )
