"""Bounding volumes: per subtree an axis-aligned box with a rate c such that the subtree's field
is at least c times the distance to the box outside it, f(x) >= c dist(x, box). Then c dist is
a valid (smaller) field value there, so far from the box the tracer skips evaluating the
subtree, and rays are clipped to the scene's box. Each op states in its file how it maps its
children's bounds (`Op.bound`); an op without one is unbounded, which is always safe.

Which subtrees test their box is topology (codegen emits the test); the boxes are values,
packed per frame after the op slots. Pure Python + numpy."""

from __future__ import annotations

import math
import weakref
from collections import OrderedDict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from . import ir
from .registry import FrameContext, Kind

BIG = 1e30  # an unbounded side: finite, so that GLSL never meets inf - inf


@dataclass(frozen=True)
class Bound:
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    rate: float = 1.0  # c: f(x) >= c dist(x, box) outside the box
    # For the op's children: how far the op can pull their surfaces outwards, in the op's own
    # distance units (blend radius, rounding); a child skips its box only beyond that.
    reach: float = 0.0
    scale: float = 1.0  # the op's distance per unit of its children's distance

    @property
    def finite(self) -> bool:
        return all(abs(v) < BIG for v in self.lo + self.hi)

    def grow(self, amount: float | Sequence[float]) -> Bound:
        g = np.broadcast_to(np.asarray(amount, dtype=np.float64), 3)
        return replace(self, lo=_clip(np.asarray(self.lo) - g), hi=_clip(np.asarray(self.hi) + g))

    def with_(self, **changes: Any) -> Bound:
        return replace(self, **changes)

    def divided(self, factor: float) -> Bound:
        """For an op that divides its child's distance by `factor` (its Lipschitz factor)."""
        return replace(self, rate=self.rate / factor, scale=self.scale / factor)

    def lowered(self, drop: float, reach: float | None = None) -> Bound:
        """For an op whose field lies at most `drop` below its child's (blends, rounding,
        shells, displacement): f >= c D - drop = c (D - drop / c), so the box grows by drop / c.
        `reach` (default: drop) is how far it may pull the surface, for the margins below."""
        reach = drop if reach is None else reach
        if not self.rate > 0.0:  # a degenerate child (a pyramid of height 0): nothing known
            return UNBOUNDED.with_(reach=reach)
        return self.grow(drop / self.rate).with_(reach=reach)


def _clip(v) -> tuple[float, float, float]:
    return tuple(float(min(max(x, -BIG), BIG)) for x in v)  # type: ignore[return-value]


def box(lo, hi, rate: float = 1.0) -> Bound:
    return Bound(_clip(lo), _clip(hi), rate)


def centred(half, rate: float = 1.0) -> Bound:
    h = np.broadcast_to(np.abs(np.asarray(half, dtype=np.float64)), 3)
    return box(-h, h, rate)


UNBOUNDED = box((-BIG,) * 3, (BIG,) * 3)


def hull(bounds: Iterable[Bound]) -> Bound:
    """The union's box: min(a, b) >= min(ca, cb) dist(x, hull)."""
    bs = list(bounds)
    return box(
        np.min([b.lo for b in bs], axis=0),
        np.max([b.hi for b in bs], axis=0),
        min(b.rate for b in bs),
    )


def intersect(bounds: Sequence[Bound]) -> Bound:
    """An intersection's box. max(a, b) >= a, so a child's own bound holds; the boxes'
    intersection is tighter, and per axis the distance to it is the larger of the distances to
    the two, so dist(x, A n B)^2 <= dA^2 + dB^2 <= 2 max(dA, dB)^2: its rate is c / sqrt(2)."""
    lo = np.max([b.lo for b in bounds], axis=0)
    hi = np.min([b.hi for b in bounds], axis=0)
    for b in bounds:
        if np.array_equal(b.lo, lo) and np.array_equal(b.hi, hi):
            return b  # one box holds the other: its own rate stands
    if np.any(lo > hi):  # disjoint: the solid is empty, any child's bound holds
        return min(bounds, key=lambda b: float(np.prod(np.subtract(b.hi, b.lo))))
    return box(lo, hi, min(b.rate for b in bounds) / math.sqrt(2.0))


def halfspace(normal, offset: float) -> Bound:
    """The solid below a plane, dot(p, n) <= offset: a box when n is along an axis."""
    n = np.asarray(normal, dtype=np.float64)
    n = n / max(float(np.linalg.norm(n)), 1e-12)
    axis = int(np.argmax(np.abs(n)))
    if np.count_nonzero(n) != 1:  # why exact: a tilted plane leaves any box eventually
        return UNBOUNDED
    lo, hi = [-BIG] * 3, [BIG] * 3
    if n[axis] > 0:
        hi[axis] = offset
    else:
        lo[axis] = -offset
    return box(lo, hi)


def affine(b: Bound, matrix, offset, rate: float = 1.0) -> Bound:
    """The box of {M q + t : q in box} by interval arithmetic (a zero coefficient ignores an
    infinite side rather than making NaN), with the rate times `rate`."""
    m = np.asarray(matrix, dtype=np.float64)
    lo, hi = np.asarray(b.lo), np.asarray(b.hi)
    new_lo, new_hi = np.array(offset, dtype=np.float64), np.array(offset, dtype=np.float64)
    for i in range(3):
        for j in range(3):
            if m[i, j] != 0.0:
                ends = (m[i, j] * lo[j], m[i, j] * hi[j])
                new_lo[i] += min(ends)
                new_hi[i] += max(ends)
    return box(new_lo, new_hi, b.rate * rate)


def around_axis(b: Bound, axis: int = 2) -> Bound:
    """The box of every rotation of `b` about an axis (twist, bend, polar repetition): that of
    a cylinder. Rotations keep the radius and the height, so dist(p, cylinder) equals the
    rotated point's, which is at most its distance to the box inside the cylinder."""
    u, v = [i for i in range(3) if i != axis]
    r = math.hypot(max(abs(b.lo[u]), abs(b.hi[u])), max(abs(b.lo[v]), abs(b.hi[v])))
    lo, hi = [-r] * 3, [r] * 3
    lo[axis], hi[axis] = b.lo[axis], b.hi[axis]
    return box(lo, hi, b.rate)


def lod_grown(b: Bound, k: float, ctx: FrameContext) -> Bound:
    """(f - k|x - o|) / (1 + k) with f >= c D: |x - o| <= D + R (R: the box's farthest corner
    from o), so it is >= (c - k) / (1 + k) (D - k R / (c - k)): the box grows by that much.
    An infinite box takes R from the tracer's range instead (no ray looks farther)."""
    if k <= 0.0:
        return b
    if k >= b.rate:
        return UNBOUNDED
    if b.finite:
        corners = np.array(np.meshgrid(*zip(b.lo, b.hi, strict=True))).reshape(3, -1).T
        far = float(np.max(np.linalg.norm(corners - np.asarray(ctx.view_origin), axis=1)))
    elif math.isfinite(ctx.view_range):
        far = ctx.view_range
    else:
        return UNBOUNDED
    grown = b.grow(k * far / (b.rate - k))
    return grown.with_(rate=(b.rate - k) / (1.0 + k), reach=k * far, scale=1.0 / (1.0 + k))


def inverse_mapped(b: Bound, r0, r1, r2, s: float) -> Bound:
    """A transform's bound from its packed inverse rows r0..r2 and distance factor s: the child
    is evaluated at q = A p + t and the distance multiplied by s; the forward map stretches
    distances by at most its largest singular value, so the rate becomes c s / sigma_max."""
    inverse = np.array([r0, r1, r2, (0.0, 0.0, 0.0, 1.0)], dtype=np.float64)
    forward = np.linalg.inv(inverse)
    sigma = float(np.linalg.svd(forward[:3, :3], compute_uv=False)[0])
    return affine(b, forward[:3, :3], forward[:3, 3], s / max(sigma, 1e-12)).with_(scale=s)


def mirrored(b: Bound, axes: Sequence[bool]) -> Bound:
    """The hull of the box and its reflections through the mirrored axes' planes."""
    lo = [min(lo, -hi) if m else lo for m, lo, hi in zip(axes, b.lo, b.hi, strict=True)]
    hi = [max(hi, -lo) if m else hi for m, lo, hi in zip(axes, b.lo, b.hi, strict=True)]
    return box(lo, hi, b.rate)


def unbounded_along(b: Bound, axes: Sequence[bool]) -> Bound:
    """Infinite along the given axes (repetition), unchanged along the others."""
    lo = [-BIG if m else lo for m, lo in zip(axes, b.lo, strict=True)]
    hi = [BIG if m else hi for m, hi in zip(axes, b.hi, strict=True)]
    return box(lo, hi, b.rate)


def of_node(n: ir.Node, children: Sequence[Bound], ctx: FrameContext) -> Bound:
    definition = n.definition
    if definition.kind is Kind.MATERIAL:
        return children[0].with_(reach=0.0, scale=1.0)
    if definition.bound is None:
        return UNBOUNDED
    # why: reach and scale describe the op itself; a child's must not pass through with it
    clean = [c.with_(reach=0.0, scale=1.0) for c in children]
    return _sane(definition.bound(n.params, clean, ctx))


def _sane(b: Bound) -> Bound:
    """Extreme values (a location near the float limit) can overflow a bound into inf or NaN:
    such a side is unbounded, and a rate or scale that is not a positive number never lets the
    box stand in (found by tests/gpu/test_fuzz.py). NaN must never reach the GPU."""

    def ok(v: float) -> bool:
        return math.isfinite(v) and v > 0.0

    lo = tuple(-BIG if math.isnan(v) else v for v in b.lo)
    hi = tuple(BIG if math.isnan(v) else v for v in b.hi)
    return Bound(
        _clip(lo),
        _clip(hi),
        b.rate if ok(b.rate) else 0.0,
        b.reach if math.isfinite(b.reach) and b.reach >= 0.0 else BIG,
        b.scale if ok(b.scale) else 0.0,
    )


# Bounds of subtrees that read no frame context, by node: nodes are immutable, so these stay
# valid while the node lives (the viewport packs the same tree every frame).
_FRAME_FREE: weakref.WeakKeyDictionary[ir.Node, Bound] = weakref.WeakKeyDictionary()


def all_bounds(root: ir.Node, ctx: FrameContext) -> dict[int, Bound]:
    """Bottom-up: every node's bound in its input space, by id."""
    out: dict[int, Bound] = {}
    free: dict[int, bool] = {}
    for n in ir.walk(root):
        free[id(n)] = not n.definition.reads_frame and all(free[id(c)] for c in n.inputs)
        b = _FRAME_FREE.get(n) if free[id(n)] else None
        if b is None:
            children = [out[id(c)] for c in n.inputs]
            value = ir.value_key(n) if free[id(n)] else None
            key = None if value is None else (value, *children)
            b = _BY_VALUE.get(key) if key is not None else None
            if b is None:
                b = of_node(n, children, ctx)
                if key is not None:
                    _BY_VALUE[key] = b
                    while len(_BY_VALUE) > MAX_BY_VALUE:  # the oldest go first
                        _BY_VALUE.popitem(last=False)
            if free[id(n)]:
                _FRAME_FREE[n] = b
        out[id(n)] = b
    return out


# By value (the op, its values and its children's bounds) too: many nodes of a tree share them
# (a street's windows), and the tree built again after a value edit shares all but one. The
# newest MAX_BY_VALUE, since a slider drag makes new values at every step.
_BY_VALUE: OrderedDict[tuple, Bound] = OrderedDict()
MAX_BY_VALUE = 1 << 16


# Which subtrees test their box (topology only): those worth more than the test itself.
MIN_COST = 4


def cost(root: ir.Node) -> dict[int, float]:
    """A rough count of GLSL calls per evaluation of each subtree (`Op.cost` each)."""
    out: dict[int, float] = {}
    for n in ir.walk(root):
        d = n.definition
        out[id(n)] = d.cost + d.copies * sum(out[id(c)] for c in n.inputs)
    return out


def tested(root: ir.Node, inside: frozenset[int] = frozenset()) -> list[ir.Node]:
    """Subtrees that skip themselves far from their box: the children of combinations with two
    inputs (so the union tree becomes a bounding volume hierarchy) and of Joins, whose cost
    exceeds the test, in walk order; not those `inside` groups (joins.py: their grid does
    this). The root's box clips the rays instead."""
    known = _TESTED.get(root)
    if known is not None and (known[0] is inside or known[0] == inside):
        return list(known[1])
    costs = cost(root)
    chosen: list[ir.Node] = []
    seen: set[int] = set(inside)
    for n in ir.walk(root):
        d = n.definition
        if d.kind is Kind.COMBINE and (len(n.inputs) == 2 or d.variadic) and id(n) not in inside:
            for c in n.inputs:
                if id(c) not in seen and costs[id(c)] >= MIN_COST:
                    seen.add(id(c))
                    chosen.append(c)
    order = {id(n): i for i, n in enumerate(ir.walk(root))}
    chosen.sort(key=lambda n: order[id(n)])
    _TESTED[root] = (inside, tuple(chosen))
    return chosen


# tested() by root (it depends on the topology alone): a frame asks it four times, for the
# block's size (twice), its boxes and the program (measured: 4 ms each on 1,024 bodies, 15 ms
# on 1,024 houses). Only the root's descendants are kept, never the root: it stays free to go.
_TESTED: weakref.WeakKeyDictionary[ir.Node, tuple[frozenset[int], tuple[ir.Node, ...]]] = (
    weakref.WeakKeyDictionary()
)


def to_root(root: ir.Node, bounds: Mapping[int, Bound]) -> dict[int, tuple[float, float]]:
    """Top-down: per node, (margin, scale) in the root's distance units: the reach of every op
    above it and the product of their distance scales. A node shared by several parents takes
    the larger margin and the smaller scale (both only make skipping rarer)."""
    out: dict[int, tuple[float, float]] = {id(root): (0.0, 1.0)}
    for n in reversed(list(ir.walk(root))):  # parents before children
        margin, scale = out[id(n)]
        b = bounds[id(n)]
        # why: ops without a declared bound may still scale or pull surfaces; unbounded means
        # "nothing known", so below them no subtree skips (an infinite margin)
        known = n.definition.bound is not None or n.definition.kind is Kind.MATERIAL
        child = (margin + b.reach * scale, scale * b.scale) if known else (BIG, scale)
        for c in n.inputs:
            old = out.get(id(c))
            out[id(c)] = child if old is None else (max(old[0], child[0]), min(old[1], child[1]))
    return out


SKIP_BEYOND = 0.5  # of the box's half diagonal: nearer, a box is too loose to stand in

SLOTS = 3  # vec4s per box in the parameter block: (lo, rate), (hi, margin), (scale, 0, 0, 0)


def pack(
    root: ir.Node,
    ctx: FrameContext,
    inside: frozenset[int] = frozenset(),
    known: tuple[dict[int, Bound], dict[int, tuple[float, float]]] | None = None,
) -> np.ndarray:
    """(SLOTS * (len(tested) + 1), 4) float32: per tested subtree, then the root. The margin
    and scale are in the root's distance units (see glsl/march.glsl, sdf_far). `known`: the
    caller's all_bounds and to_root of this root and context, if it has them."""
    if known is None:
        found = all_bounds(root, ctx)
        known = (found, to_root(root, found))
    bounds, to_root_of = known
    rows = []
    for n in tested(root, inside) + [root]:
        b = bounds[id(n)]
        margin, scale = to_root_of[id(n)]
        # why only finite boxes skip: a box open along an axis (a floor's slab) is far looser
        # than the field it stands for (over a floor at height 2 its slab's top may be 0.5
        # away), so rays above it would creep; measured on the demo: 1.6x the evaluations.
        # Such a box still clips rays (the root's).
        if b.finite:
            size = 0.5 * float(np.linalg.norm(np.subtract(b.hi, b.lo)))
            margin = 1.25 * margin + SKIP_BEYOND * size * scale  # why 1.25: blends dip k/4
        else:
            margin = BIG
        rows.append((*b.lo, b.rate))
        rows.append((*b.hi, margin))
        rows.append((scale, 0.0, 0.0, 0.0))
    return np.array(rows, dtype=np.float32).reshape(-1, 4)
