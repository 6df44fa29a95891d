"""The numpy reference evaluator: the IR's distance and material at points, op by op through
the numpy twins, with the same packing as the GPU. The oracle for tests. Pure numpy."""

from __future__ import annotations

import numpy as np

from . import ir
from .registry import FrameContext, Kind


def _args(n: ir.Node, ctx: FrameContext | None) -> list:
    packed = n.definition.packed(n.params, ctx)
    return [packed[a.name] for a in n.definition.arguments()]


def _evaluate(root: ir.Node, points: np.ndarray, with_material: bool, ctx: FrameContext | None):
    """-> (distances (N,), material ids (N,) int or None)."""
    p0 = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    material_index = {id(m): i + 1 for i, m in enumerate(ir.materials(root))}
    memo: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
    points_alive: list[np.ndarray] = [
        p0
    ]  # why: keeps transformed points alive, so id() keys stay unique

    def ev(n: ir.Node, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = (id(n), id(p))
        if key in memo:
            return memo[key]
        op = n.definition
        args = _args(n, ctx)
        none = np.full(len(p), -1, dtype=np.int64)
        if op.kind is Kind.PRIMITIVE:
            out = (op.fn(p, *args), none)
        elif op.kind is Kind.DOMAIN:
            if op.copies > 1:
                d, m = np.full(len(p), np.inf), none
                for copy in range(op.copies):
                    q = op.fn(p, copy, *args)
                    points_alive.append(q)
                    dc, mc = ev(n.inputs[0], q)
                    nearer = dc < d
                    d, m = np.where(nearer, dc, d), np.where(nearer, mc, m)
            else:
                q = op.fn(p, *args)
                points_alive.append(q)
                d, m = ev(n.inputs[0], q)
            out = (op.post_fn(d, *args) if op.post_fn else d, m)
        elif op.kind is Kind.MATERIAL:
            d, m = ev(n.inputs[0], p)
            out = (d, np.where(m < 0, material_index[id(n)], m))
        else:
            kids = [ev(c, p) for c in n.inputs]
            dists = [k[0] for k in kids]
            d = op.fn(*dists, *((p,) if op.point_arg else ()), *args)
            if len(kids) == 1:
                out = (d, kids[0][1])
            else:
                out = (d, np.where(op.pick_fn(*dists, *args), kids[1][1], kids[0][1]))
        memo[key] = out
        return out

    d, m = ev(root, p0)
    return np.asarray(d, dtype=np.float64), (np.maximum(m, 0) if with_material else None)


def distance(root: ir.Node, points: np.ndarray, ctx: FrameContext | None = None) -> np.ndarray:
    """(N, 3) world-space points -> (N,) float64 signed distances (bounds where ops are bounds)."""
    return _evaluate(root, points, False, ctx)[0]


def material_id(root: ir.Node, points: np.ndarray, ctx: FrameContext | None = None) -> np.ndarray:
    """(N, 3) points -> (N,) int material index: 0 the default, i + 1 the i-th Material node."""
    return _evaluate(root, points, True, ctx)[1]
