"""Scale: what makes the number of bodies cheap. Pure Python + numpy.

1. `flatten`: a tree of Union nodes is one Join node over its leaves (min is associative), so
   a chain of a thousand unions is neither a thousand nested calls nor a thousand-deep walk.
2. `plan`: a Join's inputs that share a topology form a group. The generated code holds the
   group's body once, in a loop over the instances' rows of values in the data texture (so a
   value edit, or a new instance, never recompiles), and asks a grid which rows can matter.
   An Instance on Points node is a group too: its input at each of its points.
3. `pack_group`: per group, the instances' rows and uniform grids with a candidate list per
   cell, built with numpy from the ops' bounds (`Op.bound`), in levels for how exact the
   caller needs the field (`build_levels`).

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
from . import points as points_
from .registry import POINTS, Kind

JOIN = "join"  # the op all of this is about (ops/combine/join.py)
PLACE = "transform"  # a point's map is what a Transform node packs: rows r0..r2 and s
# Instances of one topology that make a group. Measured on llvmpipe (bench/scale.py, 640x360):
# 8 spheres inline draw in 145 ms and compile in 2.0 s, grouped 560 ms and 2.6 s (each
# candidate's values are divergent fetches); 64 inline 770 ms but 18 s to compile, grouped
# 910 ms and 3.1 s. Below this count a body's code is cheaper than its loop.
MIN_GROUP = 16
# The most nodes an instance may have to inline a group of its own, so that its copies form a
# group (joins._grouped): beyond it, the instances stay inline code, each with its group.
MAX_TEMPLATE_NODES = 256
HEAD_SLOTS = 4  # a group's header rows before its level table (see pack_group)
# Rows before an instance's values: the ball around its box (centre, radius), so the search
# culls a candidate with one fetch (on llvmpipe each divergent fetch costs; measured: the
# fetches of a small body's values are two thirds of its group's time)
HEAD_ROWS = 1
LIST_WIDTH = 4  # instance indices per row of a candidate list
MAX_CELLS = 1 << 20  # grid cells of one group (16 MiB of rows at most)
MAX_PAIRS = 1 << 24  # (cell, instance) entries of one group's lists
CELLS_PER_INSTANCE = 2.0
# Grids of one group, each coarser by 2: level l is exact up to c edge_0 2^l / 2. Past the
# coarsest, a caller that needs more (a long soft shadow) sees far instances by their bound,
# which only darkens a little; the list of every instance is for plain tracing (slack 1e30).
MAX_GRID_LEVELS = 3
LEVEL_ROWS = 4  # (origin, reach), (size, 0), (dims, 0), (cells row, lists row, 0, 0)
# why the level table sits in the parameter block: llvmpipe reads it from the private copy,
# several times faster than texel fetches
GROUP_SLOTS = HEAD_SLOTS + LEVEL_ROWS * (MAX_GRID_LEVELS + 1)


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


def points_of(n: ir.Node):
    """The points of an op that places its input at points (Instance on Points), else None."""
    for p in n.definition.params:
        if p.type is POINTS:
            return n.params[p.name]
    return None


@dataclass(frozen=True, eq=False)
class Group:
    """Inputs of one Join that share a topology (`instances[0]`'s code serves them all), or an
    Instance on Points node's input at each of its `points` (then `instances` is the input
    alone, and the code is a Transform over it whose values are each point's)."""

    join: ir.Node
    instances: tuple[ir.Node, ...]
    index: int  # in Plan.groups: names its GLSL functions and its header slots
    points: points_.Points | None = None

    def __post_init__(self) -> None:
        placed = None if self.points is None else ir.Node(PLACE, {}, self.instances[:1])
        object.__setattr__(self, "_template", placed or self.instances[0])

    @property
    def template(self) -> ir.Node:
        return self._template  # type: ignore[attr-defined]

    @property
    def count(self) -> int:
        return len(self.instances) if self.points is None else len(self.points)

    @property
    def smooth(self) -> bool:
        return self.join.params["mode"] == 1


def culled(group: Group) -> bool:
    """Whether the search tests an instance's ball before its body: only where the body costs
    more than the test (bounds.MIN_COST). Measured on 8 spheres under Transforms: the test
    made the frame 24% slower, the body being a few fetches itself."""
    return bounds.cost(group.template)[id(group.template)] >= bounds.MIN_COST


def colored(group: Group) -> bool:
    """Instance on Points with Point Color: the points' colours multiply the base colour."""
    return group.points is not None and group.join.params.get("color") == 1


@dataclass(frozen=True, eq=False)
class Plan:
    """Per (flattened) root: each Join's members in order (an input node evaluated inline, or a
    Group), and the nodes that only groups use (they get no slots of their own)."""

    members: dict[int, tuple[ir.Node | Group, ...]]
    groups: tuple[Group, ...]
    inside: frozenset[int]


def plan(root: ir.Node) -> Plan:
    """For a flattened root (flatten()). Cached on the root: why not by root in a weak-keyed
    cache: a group holds its Join, often the root itself, and a value that holds its key keeps
    it (every frame's tree stayed alive with its packed block). A root and its plan are a
    cycle the collector frees."""
    found = root.__dict__.get("_plan")
    if found is None:
        found = _plan(root)
        object.__setattr__(root, "_plan", found)  # (as ir.Node keeps its _definition)
    return found


def _plan(root: ir.Node) -> Plan:
    # Joins that keep their inputs inline so that the instances holding them form a group, and
    # those instances' classes ((Join, topology)), grouped from two on: found, and the plan
    # made again, until none is left to find
    inline: set[int] = set()
    eager: set[tuple] = set()
    while True:
        members, groups, more_inline, more_eager = _grouped(root, inline, eager)
        if not more_inline:
            break
        inline |= more_inline
        eager |= more_eager
    return _planned(root, members, groups)


def _grouped(root: ir.Node, inline: set[int], eager: set[tuple]):
    """Each Join's members and the groups, the Joins in `inline` grouping nothing and the
    classes in `eager` grouped from two instances on; and what to add to those two: inputs of
    an outer Join that hold groups, two or more of one topology and each of at most
    MAX_TEMPLATE_NODES nodes, inline their groups and form one. A street of houses whose
    windows would be a group in each house: one group of houses, each with its windows inline,
    one body of code for the street instead of a group's code (inlined at every field call of
    the tracer) per house; measured on llvmpipe, 8 such houses compiled in 41 s before.
    -> (members, groups, Joins for `inline`, classes for `eager`)."""
    members: dict[int, tuple] = {}
    groups: list[Group] = []
    # Subtrees whose values cannot all live in an instance's rows: they place points, read
    # data rows of their own (`fixed`), or hold a group (that would need rows of rows). A Join
    # whose members are all inline can: a house of a few parts is an instance of a street.
    rowless: set[int] = set()
    fixed: set[int] = set()
    grouping: set[int] = set()  # Joins that formed a group
    more_inline: set[int] = set()
    more_eager: set[tuple] = set()
    for n in ir.walk(root):  # children first
        if points_of(n) is not None or n.definition.data is not None:
            fixed.add(id(n))
        if any(id(c) in fixed for c in n.inputs):
            fixed.add(id(n))
        if id(n) in fixed or any(id(c) in rowless for c in n.inputs):
            rowless.add(id(n))
        placed = points_of(n)
        if placed is not None:
            groups.append(Group(n, n.inputs, len(groups), placed))
            members[id(n)] = (groups[-1],)
        if n.op != JOIN:
            continue
        by_shape: dict[tuple, list[ir.Node]] = {}
        held: dict[tuple, list[ir.Node]] = {}  # inputs that hold groups, by topology
        order: list[tuple] = []
        for c in n.inputs:
            holds = id(c) in rowless and id(c) not in fixed and id(n) not in inline
            shape = tuple(ir.topology(c)) if id(c) not in rowless or holds else None
            key = shape if id(c) not in rowless else ("inline", id(c))
            if key not in by_shape:
                by_shape[key] = []
                order.append(key)
            by_shape[key].append(c)
            if holds:
                held.setdefault(shape, []).append(c)
        out: list = []
        for key in order:
            same = by_shape[key]
            fewest = 2 if (id(n), key) in eager else MIN_GROUP
            if key[0] != "inline" and len(same) >= fewest and id(n) not in inline:
                group = Group(n, tuple(same), len(groups))
                groups.append(group)
                out.append(group)
                rowless.add(id(n))
                grouping.add(id(n))
            else:
                out.extend(same)
        members[id(n)] = tuple(out)
        for key, same in held.items():
            if len(same) >= 2 and _size(same[0]) <= MAX_TEMPLATE_NODES:
                more_inline |= {id(m) for c in same for m in ir.walk(c) if id(m) in grouping}
                more_eager.add((id(n), key))
    return members, groups, more_inline, more_eager


def _size(n: ir.Node) -> int:
    return sum(1 for _ in ir.walk(n))


def _planned(root: ir.Node, members: dict[int, tuple], groups: list[Group]) -> Plan:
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
def template_layout(group: Group) -> tuple[list[tuple[ir.Node, list[tuple]]], int, int]:
    """Per node of the template whose values are the instance's, in walk order, its (arg, row
    offset) pairs; the offset of the material index row(s) (for points: the colour row); the
    stride (rows per instance, HEAD_ROWS included). A points group's input keeps its slots."""
    offset = HEAD_ROWS
    layout = []
    nodes = [group.template] if group.points is not None else list(ir.walk(group.template))
    for n in nodes:
        args = []
        for arg in n.arguments():
            args.append((arg, offset))
            offset += 1
        layout.append((n, args))
    if group.points is not None:
        return layout, offset, offset + 1
    n_materials = sum(1 for n in nodes if n.definition.kind is Kind.MATERIAL)
    return layout, offset, offset + math.ceil(n_materials / 4)


def node_instances(group: Group, bounds_of, material_index: dict[int, int], rows_of):
    """A group of Join inputs: per instance its box (bounds.all_bounds) and its values (its
    nodes' rows, then the indices of its Material nodes). -> (lo, hi, rate, values (K, stride,
    4))."""
    boxes = [bounds_of[id(i)] for i in group.instances]
    lo = np.array([b.lo for b in boxes], dtype=np.float64)
    hi = np.array([b.hi for b in boxes], dtype=np.float64)
    rate = np.array([b.rate for b in boxes], dtype=np.float64)
    _, material_row, stride = template_layout(group)
    values = np.zeros((group.count, stride, 4), dtype=np.float32)
    for i, instance in enumerate(group.instances):
        walked = list(ir.walk(instance))
        rows = [rows_of(n) for n in walked]
        if rows:
            values[i, HEAD_ROWS:material_row] = np.concatenate(rows)
        ids = [material_index[id(n)] for n in walked if n.definition.kind is Kind.MATERIAL]
        values[i, material_row:].ravel()[: len(ids)] = ids
    return lo, hi, rate, values


def point_instances(group: Group, bounds_of):
    """An Instance on Points group, vectorised over its points: per point the input's box at
    the point (points.boxes) and its values: the inverse map r0..r2, s (a Transform's), and
    the colour. -> (lo, hi, rate, values (N, stride, 4))."""
    child = bounds_of[id(group.instances[0])]
    placed = group.points
    lo, hi, rate = points_.boxes(placed, child.lo, child.hi, child.rate)
    rows = points_.instance_rows(placed)
    values = np.zeros((len(placed), HEAD_ROWS + 5, 4), dtype=np.float32)
    for i, name in enumerate(("r0", "r1", "r2")):
        values[:, HEAD_ROWS + i] = rows[name]
    values[:, HEAD_ROWS + 3, 0] = rows["s"]
    values[:, HEAD_ROWS + 4, :3] = 1.0 if placed.colors is None else placed.colors
    return lo, hi, rate, values


@dataclass(frozen=True)
class Level:
    """One grid of a group: cells of `size` (3,) from `origin`, `dims` of them; a cell lists
    the instances whose box lies within `reach` of it (entries[start:start + count]). Cells
    are `edge` wide, but one cell spans an axis the whole group fits in (a layer of bodies on
    a floor is a grid of columns: its instances are listed once, not once per layer)."""

    origin: np.ndarray  # (3,)
    edge: float
    size: np.ndarray  # (3,)
    dims: np.ndarray  # (3,) int
    reach: float
    start: np.ndarray  # (cells,) int
    count: np.ndarray  # (cells,) int
    entries: np.ndarray  # (E,) int, instance indices


THIN = 3.0  # an axis the grown hull spans in at most this many edges gets one cell


def _level(lo, hi, inst, edge: float, reach: float, h_lo, extent) -> Level | None:
    """The grid of cells `edge` wide over the hull grown by `reach`, or None when it would
    exceed MAX_CELLS or MAX_PAIRS."""
    origin = h_lo - reach
    span = extent + 2.0 * reach
    thin = span <= THIN * edge
    size = np.where(thin, span * (1.0 + 1e-6), edge)  # why the hair: the far face is inside
    dims = np.where(thin, 1, np.maximum(np.ceil(span / edge), 1)).astype(np.int64)
    # why int32: MAX_CELLS and MAX_PAIRS fit, and the sort below is twice as fast
    # (np.maximum and minimum: np.clip is several times slower on 100,000 rows)
    top = dims - 1
    first = np.minimum(np.maximum(np.floor((lo - reach - origin) / size), 0), top).astype(np.int32)
    last = np.minimum(np.maximum(np.floor((hi + reach - origin) / size), 0), top).astype(np.int32)
    spans = last - first + 1
    counts = spans[:, 0].astype(np.int64) * spans[:, 1] * spans[:, 2]
    if np.prod(dims) > MAX_CELLS or counts.sum() > MAX_PAIRS:
        return None
    # The (cell, instance) entries, a class of instances at a time: those whose boxes span the
    # same cells along each axis (instances of one size: one class) take the same offsets from
    # their first cell. Ordered by first cell, each offset gives a sorted run of cells, and a
    # stable sort merges runs: 5x faster than sorting entries listed instance by instance.
    stride = np.array([1, dims[0], dims[0] * dims[1]], dtype=np.int32)
    base = first @ stride
    kind_of = spans[:, 0] + (spans[:, 1] + spans[:, 2] * (int(dims[1]) + 1)) * (int(dims[0]) + 1)
    cells, owners = [], []
    for kind in np.unique(kind_of):
        members = np.flatnonzero(kind_of == kind).astype(np.int32)
        members = members[np.argsort(base[members], kind="stable")]
        sx, sy, sz = spans[members[0]]
        z, y, x = np.mgrid[0:sz, 0:sy, 0:sx].astype(np.int32)
        offsets = (x * stride[0] + y * stride[1] + z * stride[2]).reshape(-1)
        cells.append((offsets[:, None] + base[members][None, :]).reshape(-1))
        owners.append(np.tile(members, len(offsets)))
    cell, owner = np.concatenate(cells), np.concatenate(owners)
    # (any order within a cell is exact: the search keeps the two nearest)
    order = np.argsort(cell, kind="stable")
    count = np.bincount(cell, minlength=int(np.prod(dims)))
    start = np.cumsum(count) - count
    return Level(origin, edge, size, dims, reach, start, count, inst[owner[order]])


def build_levels(lo: np.ndarray, hi: np.ndarray, rate: np.ndarray, k: float):
    """The grids of K boxes (K, 3) lo and hi with rates (K,), for a blend radius k: level l
    has cells edge0 2^l wide and reach R_l = edge_l / 2 + k / c, so it is exact for field
    values below c R_l - k = c edge_l / 2 (joins' docstring); the last level lists every
    instance in one cell that covers all space, exact for any value. A caller that needs the
    field exact up to a slack S (a soft shadow's penumbra, the AO reach) takes the first level
    exact beyond S, or the coarsest grid (MAX_GRID_LEVELS). -> (levels, always (A,) int:
    instances without a finite box, which every cell lists, c: the smallest rate, hull lo,
    hull hi)."""
    finite = np.all(np.abs(lo) < bounds.BIG, axis=1) & np.all(np.abs(hi) < bounds.BIG, axis=1)
    finite &= rate > 0.0
    always, inst = np.flatnonzero(~finite), np.flatnonzero(finite)
    everything = Level(
        np.full(3, -bounds.BIG), 2.0 * bounds.BIG, np.full(3, 2.0 * bounds.BIG),
        np.ones(3, dtype=np.int64), bounds.BIG, np.zeros(1, dtype=np.int64),
        np.array([len(inst)]), inst,
    )  # fmt: skip
    if len(inst) == 0:
        return [everything], always, 1.0, np.zeros(3), np.zeros(3)
    flo, fhi = lo[inst], hi[inst]
    c = float(np.min(rate[inst]))
    h_lo, h_hi = flo.min(axis=0), fhi.max(axis=0)
    extent = np.maximum(h_hi - h_lo, 1e-6)
    # Cells at least as wide as the instances and the blend, about CELLS_PER_INSTANCE of them
    # each: an instance is then listed by about 8 cells of a level.
    edge = max(
        float(np.cbrt(np.prod(extent) / (CELLS_PER_INSTANCE * len(inst)))),
        float(np.median(np.max(fhi - flo, axis=1))),
        2.0 * k / c,
        1e-6,
    )
    levels: list[Level] = []
    while len(levels) < MAX_GRID_LEVELS:
        level = _level(flo, fhi, inst, edge, 0.5 * edge + k / c, h_lo, extent)
        if level is not None:
            levels.append(level)
            if np.prod(level.dims) <= 8:  # why: coarser than this is the list of all
                break
        edge *= 2.0
    return levels + [everything], always, c, h_lo, h_hi


@dataclass(frozen=True)
class Packed:
    """A group's acceleration data, as packed: see pack_group."""

    header: np.ndarray  # (GROUP_SLOTS, 4)
    rows: np.ndarray  # (n, 4), from the row the header names


def pack_group(
    group: Group,
    instances: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    first_row: int,
    to_root: tuple[float, float] = (0.0, 1.0),
    closing: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> Packed:
    """The group's header (parameter block) and data rows, which start at `first_row` of the
    data texture. `instances`: (lo, hi, rate, values) from node_instances or point_instances;
    `to_root` the Join's (margin, scale) in the root's distance units (bounds.to_root), which
    convert the caller's slack into the Join's units.

    `closing`: the instances at the shutter's close (motion blur): the grids and balls are
    then built over the boxes of both times, and the close's values follow the open's where
    any of them differ.

    header: (rows from the values to the close's, or 0, level count, exactness unit c edge0 /
    2, values row), (hull lo, c), (hull hi, number of `always` instances), (stride, margin,
    scale, 0), then LEVEL_ROWS per level. Data: per level one row per cell (list start, count)
    and its lists (LIST_WIDTH indices a row, the `always` ones first); then per instance its
    box rows and its values (then the close's)."""
    k = group.join.params["k"] if group.smooth else 0.0
    lo, hi, rate, values = instances
    if closing is not None:  # motion blur: grids and balls that hold both times
        lo, hi = np.minimum(lo, closing[0]), np.maximum(hi, closing[1])
        rate = np.minimum(rate, closing[2])
    levels, always, c, h_lo, h_hi = build_levels(lo, hi, rate, k)
    table = np.zeros((LEVEL_ROWS * (MAX_GRID_LEVELS + 1), 4), dtype=np.float32)
    chunks: list[np.ndarray] = []
    row = first_row
    for i, level in enumerate(levels):
        cells = np.zeros((len(level.start), 4), dtype=np.float32)
        cells[:, 0] = level.start + len(always)
        cells[:, 1] = level.count
        listed = np.concatenate([always, level.entries]).astype(np.float32)
        lists = np.zeros((max(-(-len(listed) // LIST_WIDTH), 1), LIST_WIDTH), dtype=np.float32)
        lists.ravel()[: len(listed)] = listed
        at = LEVEL_ROWS * i
        table[at] = (*level.origin, level.reach)
        table[at + 1, :3] = level.size
        table[at + 2, :3] = level.dims
        table[at + 3] = (row, row + len(cells), 0.0, 0.0)
        chunks += [cells, lists]
        row += len(cells) + len(lists)
    stride = values.shape[1]
    # f >= c dist(box) >= c (|p - centre| - radius): a ball that holds the box is a bound too,
    # with the group's least rate c (in the header); an unbounded box gives an infinite ball
    lo_, hi_ = np.clip(lo, -bounds.BIG, bounds.BIG), np.clip(hi, -bounds.BIG, bounds.BIG)
    values[:, 0, :3] = (lo_ + hi_) / 2.0
    values[:, 0, 3] = np.minimum(np.linalg.norm(hi_ - lo_, axis=1) / 2.0, bounds.BIG)
    unit = 0.5 * c * levels[0].edge if len(levels) > 1 else bounds.BIG
    # the values at the close after the open's, where they move (its balls: read unmixed)
    moving = closing is not None and not np.array_equal(
        closing[3][:, HEAD_ROWS:], values[:, HEAD_ROWS:]
    )
    ending = [closing[3]] if moving else []
    head = np.array(
        [
            (values.size // 4 if ending else 0.0, len(levels), unit, row),
            (*h_lo, c),
            (*h_hi, len(always)),
            (stride, min(to_root[0], bounds.BIG), to_root[1], 0.0),
        ],
        dtype=np.float32,
    )
    header = np.concatenate([head, table])
    return Packed(header, np.concatenate([*chunks, *(v.reshape(-1, 4) for v in [values, *ending])]))


EVERYTHING = 1e29  # a slack from this on evaluates every instance (plain tracing: 1e30)


def level_of(header: np.ndarray, slack: float) -> int:
    """The first level exact beyond the caller's slack (root units), or the coarsest grid;
    the list of all instances for plain tracing. The GLSL's twin."""
    unit, count = float(header[0, 2]), int(header[0, 1])
    margin, scale = float(header[3, 1]), float(header[3, 2])
    if not slack < EVERYTHING:
        return count - 1
    need = (slack + margin) / max(scale, 1e-30) / unit
    return min(max(int(np.ceil(np.log2(max(need, 1.0)))), 0), max(count - 2, 0))


def candidates(
    header: np.ndarray, data: np.ndarray, points: np.ndarray, slack: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The numpy twin of the GLSL search (codegen's sdf_group<i>): per point its candidate
    instances and the fallback value, from a group's header and the whole packed array (its
    rows are absolute). -> (point index (P,), instance (P,), fallback (N,)) over the pairs."""
    h = header.astype(np.float64)
    at = HEAD_SLOTS + LEVEL_ROWS * level_of(header, slack)
    origin, reach = h[at, :3], float(h[at, 3])
    size, dims = h[at + 1, :3], h[at + 2, :3].astype(np.int64)
    cells_row, lists_row = int(h[at + 3, 0]), int(h[at + 3, 1])
    q = np.maximum(h[1, :3] - points, points - h[2, :3])
    fallback = h[1, 3] * np.maximum(np.linalg.norm(np.maximum(q, 0.0), axis=1), reach)
    n_always = int(h[2, 3])
    cellf = np.floor((points - origin) / size)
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
