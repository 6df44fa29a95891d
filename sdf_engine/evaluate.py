"""The numpy reference evaluator: the IR's distance and surface at points, op by op through
the numpy twins, with the same packing and the same material algebra as the generated GLSL.
The oracle for tests. Pure numpy."""

from __future__ import annotations

import numpy as np

from . import codegen, ir, joins, trampoline
from . import points as points_
from .registry import FrameContext, Kind

# The twin of sdf_default_material() in glsl/prelude.glsl.
DEFAULT_MATERIAL = {
    "base_color": (0.8, 0.8, 0.8),
    "metallic": 0.0,
    "roughness": 0.5,
    "specular": 0.5,
    "reflectivity": 0.0,
    "transmission": 0.0,
    "ior": 1.5,
    "emission": (0.0, 0.0, 0.0),
}
Surface = dict  # field name -> (N,) or (N, 3) array, plus "id" -> (N,) int


def _args(n: ir.Node, ctx: FrameContext | None) -> list:
    packed = n.packed(ctx)
    if n.definition.data is not None:  # the numpy twin reads the rows the GPU reads
        packed["data"] = codegen.op_data(n)
    return [packed[a.name] for a in n.arguments()]


def _default_surface(count: int) -> Surface:
    surface = {
        k: np.broadcast_to(np.asarray(v, dtype=np.float64), (count,) + np.shape(v)).copy()
        for k, v in DEFAULT_MATERIAL.items()
    }
    surface["id"] = np.zeros(count, dtype=np.int64)
    return surface


def _mix(a: Surface, b: Surface, w: np.ndarray) -> Surface:
    out = {}
    for key in a:
        if key == "id":
            out[key] = np.where(w > 0.5, b[key], a[key])
        else:
            wk = w.reshape((-1,) + (1,) * (a[key].ndim - 1))
            out[key] = a[key] * (1.0 - wk) + b[key] * wk
    return out


def _nearest_two(stacked: np.ndarray, surfaces: list[Surface], weight) -> Surface:
    """A Join's surface: per point the nearest input's, blended with the second nearest's by
    `weight` (ops/combine/_join.py), from the (K, N) distances."""
    order = np.argsort(stacked, axis=0, kind="stable")
    first = _pick(surfaces, order[0])
    second = _pick(surfaces, order[min(1, len(surfaces) - 1)])
    return _mix(first, second, np.asarray(weight))


def _pick(surfaces: list[Surface], which: np.ndarray) -> Surface:
    """Per point the surface of child which[point]."""
    out = {}
    for key in surfaces[0]:
        stacked = np.stack([s[key] for s in surfaces])
        index = which.reshape((1, -1) + (1,) * (stacked.ndim - 2))
        out[key] = np.take_along_axis(stacked, index, axis=0)[0]
    return out


def _evaluate(
    root: ir.Node,
    points: np.ndarray,
    with_material: bool,
    ctx: FrameContext | None,
    accelerated: bool = False,
    slack: float = 0.0,
):
    """-> (distances (N,), Surface or None). `accelerated`: groups of Joins through their grid
    exact up to `slack`, as the GPU evaluates them (joins.py), distances only; else every
    input (brute force)."""
    flat, plan = codegen.prepared(root)
    p0 = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    count = len(p0)
    material_index = {id(m): i + 1 for i, m in enumerate(ir.materials(flat))}
    memo: dict[tuple, tuple[np.ndarray, Surface | None]] = {}
    alive: list[np.ndarray] = [p0]  # why: keeps transformed points alive, so id() keys stay unique
    default = _default_surface(count) if with_material else None
    shaded: list[tuple] = []  # where the probe shades the points (shading_of), when asked
    packed = codegen.pack_params(root, ctx) if accelerated and plan.groups else None

    def ev(n: ir.Node, p: np.ndarray, surface: Surface | None):
        key = (id(n), id(p), id(surface))
        if key in memo:
            return memo[key]
        op = n.definition
        args = _args(n, ctx)
        if op.kind is Kind.PRIMITIVE:
            out = (op.fn(p, *args), surface)
        elif op.kind is Kind.DOMAIN:
            if op.copies > 1:
                d, s = np.full(len(p), np.inf), surface
                needed = op.copies
                if op.copies_arg:
                    names = [a.name for a in op.arguments()]
                    needed = min(int(args[names.index(op.copies_arg)]), op.copies)
                for copy in range(needed):
                    q = op.fn(p, copy, *args)
                    alive.append(q)
                    dc, sc = yield (n.inputs[0], q, surface)
                    nearer = dc < d
                    d = np.where(nearer, dc, d)
                    if with_material:
                        s = _mix(s, sc, nearer.astype(np.float64))
            else:
                q = op.fn(p, *args)
                alive.append(q)
                d, s = yield (n.inputs[0], q, surface)
            out = (op.post_fn(d, *args) if op.post_fn else d, s)
        elif op.kind is Kind.MATERIAL:
            own = None
            if with_material:
                if n.surface is None:
                    fields = op.fn(p0, p, *args)
                else:
                    if n.surface.uses_shading and not shaded:  # (once, for every graph)
                        shaded.append(shading_of(root, p0, ctx))
                    seen = shaded[0] if n.surface.uses_shading else None
                    camera = ctx.camera if ctx is not None else None
                    fields = n.surface.evaluate(p0, p, *args, shading=seen, camera=camera)
                own = {k: np.asarray(v, dtype=np.float64) for k, v in fields.items()}
                own["id"] = np.full(count, material_index[id(n)], dtype=np.int64)
                alive.append(own)  # type: ignore[arg-type]
            out = yield (n.inputs[0], p, own)
        elif id(n) in plan.members and packed is not None:
            out = ((yield from grid_join(n, p, args)), None)
        elif joins.points_of(n) is not None:
            out = yield from placed(n, p, surface, args)
        else:
            kids = []
            for c in n.inputs:
                kids.append((yield (c, p, surface)))
            dists = [k[0] for k in kids]
            s = kids[0][1]
            if op.variadic:
                stacked = np.stack(dists)
                d = op.fn(stacked, *args)
                if with_material:
                    s = _nearest_two(stacked, [k[1] for k in kids], op.weight_fn(stacked, *args))
            else:
                d = op.fn(*dists, *((p,) if op.point_arg else ()), *args)
                if with_material and len(kids) == 2:
                    s = _mix(kids[0][1], kids[1][1], np.asarray(op.weight_fn(*dists, *args)))
            out = (d, s)
        memo[key] = out
        return out

    def at_point(group, i: int, p: np.ndarray, surface):
        """The group's i-th instance: a Join input, or the input at the i-th point."""
        if group.points is None:
            return (yield (group.instances[i], p, surface))
        # the point's map is a Transform's packed rows: its numpy twin places the instance
        rows, place = point_rows(group), group.template.definition
        args = [rows["r0"][i], rows["r1"][i], rows["r2"][i], rows["s"][i]]
        q = place.fn(p, *args)
        alive.append(q)
        d, s = yield (group.instances[0], q, surface)
        if s is not None and joins.colored(group) and group.points.colors is not None:
            s = {**s, "base_color": s["base_color"] * group.points.colors[i]}
        return place.post_fn(d, *args), s

    rows_cache: dict[int, dict] = {}

    def point_rows(group) -> dict:
        if group.index not in rows_cache:
            rows_cache[group.index] = points_.instance_rows(group.points)
        return rows_cache[group.index]

    def placed(n: ir.Node, p: np.ndarray, surface, args):
        """Instance on Points by brute force: every point's instance, the Join's reduction."""
        (group,) = plan.members[id(n)]
        if group.count == 0:
            return np.full(len(p), 1e30), surface
        kids = []
        for i in range(group.count):
            kids.append((yield from at_point(group, i, p, surface)))
        stacked = np.stack([k[0] for k in kids])
        s = surface
        if with_material:
            weight = n.definition.weight_fn(stacked, *args)
            s = _nearest_two(stacked, [k[1] for k in kids], weight)
        return n.definition.fn(stacked, *args), s

    def grid_join(n: ir.Node, p: np.ndarray, args):
        """The GPU's way: inline members, then per group its two nearest candidates (or the
        fallback), reduced by the Join's function."""
        rows = []
        for member in plan.members[id(n)]:
            if isinstance(member, ir.Node):
                rows.append((yield (member, p, None))[0])
                continue
            slot = codegen.group_slot(root, member)
            header = packed[slot : slot + joins.GROUP_SLOTS]
            pts, inst, fallback = joins.candidates(header, packed, p, slack)
            best = np.stack([fallback, fallback])
            for i in np.unique(inst):
                at = pts[inst == i]
                q = np.ascontiguousarray(p[at])
                alive.append(q)
                d = (yield from at_point(member, i, q, None))[0]
                stacked = np.stack([best[0, at], best[1, at], d])
                best[:, at] = np.sort(stacked, axis=0)[:2]
            rows.extend(best)
        return n.definition.fn(np.stack(rows), *args)

    d, s = trampoline.run(ev, flat, p0, default)
    return np.asarray(d, dtype=np.float64), s


def distance(
    root: ir.Node,
    points: np.ndarray,
    ctx: FrameContext | None = None,
    accelerated: bool = False,
    slack: float = 0.0,
) -> np.ndarray:
    """(N, 3) world-space points -> (N,) float64 signed distances (bounds where ops are bounds).
    `accelerated`: as the GPU evaluates Joins' groups, through their grids (joins.py): equal
    to the brute-force field where that is below `slack` (or near surfaces), a smaller bound
    farther out."""
    return _evaluate(root, points, False, ctx, accelerated, slack)[0]


PROBE_STEP = 0.01  # probe.glsl's SDF_PROBE_STEP
# sdf_normal's taps: the vertices of a tetrahedron (march.glsl)
TAPS = np.array([(1.0, -1.0, -1.0), (-1.0, -1.0, 1.0), (-1.0, 1.0, -1.0), (1.0, 1.0, 1.0)])


def shading_of(root: ir.Node, points: np.ndarray, ctx: FrameContext | None = None) -> tuple:
    """Where the probe shades a Blender material at each point (probe.glsl): the field's unit
    gradient by sdf_normal's four taps PROBE_STEP apart, seen along it, from outside."""
    g = np.zeros_like(points)
    for k in TAPS:
        g += k * distance(root, points + k * PROBE_STEP, ctx)[:, None]
    normal = g / np.sqrt(np.maximum((g * g).sum(-1), 1e-30))[:, None]
    return normal, normal, np.zeros(len(points))


def surface(root: ir.Node, points: np.ndarray, ctx: FrameContext | None = None) -> Surface:
    """(N, 3) points -> the blended material fields and the dominant material index."""
    return _evaluate(root, points, True, ctx)[1]


def material_id(root: ir.Node, points: np.ndarray, ctx: FrameContext | None = None) -> np.ndarray:
    """(N, 3) points -> (N,) int material index: 0 the default, i + 1 the i-th Material node."""
    return surface(root, points, ctx)["id"]
