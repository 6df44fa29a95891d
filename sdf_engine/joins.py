"""Scale: what makes the number of bodies cheap. Pure Python + numpy.

1. `flatten`: a tree of Union nodes is one Join node over its leaves (min is associative), so
   a chain of a thousand unions is neither a thousand nested calls nor a thousand-deep walk.
2. `plan`: a Join's inputs that share a topology form a group. The generated code holds the
   group's body once, in a loop over the instances' rows of values in the data texture (so a
   value edit, or a new instance, never recompiles), and asks a grid which rows can matter.
3. `pack_group`: per group and frame, the rows, the instances' boxes and a uniform grid with a
   candidate list per cell, built with numpy from the ops' bounds (`Op.bound`).

Why the grid keeps the field exact where it matters: a cell lists every instance whose box lies
within R of it, and each instance's field is at least its rate c times the distance to its box
(bounds.py), so one that is not listed is at least c R away. The group returns its two nearest
listed instances, or c R where there are fewer, and the Join's reduction is monotone in every
input and ignores bodies farther than its blend radius k beyond the nearest
(ops/combine/join.py). So the result never exceeds the brute-force field, and equals it
wherever that is below c R - k: near every surface. Farther out it is a smaller valid bound,
which only shortens steps."""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from . import bounds, ir
from .registry import Kind

JOIN = "join"  # the op all of this is about (ops/combine/join.py)
MIN_GROUP = 2  # instances of one topology that make a group
GROUP_SLOTS = 5  # vec4 header rows of a group in the parameter block (see pack_group)
HEAD_ROWS = 2  # rows before an instance's values: its box (lo, rate) and (hi, 0)
LIST_WIDTH = 4  # instance indices per row of a candidate list
MAX_CELLS = 1 << 20  # grid cells of one group (16 MiB of rows at most)
MAX_PAIRS = 1 << 24  # (cell, instance) entries of one group's lists
CELLS_PER_INSTANCE = 2.0


def is_union_join(n: ir.Node) -> bool:
    """A node that is min over its inputs: a Union, or a Join in Union mode."""
    d = n.definition
    return d.join_mode == 0 or (d.id == JOIN and n.params["mode"] == 0)


_FLAT: weakref.WeakKeyDictionary[ir.Node, ir.Node] = weakref.WeakKeyDictionary()
_FLAT_SELF: weakref.WeakSet[ir.Node] = weakref.WeakSet()  # roots that flatten to themselves


def flatten(root: ir.Node) -> ir.Node:
    """The same field with every maximal tree of unions replaced by one Join of its leaves, in
    their left-to-right order (so the Material nodes keep their walk order and their indices).
    Cached per root; nodes that change nowhere below are reused."""
    if root in _FLAT_SELF:
        return root
    flat = _FLAT.get(root)
    if flat is None:
        flat = _flatten(root)
        if flat is root:
            _FLAT_SELF.add(root)
        else:
            _FLAT[root] = flat
    return flat


def _flatten(root: ir.Node) -> ir.Node:
    done: dict[int, ir.Node] = {}
    for n in ir.walk(root):  # children first: each child is already flat
        inputs = tuple(done[id(c)] for c in n.inputs)
        if is_union_join(n) and (len(inputs) > 2 or any(is_union_join(c) for c in inputs)):
            leaves: list[ir.Node] = []
            for c in inputs:  # a flat union's inputs are no unions
                leaves.extend(c.inputs if is_union_join(c) else (c,))
            done[id(n)] = ir.Node(JOIN, {"mode": 0}, tuple(leaves))
        elif any(a is not b for a, b in zip(inputs, n.inputs, strict=True)):
            done[id(n)] = ir.Node(n.op, n.params, inputs)
        else:
            done[id(n)] = n
    return done[id(root)]


@dataclass(frozen=True, eq=False)
class Group:
    """Inputs of one Join that share a topology. `instances[0]` is the template: the code."""

    join: ir.Node
    instances: tuple[ir.Node, ...]
    index: int  # in Plan.groups: names its GLSL functions and its header slots

    @property
    def template(self) -> ir.Node:
        return self.instances[0]


@dataclass(frozen=True, eq=False)
class Plan:
    """Per (flattened) root: each Join's members in order (an input node evaluated inline, or a
    Group), and the nodes that only groups use (they get no slots of their own)."""

    members: dict[int, tuple[ir.Node | Group, ...]]
    groups: tuple[Group, ...]
    inside: frozenset[int]


_PLANS: weakref.WeakKeyDictionary[ir.Node, Plan] = weakref.WeakKeyDictionary()


def plan(root: ir.Node) -> Plan:
    """For a flattened root (flatten()). Cached per root."""
    found = _PLANS.get(root)
    if found is None:
        found = _PLANS[root] = _plan(root)
    return found


def _groupable(n: ir.Node) -> bool:
    """A subtree whose values can live in rows: none of its nodes is itself a Join (a group
    inside a group would need rows of rows)."""
    return all(m.op != JOIN for m in ir.walk(n))


def _plan(root: ir.Node) -> Plan:
    members: dict[int, tuple] = {}
    groups: list[Group] = []
    for n in ir.walk(root):
        if n.op != JOIN:
            continue
        by_shape: dict[tuple, list[ir.Node]] = {}
        order: list[tuple] = []
        for c in n.inputs:
            key = tuple(ir.topology(c)) if _groupable(c) else ("inline", id(c))
            if key not in by_shape:
                by_shape[key] = []
                order.append(key)
            by_shape[key].append(c)
        out: list = []
        for key in order:
            same = by_shape[key]
            if key[0] != "inline" and len(same) >= MIN_GROUP:
                group = Group(n, tuple(same), len(groups))
                groups.append(group)
                out.append(group)
            else:
                out.extend(same)
        members[id(n)] = tuple(out)
    # Nodes reachable from the root without entering a group's instances keep their slots.
    outside: set[int] = set()
    stack = [root]
    while stack:
        n = stack.pop()
        if id(n) in outside:
            continue
        outside.add(id(n))
        if n.op == JOIN:
            stack.extend(m for m in members[id(n)] if isinstance(m, ir.Node))
        else:
            stack.extend(n.inputs)
    inside = frozenset(id(n) for n in ir.walk(root)) - outside
    return Plan(members, tuple(groups), inside)


# Rows of one instance ----------------------------------------------------------------------
def template_layout(template: ir.Node) -> tuple[list[tuple[ir.Node, list[tuple]]], int, int]:
    """Per node of the template in walk order its (arg, row offset) pairs, the offset of the
    material index row(s) and the stride (rows per instance, HEAD_ROWS included)."""
    offset = HEAD_ROWS
    layout = []
    for n in ir.walk(template):
        args = []
        for arg in n.definition.arguments():
            args.append((arg, offset))
            offset += 1
        layout.append((n, args))
    n_materials = sum(1 for n in ir.walk(template) if n.definition.kind is Kind.MATERIAL)
    return layout, offset, offset + math.ceil(n_materials / 4)


@dataclass(frozen=True)
class Grid:
    """A group's acceleration data, as packed: see pack_group."""

    header: np.ndarray  # (GROUP_SLOTS, 4)
    rows: np.ndarray  # (n, 4): cells, then lists, then instances (header rows point here)


def build_grid(lo: np.ndarray, hi: np.ndarray, rate: np.ndarray, k: float):
    """Candidate lists for K boxes (K, 3) lo and hi with rates (K,) and a blend radius k.
    -> (origin (3,), cell edge, dims (3,) int, reach R, always (A,) int, cell start (C,),
    cell count (C,), entries (E,) int): a cell's candidates are entries[start:start + count];
    `always` lists the instances without a finite box, candidates everywhere."""
    finite = np.all(np.abs(lo) < bounds.BIG, axis=1) & np.all(np.abs(hi) < bounds.BIG, axis=1)
    finite &= rate > 0.0
    always = np.flatnonzero(~finite)
    inst = np.flatnonzero(finite)
    if len(inst) == 0:
        empty = np.zeros(0, dtype=np.int64)
        return (
            np.zeros(3),
            1.0,
            np.ones(3, dtype=np.int64),
            0.0,
            always,
            np.zeros(1),
            np.zeros(1),
            empty,
        )
    flo, fhi = lo[inst], hi[inst]
    c = float(np.min(rate[inst]))
    h_lo, h_hi = flo.min(axis=0), fhi.max(axis=0)
    sizes = np.max(fhi - flo, axis=1)
    extent = np.maximum(h_hi - h_lo, 1e-6)
    # Cells about as wide as the instances and about CELLS_PER_INSTANCE of them each.
    edge = max(
        float(np.cbrt(np.prod(extent) / (CELLS_PER_INSTANCE * len(inst)))),
        0.5 * float(np.median(sizes)),
        1e-6,
    )
    while True:
        reach = 0.5 * edge + k / c  # R: the non-listed are c R away, beyond the blend
        origin = h_lo - reach
        dims = np.maximum(np.ceil((extent + 2.0 * reach) / edge).astype(np.int64), 1)
        first = np.clip(np.floor((flo - reach - origin) / edge).astype(np.int64), 0, dims - 1)
        last = np.clip(np.floor((fhi + reach - origin) / edge).astype(np.int64), 0, dims - 1)
        span = last - first + 1
        counts = np.prod(span, axis=1)
        if np.prod(dims) <= MAX_CELLS and counts.sum() <= MAX_PAIRS:
            break
        edge *= 1.5  # why: a coarser grid has fewer cells and fewer entries per instance
    total = int(counts.sum())
    owner = np.repeat(np.arange(len(inst)), counts)
    local = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    sx, sy = span[owner, 0], span[owner, 1]
    ix = first[owner, 0] + local % sx
    iy = first[owner, 1] + (local // sx) % sy
    iz = first[owner, 2] + local // (sx * sy)
    cell = ix + dims[0] * (iy + dims[1] * iz)
    order = np.argsort(cell, kind="stable")  # stable: each list in instance order
    n_cells = int(np.prod(dims))
    count = np.bincount(cell, minlength=n_cells)
    start = np.cumsum(count) - count
    return origin, edge, dims, reach, always, start, count, inst[owner[order]]


def pack_group(
    group: Group,
    bounds_of: dict[int, bounds.Bound],
    material_index: dict[int, int],
    rows_of,
    first_row: int,
) -> Grid:
    """The group's header (parameter block) and data rows, which start at `first_row` of the
    data texture. `rows_of(node)` gives a node's packed argument rows (codegen).

    header: (grid origin, cell edge), (dims, R), (cells row, lists row, instances row,
    stride), (hull lo, c), (hull hi, number of `always` entries). Data: one row per cell
    (list start, count), the lists (LIST_WIDTH indices a row, `always` first), then per
    instance its box rows and its values."""
    k = group.join.params["k"] if group.join.params["mode"] == 1 else 0.0
    boxes = [bounds_of[id(i)] for i in group.instances]
    lo = np.array([b.lo for b in boxes], dtype=np.float64)
    hi = np.array([b.hi for b in boxes], dtype=np.float64)
    rate = np.array([b.rate for b in boxes], dtype=np.float64)
    origin, edge, dims, reach, always, start, count, entries = build_grid(lo, hi, rate, k)
    n_cells = len(start)
    cells = np.zeros((n_cells, 4), dtype=np.float32)
    cells[:, 0] = start + len(always)
    cells[:, 1] = count
    listed = np.concatenate([always, entries]).astype(np.float32)
    lists = np.zeros((math.ceil(max(len(listed), 1) / LIST_WIDTH), LIST_WIDTH), dtype=np.float32)
    lists.ravel()[: len(listed)] = listed
    layout, material_row, stride = template_layout(group.template)
    values = np.zeros((len(group.instances), stride, 4), dtype=np.float32)
    values[:, 0, :3], values[:, 0, 3] = np.clip(lo, -bounds.BIG, bounds.BIG), rate
    values[:, 1, :3] = np.clip(hi, -bounds.BIG, bounds.BIG)
    for i, instance in enumerate(group.instances):
        walked = list(ir.walk(instance))
        rows = [rows_of(n) for n in walked]
        if rows:
            values[i, HEAD_ROWS:material_row] = np.concatenate(rows)
        ids = [material_index[id(n)] for n in walked if n.definition.kind is Kind.MATERIAL]
        values[i, material_row:].ravel()[: len(ids)] = ids
    finite = np.setdiff1d(np.arange(len(boxes)), always)
    if len(finite):
        h_lo, h_hi, c = lo[finite].min(axis=0), hi[finite].max(axis=0), float(rate[finite].min())
    else:  # nothing to bound: the fallback is never below a real value
        h_lo, h_hi, c, reach = np.zeros(3), np.zeros(3), 1.0, bounds.BIG
    cells_row = first_row
    lists_row = cells_row + n_cells
    values_row = lists_row + len(lists)
    header = np.array(
        [
            (*origin, edge),
            (*dims, reach),
            (cells_row, lists_row, values_row, stride),
            (*h_lo, c),
            (*h_hi, len(always)),
        ],
        dtype=np.float32,
    )
    return Grid(header, np.concatenate([cells, lists, values.reshape(-1, 4)]))


def candidates(
    header: np.ndarray, data: np.ndarray, points: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The numpy twin of the GLSL search (codegen's sdf_group<i>): per point its candidate
    instances and the fallback value, from a group's header and the whole packed array (its
    rows are absolute). -> (point index (P,), instance (P,), fallback (N,)) over the pairs."""
    h = header.astype(np.float64)
    origin, edge, dims, reach = h[0, :3], h[0, 3], h[1, :3].astype(np.int64), h[1, 3]
    cells_row, lists_row = int(h[2, 0]), int(h[2, 1])
    q = np.maximum(h[3, :3] - points, points - h[4, :3])
    fallback = h[3, 3] * np.maximum(np.linalg.norm(np.maximum(q, 0.0), axis=1), reach)
    n_always = int(h[4, 3])
    cellf = np.floor((points - origin) / edge)
    inside = np.all((cellf >= 0) & (cellf < dims), axis=1)
    ci = np.where(inside[:, None], cellf, 0).astype(np.int64)
    cell = ci[:, 0] + dims[0] * (ci[:, 1] + dims[1] * ci[:, 2])
    entry = data[cells_row + cell]
    start = np.where(inside, entry[:, 0], 0).astype(np.int64)
    count = np.where(inside, entry[:, 1], 0).astype(np.int64)
    flat = data[lists_row:].ravel()
    point_ids, instance_ids = [], []
    if n_always:
        point_ids.append(np.repeat(np.arange(len(points)), n_always))
        instance_ids.append(np.tile(flat[:n_always], len(points)))
    total = int(count.sum())
    owner = np.repeat(np.arange(len(points)), count)
    local = np.arange(total) - np.repeat(np.cumsum(count) - count, count)
    point_ids.append(owner)
    instance_ids.append(flat[start[owner] + local])
    return (
        np.concatenate(point_ids),
        np.concatenate(instance_ids).astype(np.int64),
        fallback,
    )
