"""IR -> GLSL. Pure and deterministic: the same topology gives the same source, whatever the
values, because every value is read from the parameter block `SDF_P[slot]`. A final render may
fold constants instead (`constants`): the values that do not change with the frame become
literals, so the compiler unrolls loops and folds arithmetic (measured: twice as fast on
llvmpipe), at the price of a compile whenever one of them changes.

The generated part is two functions over the same tree (the seed's "two algebras"):
`float sdf_map(vec3 p)` for the distance and `SdfSurface sdf_surface(vec3 p)` for the material
at a surface point, blended where smooth operations meet. Before either, each group of a Join
(joins.py) gets its body once, as functions that read the instance's values from the data
texture, and a search over the grid's candidates.

Everything here walks trees without recursion (trampoline.py): a tree may be 10,000 deep.
"""

from __future__ import annotations

import contextlib
import gc
import hashlib
import weakref
from collections import OrderedDict
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from . import bounds, ir, joins, trampoline
from .registry import FrameContext, GpuArg, Kind, Op

FLOAT32_MAX = float(np.finfo(np.float32).max)
DEFAULT_SURFACE = ("static", 0, "p")  # bodies under no Material node
# In a group's body: the surface of the Join's context, which the caller fills in (id -1).
INHERITED_SURFACE = ("static", -1, "q")
# why 4096: 64 KiB of vec4s, the uniform block size llvmpipe and desktop GPUs give; a larger
# block is read from the data texture instead (SDF_PARAMS_IN_DATA), so no tree fails to link
MAX_UNIFORM_SLOTS = 4096
# The block every device takes: OpenGL 4.3 and Vulkan guarantee 16 KiB (MAX_UNIFORM_BLOCK_SIZE,
# maxUniformBufferRange). A device known to take more says so (gpu_runtime.device_limits), and
# the caller passes its slots to generate() and pack_motion(): on llvmpipe, a block of 1,184
# slots read from the texture instead of a 64 KiB block drew 4x slower (2.7 s -> 10.9 s).
PORTABLE_UNIFORM_SLOTS = 1024
DATA_WIDTH = 1 << 10  # texels per row of the data texture (glsl/prelude.glsl, SDF_DATA_SHIFT)
MAX_DATA_ROWS = 16384  # texture rows every OpenGL 4.3 driver here takes (16 M vec4s)
MAX_NESTING = 24  # nested box tests in one function: deeper, a subtree is evaluated plainly


@dataclass(frozen=True)
class Program:
    """What the GPU runtime needs for one topology."""

    key: str  # topology hash (and folded values' hash): the shader cache key
    functions: str  # the op library functions this tree uses, each once, in a stable order
    scene: str  # the groups' functions, sdf_map and sdf_surface
    n_slots: int  # vec4 slots in the parameter block
    # The block exceeds the uniform block's slots: the program reads it from the data texture.
    params_in_data: bool = False
    motion: bool = False  # motion blur: values mixed between two blocks (shader.assemble)

    @property
    def source(self) -> str:
        return self.functions + "\n" + self.scene


def prepared(root: ir.Node) -> tuple[ir.Node, joins.Plan]:
    """The tree every pass reads: unions flattened into Joins, and the Joins' groups."""
    flat = joins.flatten(root)
    return flat, joins.plan(flat)


def slot_layout(root: ir.Node) -> Iterator[tuple[ir.Node, list[tuple[GpuArg, int]]]]:
    """Per node of the prepared tree in walk order (but those only groups use: their values
    are rows of the data texture), its GPU arguments and their slots. One vec4 per argument:
    the block stays simple to pack and to read."""
    flat, plan = prepared(root)
    slot = 0
    for n in ir.walk(flat):
        if id(n) in plan.inside:
            continue
        args = []
        for arg in n.definition.arguments():
            args.append((arg, slot))
            slot += 1
        yield n, args


def op_slot_count(root: ir.Node) -> int:
    return sum(len(args) for _, args in slot_layout(root))


def group_slot(root: ir.Node, group: joins.Group) -> int:
    """The first of a group's header slots: after the ops' slots."""
    return op_slot_count(root) + joins.GROUP_SLOTS * group.index


def pack_params(root: ir.Node, ctx: FrameContext | None = None) -> np.ndarray:
    """(n_slots + data rows, 4) float32: the parameter block for this tree's values in this
    frame (the ops' arguments, the groups' headers, the bounding boxes of bounds.pack), then
    the rest of the data texture (the groups' grids and instance rows, joins.pack_group). The
    GPU runtime uploads the first n_slots rows as the block and all of them as the texture."""
    with _cycles_uncollected():
        return _pack_params(root, ctx or FrameContext())


@contextlib.contextmanager
def _cycles_uncollected():
    """Python's cyclic garbage collector paused: packing allocates a few objects per node and
    makes no cycles, yet the collector scanned the growing heap again and again (measured:
    1,024 houses of 16 windows packed in 5.7-6.0 s paused, 7.1-11.8 s not)."""
    paused = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if paused:
            gc.enable()


def _pack_params(root: ir.Node, ctx: FrameContext, closing=None, uniform_slots: int = 0):
    """pack_params; with `closing` (the tree and its context at the shutter's close) the pair
    of pack_motion, whose blocks go to the texture beyond `uniform_slots`."""
    flat, plan = prepared(root)
    frame_free = _PACKED.get(flat) if closing is None else None
    if frame_free is not None:
        return frame_free
    size = block_size(root)
    # where the data rows start: after the block, or with motion blur of a block read from the
    # texture after both blocks (the close's is read SDF_BLOCK_ROWS rows after the open's)
    in_data = size > min(uniform_slots, MAX_UNIFORM_SLOTS)
    start = 2 * size if closing is not None and in_data else size
    opened = _At.of(root, ctx, start)
    times = [opened]
    if closing is not None:  # (its ops' data rows are the open's: a mesh's grid holds still)
        times.append(_At.of(*closing, start, [len(d) for d in opened.data]))
    data = list(opened.data)
    headers = []
    row = start + sum(len(d) for d in data)
    for i, group in enumerate(plan.groups):
        found = [t.instances(i) for t in times]
        if len({len(values) for *_, values in found}) > 1:
            raise MotionError("the instances of a Join or Instance on Points change in number")
        # (the conservative units of both times: the larger margin, the smaller scale)
        units = [t.to_root[id(t.plan.groups[i].join)] for t in times]
        to_root = (max(u[0] for u in units), min(u[1] for u in units))
        grid = joins.pack_group(group, found[0], row, to_root, *found[1:])
        headers.append(grid.header)
        data.append(grid.rows)
        row += len(grid.rows)
    if closing is None:
        packed = np.concatenate([*opened.rows, *headers, opened.boxes, *data])
        if not any(n.definition.reads_frame for n in ir.walk(flat)):
            packed.setflags(write=False)  # why: shared by every frame of this tree
            _PACKED[flat] = packed
        return packed
    blocks = [np.concatenate([*t.rows, *headers, t.boxes]) for t in times]
    _boxes_of_both(root, *blocks)
    both = blocks if start > size else blocks[:1]
    return np.concatenate([*both, *data]), blocks[1]


class MotionError(ValueError):
    """The tree differs in shape between the shutter's open and close: no motion blur."""


def pack_motion(
    opened: ir.Node,
    ctx_open: FrameContext,
    closed: ir.Node,
    ctx_close: FrameContext,
    uniform_slots: int = PORTABLE_UNIFORM_SLOTS,
) -> tuple[np.ndarray, np.ndarray]:
    """Motion blur's packing of one topology at the shutter's open and close: (all of
    pack_params at the open, the block at the close); where the blocks are read from the
    texture (beyond `uniform_slots`, as in generate()), the open's texture holds the close's
    block right after its own. A sample mixes the two blocks at its time (glsl/prelude.glsl,
    SDF_P), so the bounding boxes hold both times (no box clips a moving body), and so do the
    groups' headers, grids and instance balls: each group is built over its instances' boxes
    at both times, and its instance values are written twice where they move, the close's a
    header-given number of rows after the open's (SDF_DM mixes them as SDF_P does). Raises
    MotionError where the topology or the instances' number differ (no blur then: the caller
    says so). The values mix linearly: a body that turns within the shutter reads a mix of
    two inverse maps, so it swells a little at mid-shutter (by 1 / cos(a / 2) across a turn of
    a: 1% at 16 degrees), beyond boxes that hold where it is at either end."""
    if ir.topology_key(opened) != ir.topology_key(closed):
        raise MotionError("its nodes or menus differ")
    with _cycles_uncollected():
        return _pack_params(opened, ctx_open, (closed, ctx_close), uniform_slots)


def _boxes_of_both(root: ir.Node, opened: np.ndarray, closed: np.ndarray) -> None:
    """Widens the blocks' boxes (bounds.pack: (lo, rate), (hi, margin), (scale, ...)) to hold
    both times: a sample between them mixes the values, and its shapes lie in between. The
    rates and scales are the smaller, the margins the larger: a bound that holds at both."""
    boxes = box_rows(root)
    rows = [slice(boxes.start + k, boxes.stop, bounds.SLOTS) for k in range(3)]
    lo, hi, scale = rows
    opened[lo] = closed[lo] = np.minimum(opened[lo], closed[lo])
    opened[hi] = closed[hi] = np.maximum(opened[hi], closed[hi])
    opened[scale, 0] = closed[scale, 0] = np.minimum(opened[scale, 0], closed[scale, 0])


@dataclass(frozen=True)
class _At:
    """A tree's values at one time (its frame context): the ops' rows and own data rows, the
    bodies' bounds and the block's boxes, and the groups' instances on demand."""

    plan: joins.Plan
    ctx: FrameContext
    all_bounds: dict
    to_root: dict
    boxes: np.ndarray
    rows: list[np.ndarray]
    data: list[np.ndarray]
    material_index: dict[int, int]

    @classmethod
    def of(cls, root: ir.Node, ctx: FrameContext, first: int, lengths=None) -> _At:
        """`first`: the data texture's row of the ops' data; `lengths`: another time's data
        lengths to place them by instead (none are made then)."""
        flat, plan = prepared(root)
        all_bounds = bounds.all_bounds(flat, ctx)
        to_root = bounds.to_root(flat, all_bounds)
        boxes = bounds.pack(flat, ctx, plan.inside, (all_bounds, to_root))
        rows, data = _op_rows(list(slot_layout(root)), ctx, first, lengths)
        index = {id(m): i + 1 for i, m in enumerate(ir.materials(flat))} if plan.groups else {}
        return cls(plan, ctx, all_bounds, to_root, boxes, rows, data, index)

    def instances(self, i: int):
        """Group i's (lo, hi, rate, values): joins.node_instances or point_instances."""
        group = self.plan.groups[i]
        if group.points is not None:
            return joins.point_instances(group, self.all_bounds)
        rows_of = lambda n: _rows(n, self.ctx)  # noqa: E731
        return joins.node_instances(group, self.all_bounds, self.material_index, rows_of)


# The whole packing of trees that read no frame context (no LOD node), by flattened root: the
# viewport packs the same tree every frame, and 100,000 instances take half a second.
_PACKED: weakref.WeakKeyDictionary[ir.Node, np.ndarray] = weakref.WeakKeyDictionary()


def block_size(root: ir.Node) -> int:
    """Rows of the parameter block: the ops' slots, the groups' headers, the boxes (the
    scene's last)."""
    flat, plan = prepared(root)
    tested = bounds.tested(flat, plan.inside)
    return (
        op_slot_count(root)
        + joins.GROUP_SLOTS * len(plan.groups)
        + bounds.SLOTS * (len(tested) + 1)
    )


def box_rows(root: ir.Node) -> slice:
    """The block's bounding boxes (bounds.SLOTS rows each, bounds.pack): its last rows."""
    flat, plan = prepared(root)
    start = op_slot_count(root) + joins.GROUP_SLOTS * len(plan.groups)
    return slice(start, block_size(root))


def _op_rows(
    layout, ctx: FrameContext, first: int, lengths: list[int] | None = None
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The ops' slot rows, and their own data rows (Op.data: a mesh's grid) from row `first`
    of the data texture on, each op's `data` argument set to where its rows start (why not in
    _rows: where depends on the whole tree; the rows do not). With `lengths` (the data's row
    counts, in order) the rows are placed by them and no data is made."""
    rows, data = [], []
    sizes = iter(lengths) if lengths is not None else None
    for n, args in layout:
        own = _rows(n, ctx)
        if n.definition.data is not None:
            own = own.copy()
            own[[a.name for a, _ in args].index("data")] = (first, 0.0, 0.0, 0.0)
            if sizes is None:
                data.append(op_data(n))
                first += len(data[-1])
            else:
                first += next(sizes)
        rows.append(own)
    return rows, data


def op_data(n: ir.Node) -> np.ndarray:
    """A node's Op.data rows, cached (nodes are immutable; a mesh's grid is megabytes)."""
    own = _DATA.get(n)
    if own is None:
        own = _DATA[n] = np.asarray(n.definition.data(n.params), dtype=np.float32)
    return own


_DATA: weakref.WeakKeyDictionary[ir.Node, np.ndarray] = weakref.WeakKeyDictionary()


def data_texture(packed: np.ndarray) -> np.ndarray:
    """(H, DATA_WIDTH, 4) float32: pack_params' rows laid out as the data texture's texels.
    Raises ValueError (saying how much) for a scene beyond what a texture holds."""
    height = max(-(-len(packed) // DATA_WIDTH), 1)
    if height > MAX_DATA_ROWS:
        raise ValueError(
            f"the scene needs {len(packed):,} rows of values and grids, more than the "
            f"{MAX_DATA_ROWS * DATA_WIDTH:,} a GPU texture holds; use fewer instances"
        )
    texels = np.zeros((height * DATA_WIDTH, 4), dtype=np.float32)
    texels[: len(packed)] = packed
    return texels.reshape(height, DATA_WIDTH, 4)


def _rows(n: ir.Node, ctx: FrameContext) -> np.ndarray:
    """A node's packed argument rows, cached where they read no frame context: by node, and by
    value (many nodes of one tree share their values: a street's windows)."""
    if n.definition.reads_frame:
        return _node_rows(n, n.definition.arguments(), ctx)
    own = _ROWS.get(n)
    if own is None:
        key = ir.value_key(n)
        own = _ROWS_BY_VALUE.get(key) if key is not None else None
        if own is None:
            own = _node_rows(n, n.definition.arguments(), ctx)
            own.setflags(write=False)  # why: shared by every node of these values
            if key is not None:
                _ROWS_BY_VALUE[key] = own
                while len(_ROWS_BY_VALUE) > MAX_ROWS_BY_VALUE:  # the oldest go first
                    _ROWS_BY_VALUE.popitem(last=False)
        _ROWS[n] = own
    return own


# A node's packed rows where they read no frame context: nodes are immutable, and the viewport
# packs the same tree every frame. By value too, the newest MAX_ROWS_BY_VALUE of them (a slider
# drag makes new values at every step: the cache must not grow with the session).
_ROWS: weakref.WeakKeyDictionary[ir.Node, np.ndarray] = weakref.WeakKeyDictionary()
_ROWS_BY_VALUE: OrderedDict[tuple, np.ndarray] = OrderedDict()
MAX_ROWS_BY_VALUE = 1 << 16


def _node_rows(n: ir.Node, args: list[GpuArg], ctx: FrameContext) -> np.ndarray:
    packed = n.definition.packed(n.params, ctx)
    rows = np.zeros((len(args), 4), dtype=np.float64)
    for i, arg in enumerate(args):
        value = packed[arg.name]
        if isinstance(value, int | float):  # (bool is an int)
            rows[i, 0] = value
        else:
            value = np.ravel(value)
            rows[i, : value.size] = value
    # why: extreme values (a location near the float limit over a tiny scale) would overflow
    # float32 into inf; the largest float keeps the body as far, and finite
    return np.clip(rows, -FLOAT32_MAX, FLOAT32_MAX).astype(np.float32)


def menu_constants(root: ir.Node) -> dict[int, np.ndarray]:
    """The slots of menu choices (ir.menus): literals in every program, the viewport's too,
    since a menu is part of the topology. A Material's pattern: the plain colour then leaves
    out the noise pattern's code (its compile and first draw 15% shorter on the demo, its
    frames 8% faster)."""
    out = {}
    for n, args in slot_layout(root):
        choices = {p.name for p in n.definition.params if p.items}
        for arg, slot in args:
            if arg.name in choices:  # an INT the op does not pack (registry._check)
                out[slot] = np.array([n.params[arg.name], 0.0, 0.0, 0.0], dtype=np.float32)
    return out


def constant_slots(root: ir.Node, ctx: FrameContext) -> dict[int, np.ndarray]:
    """The op slots whose values do not depend on the frame (camera, pixel footprint, LOD
    scale): the same when packed under `ctx` and under a different context. Folding just these
    keeps a moving camera from recompiling."""
    other = FrameContext(
        view_origin=tuple(v + 1.618 for v in ctx.view_origin),
        pixel_angle=ctx.pixel_angle * 1.5 + 1e-3,
        lod_scale=ctx.lod_scale * 0.5 + 0.25,
        view_range=ctx.view_range * 0.5 + 7.0,
    )
    # why only the ops' rows: they are what folds, and packing a group's grids twice for a
    # LOD tree of a hundred thousand instances would cost a second
    layout = list(slot_layout(root))
    if not layout:
        return {}
    size = block_size(root)
    a = np.concatenate(_op_rows(layout, ctx, size)[0])
    b = np.concatenate(_op_rows(layout, other, size)[0])
    return {i: a[i] for i in range(len(a)) if np.array_equal(a[i], b[i])}


def _literal(x: float) -> str:
    """A GLSL float literal that reads back as exactly this float32."""
    text = repr(float(np.float32(x)))
    return text if any(c in text for c in ".e") else text + ".0"


def _read(arg: GpuArg, source: str, literal: np.ndarray | None = None) -> str:
    """A GPU argument from its vec4 `source` (a block slot or a data row), or as a literal."""
    if literal is not None:
        v = literal
        return {
            "float": lambda: _literal(v[0]),
            "int": lambda: str(int(v[0])),
            "bool": lambda: "true" if v[0] != 0.0 else "false",
            "vec3": lambda: f"vec3({', '.join(_literal(x) for x in v[:3])})",
            "vec4": lambda: f"vec4({', '.join(_literal(x) for x in v)})",
        }[arg.glsl]()
    return {
        "float": f"{source}.x",
        "int": f"int({source}.x)",
        "bool": f"({source}.x != 0.0)",
        "vec3": f"{source}.xyz",
        "vec4": source,
    }[arg.glsl]


def _menu_literal(n: ir.Node, arg: GpuArg) -> np.ndarray | None:
    """A menu choice is topology (ir.menus): always a literal."""
    if any(p.items and p.name == arg.name for p in n.definition.params):
        return np.array([n.params[arg.name], 0.0, 0.0, 0.0], dtype=np.float32)
    return None


class _Emitter:
    """Straight-line SSA code for one function. A value is keyed by (node, point variable,
    material context): a shared subtree under the same point and material is computed once.

    With materials, each value also carries its surface: a leaf, either ("static", k, q), the
    k-th Material node (0: the default, -1: inherited from the caller) evaluated at point
    variable q, or ("dynamic", var), an SdfSurface variable (a group's instance, the nearest
    copy of a repetition); or ("mix", terms), where children with different surfaces meet:
    (leaf, weight, dominant) triples of GLSL expressions, the surface being the leaves'
    weighted sum plus the default material with the rest of the weight, and its index that of
    the dominant leaf. The Material nodes are evaluated once, at the end (materialize()).

    Why weights, not SdfSurface values mixed on the way: a surface carried through the box
    tests' branches and the Joins' picks is thirteen values the compiler merges at every
    branch, and every Material was an inlined call. The demo's viewport program compiled and
    first drew in 1.9-2.2 s so, 1.1-1.2 s now (llvmpipe, 80x45, Mesa's cache off).

    `args[id(node)]` is the node's GPU arguments as GLSL expressions, and `material_ids[k]`
    the k-th Material node's index as one: for the scene function literals and block slots,
    for a group's body reads of the instance's row. `material_rows[k]` is the index of the
    k-th Material's first value as GLSL, read at run time by `material_read` (SDF_PV for
    block slots, sdf_data for a row); `fallback` the index where no leaf dominates."""

    def __init__(
        self,
        with_material: bool,
        args: dict[int, list[str]],
        materials: list[ir.Node],
        material_ids: list[str],
        plan: joins.Plan | None = None,
        bound_slot: dict[int, int] | None = None,
        group_slot: dict[int, int] | None = None,
        material_rows: list[str] | None = None,
        material_read: str = "SDF_PV",
        fallback: int = 0,
    ):
        self.lines: list[str] = []
        self.material_rows = material_rows or []
        self.material_read = material_read
        self.fallback = fallback
        self.counter = 0
        self.with_material = with_material
        self.argument_text = args
        self.material_index = {id(m): i + 1 for i, m in enumerate(materials)}
        self.material_nodes = {i + 1: m for i, m in enumerate(materials)}
        self.material_ids = material_ids
        self.memo: dict[tuple, tuple[str, tuple]] = {}
        self.plan = plan
        # Subtrees that skip themselves far from their box (bounds.py), by id -> first slot.
        self.bound_slot = bound_slot or {}
        self.group_slot = group_slot or {}  # Group index -> its first header slot
        self.depth = 0  # nested box tests and copy loops around the current line

    def fresh(self, prefix: str) -> str:
        self.counter += 1
        return f"{prefix}{self.counter}"

    def emit(self, n: ir.Node, p: str, material: tuple) -> tuple[str, tuple]:
        """-> (distance variable, surface) of node n evaluated at point p."""
        return trampoline.run(self._visit, n, p, material)

    def _visit(self, n: ir.Node, p: str, material: tuple):
        key = (id(n), p, material if self.with_material else None)
        if key not in self.memo:
            if id(n) in self.bound_slot and self.depth < MAX_NESTING:
                self.memo[key] = yield from self._emit_bounded(n, p, material)
            else:
                self.memo[key] = yield from self._emit(n, n.definition, p, material)
        return self.memo[key]

    def _scoped(self, body):
        """Runs the generator `body` with its lines and memo entries kept apart: -> (its result,
        its lines). Values computed inside a branch or loop are scoped to it."""
        outer_lines, outer_memo = self.lines, dict(self.memo)
        self.lines = []
        self.depth += 1
        result = yield from body
        self.depth -= 1
        inner, self.lines, self.memo = self.lines, outer_lines, outer_memo
        return result, inner

    def _emit_bounded(self, n: ir.Node, p: str, material: tuple):
        """Far from the subtree's box its bound stands in for it; near, it is evaluated. Values
        computed inside the branch are scoped to it, as in a copy loop."""
        slot = self.bound_slot[id(n)]
        d, b = self.fresh("d"), self.fresh("b")
        lo, hi, scale = (f"SDF_P({slot + i})" for i in range(bounds.SLOTS))
        self.lines.append(f"float {b} = sdf_bound({p}, {lo}, {hi});")
        self.lines.append(f"float {d} = {b};")
        copied: list[str] = []

        def body():
            child, surface = yield from self._emit(n, n.definition, p, material)
            self.lines.append(f"{d} = {child};")
            if self.with_material and surface != material:
                # The branch's terms are copied out; where it is skipped they weigh 0 (its
                # weight in the combination above is 0 too: the bound exceeds the blends'
                # margins), so the default takes the rest.
                surface = ("mix", tuple(self._copy_out(t, p, copied) for t in self._terms(surface)))
            return surface

        surface, inner = yield from self._scoped(body())
        self.lines.extend(copied)
        self.lines.append(f"if (!sdf_far({b}, {hi}, {scale})) {{")
        self.lines.extend("    " + line for line in inner)
        self.lines.append("}")
        return d, surface

    def _copy_out(self, term: tuple, p: str, declared: list[str]) -> tuple:
        """A term computed inside a branch, as variables declared before it (in `declared`)
        and assigned in it: weight 0 where the branch is skipped."""
        leaf, weight, dominant = term
        w, o = self.fresh("w"), self.fresh("o")
        declared += [f"float {w} = 0.0;", f"bool {o} = false;"]
        self.lines += [f"{w} = {weight};", f"{o} = {dominant};"]
        if leaf[0] == "dynamic":
            s = self.fresh("s")
            declared.append(f"SdfSurface {s} = {self.materialize(DEFAULT_SURFACE)};")
            self.lines.append(f"{s} = {leaf[1]};")
            leaf = ("dynamic", s)
        elif leaf[2] != p:  # a point computed inside the branch
            q = self.fresh("p")
            declared.append(f"vec3 {q} = {p};")
            self.lines.append(f"{q} = {leaf[2]};")
            leaf = ("static", leaf[1], q)
        return leaf, w, o

    def args(self, node: ir.Node) -> str:
        return ", ".join(self.argument_text[id(node)])

    def _call(self, name: str, *first: str, node: ir.Node) -> str:
        extra = self.args(node)
        return f"{name}({', '.join(first + ((extra,) if extra else ()))})"

    # Surfaces as weighted leaves ------------------------------------------------------------
    def _value(self, glsl_type: str, expression: str) -> str:
        """`expression` as a variable, unless it is a literal or a variable already."""
        if expression.replace(".", "").replace("_", "").isalnum():
            return expression
        v = self.fresh("w" if glsl_type == "float" else "o")
        self.lines.append(f"{glsl_type} {v} = {expression};")
        return v

    @staticmethod
    def _terms(surface: tuple) -> tuple:
        """(leaf, weight, dominant) triples; the default and the inherited surface are the rest
        of the weight, so they are no leaf."""
        if surface[0] == "mix":
            return surface[1]
        if surface[0] == "static" and surface[1] <= 0:
            return ()
        return ((surface, "1.0", "true"),)

    def _scaled(self, terms: tuple, factor: str, dominant: str) -> list:
        out = []
        for leaf, w, o in terms:
            w = factor if w == "1.0" else f"{w} * {factor}"
            o = dominant if o == "true" else f"{o} && {dominant}"
            out.append((leaf, self._value("float", w), self._value("bool", o)))
        return out

    def _sum(self, *parts: list) -> tuple:
        """The terms of surfaces that share out the weight (and the dominance) between them,
        a leaf in several of them once."""
        merged: dict[tuple, tuple[str, str]] = {}
        for terms in parts:
            for leaf, w, o in terms:
                if leaf in merged:
                    w0, o0 = merged[leaf]
                    w, o = self._value("float", f"{w0} + {w}"), self._value("bool", f"{o0} || {o}")
                merged[leaf] = (w, o)
        return tuple((leaf, w, o) for leaf, (w, o) in merged.items())

    def _mix(self, a: tuple, b: tuple, weight: str) -> tuple:
        """Surface a blended with b at b's weight `weight`; the index is b's where its weight
        exceeds one half (evaluate._mix's rule)."""
        t = self._value("float", weight)
        high = self._value("bool", f"{t} > 0.5")
        u = self._value("float", f"1.0 - {t}")
        return (
            "mix",
            self._sum(
                self._scaled(self._terms(a), u, f"!{high}"), self._scaled(self._terms(b), t, high)
            ),
        )

    def _reads_values(self, k: int) -> bool:
        """Whether the k-th Material reads values at run time (else they are all literals)."""
        texts = self.argument_text[id(self.material_nodes[k])]
        return any("SDF_P(" in a or "sdf_group" in a for a in texts)  # (a group's rows)

    def _material_call(self, k: int, q: str) -> str:
        node = self.material_nodes[k]
        return self._call(node.definition.glsl_name, "p", q, node=node)

    def materialize(self, surface: tuple, inherited: str | None = None) -> str:
        """An SdfSurface expression for the surface (its lines emitted first): the leaves'
        Materials summed by weight, those that read their values through one call in a loop
        where several meet. The rest of the weight is the default material's, or, with
        `inherited` (a group's body), the caller's: that variable gets it, and the leaves' sum
        is scaled to a whole."""
        terms = self._terms(surface)
        if not terms:
            k = surface[1] if surface[0] == "static" else self.fallback
            if inherited:
                self.lines.append(f"{inherited} = 1.0;")
            return f"SdfSurface(sdf_default_material(), {k})"
        if len(terms) == 1 and terms[0][1] == "1.0":
            if inherited:
                self.lines.append(f"{inherited} = 0.0;")
            leaf = terms[0][0]
            if leaf[0] == "dynamic":
                return leaf[1]
            _, k, q = leaf
            return f"SdfSurface({self._material_call(k, q)}, {self.material_ids[k - 1]})"
        m, index, total = self.fresh("m"), self.fresh("id"), self.fresh("w")
        self.lines.append(f"float {total} = {' + '.join(w for _, w, _ in terms)};")
        rest = "0.0" if inherited else f"max(1.0 - {total}, 0.0)"
        self.lines.append(f"SdfMaterial {m} = sdf_scaled_material(sdf_default_material(), {rest});")
        statics = [(leaf, w) for leaf, w, _ in terms if leaf[0] == "static"]
        # Materials whose values are all folded (a final render's) are calls of literals,
        # which the compiler folds (measured: S2's frame 5% slower through the loop); those
        # that read their values share one call in a loop.
        reads = {k: self._reads_values(k) for (_, k, _), _ in statics}
        read = [x for x in statics if reads[x[0][1]]]
        direct = statics if len(read) <= 1 else [x for x in statics if x not in read]
        for (_, k, q), w in direct:
            add = f"{m} = sdf_add_material({m}, {self._material_call(k, q)}, {w});"
            plain = not reads[k] and self.material_nodes[k].params.get("pattern") == 0
            # (a plain folded Material is constants: adding it costs less than a branch)
            self.lines.append(add if plain else f"if ({w} > 0.0) {{ {add} }}")
        if len(read) > 1:
            self._material_loop(m, read)
        for leaf, w, _ in terms:
            if leaf[0] == "dynamic":
                self.lines.append(
                    f"if ({w} > 0.0) {{ {m} = sdf_add_material({m}, {leaf[1]}.material, {w}); }}"
                )
        if inherited:
            self.lines.append(f"{inherited} = max(1.0 - {total}, 0.0);")
            self.lines.append(f"{m} = sdf_scaled_material({m}, 1.0 / max({total}, 1e-30));")
        chosen = str(self.fallback)
        for leaf, _, o in reversed(terms):
            own = f"{leaf[1]}.id" if leaf[0] == "dynamic" else self.material_ids[leaf[1] - 1]
            chosen = f"({o} ? {own} : {chosen})"
        self.lines.append(f"int {index} = {chosen};")
        return f"SdfSurface({m}, {index})"

    def _material_loop(self, m: str, statics: list) -> None:
        """The static leaves' Materials through one call in a loop, which reads each one's
        values from its row at run time. Why select chains, not arrays indexed by the loop:
        on llvmpipe such arrays took the demo's compile and first draw from 1.2 to 8.4 s."""
        i, row, point, weight = (self.fresh(x) for x in ("i", "row", "q", "w"))
        nodes = [self.material_nodes[k] for (_, k, _), _ in statics]

        def pick(values: list[str]) -> str:
            if all(v == values[0] for v in values):
                return values[0]
            chosen = values[-1]
            for j in range(len(values) - 2, -1, -1):
                chosen = f"{i} == {j} ? {values[j]} : ({chosen})"
            return chosen

        op = nodes[0].definition
        args = []
        for j, arg in enumerate(op.arguments()):
            menu = [_menu_literal(node, arg) for node in nodes]
            if menu[0] is None:
                args.append(_read(arg, f"{self.material_read}({row} + {j})"))
            else:  # the leaves' own choices: literals
                args.append(pick([_read(arg, "", v) for v in menu]))
        call = f"{op.glsl_name}(p, {point}, {', '.join(args)})"
        self.lines += [
            f"for (int {i} = 0; {i} < {len(statics)}; {i}++) {{",
            f"    float {weight} = {pick([w for _, w in statics])};",
            f"    if ({weight} > 0.0) {{",
            f"        int {row} = {pick([self.material_rows[k - 1] for (_, k, _), _ in statics])};",
            f"        vec3 {point} = {pick([q for (_, _, q), _ in statics])};",
            f"        {m} = sdf_add_material({m}, {call}, {weight});",
            "    }",
            "}",
        ]

    def _emit(self, n: ir.Node, op: Op, p: str, material: tuple):
        d = self.fresh("d")
        if op.kind is Kind.PRIMITIVE:
            self.lines.append(f"float {d} = {self._call(op.glsl_name, p, node=n)};")
            return d, material
        if op.kind is Kind.DOMAIN:
            if op.copies > 1:
                child, surface = yield from self._emit_copies(n, op, p, material)
            else:
                q = self.fresh("p")
                self.lines.append(f"vec3 {q} = {self._call(op.glsl_name, p, node=n)};")
                child, surface = yield (n.inputs[0], q, material)
            if op.post_glsl_name:
                self.lines.append(f"float {d} = {self._call(op.post_glsl_name, child, node=n)};")
                return d, surface
            return child, surface
        if op.kind is Kind.MATERIAL:
            return (yield (n.inputs[0], p, ("static", self.material_index[id(n)], p)))
        # Kind.COMBINE
        if self.plan is not None and id(n) in self.plan.members:  # a Join, Instance on Points
            return (yield from self._emit_join(n, op, p, material))
        children = []
        for c in n.inputs:
            children.append((yield (c, p, material)))
        dists = [c[0] for c in children]
        point = (p,) if op.point_arg else ()
        self.lines.append(f"float {d} = {self._call(op.glsl_name, *dists, *point, node=n)};")
        if not self.with_material or len(children) == 1 or children[0][1] == children[1][1]:
            return d, children[0][1]
        weight = self._call(op.glsl_name + "Weight", *dists, node=n)
        return d, self._mix(children[0][1], children[1][1], weight)

    def _emit_join(self, n: ir.Node, op: Op, p: str, material: tuple):
        """The two nearest of the Join's members (ops/combine/join.py): inline inputs one by
        one, groups through their grid search (they return their own two nearest). With
        materials, which member (and instance) they are, and only theirs are evaluated."""
        members = self.plan.members[id(n)]
        smooth = n.params["mode"] == 1  # the Join's and Instance on Points' menu
        m = self.fresh("m")
        self.lines.append(f"vec2 {m} = vec2(1e30);")
        first, second = self.fresh("a"), self.fresh("b")
        if self.with_material:
            self.lines.append(f"ivec2 {first} = ivec2(-1);")
            self.lines.append(f"ivec2 {second} = ivec2(-1);")
        surfaces: dict[int, tuple] = {}
        for j, member in enumerate(members):
            if isinstance(member, joins.Group):
                w, g = self.fresh("w"), self.fresh("g")
                self.lines.append(f"ivec2 {w};")
                self.lines.append(f"vec2 {g} = sdf_group{member.index}({p}, {w});")
                pushes = [(f"{g}.x", f"ivec2({j}, {w}.x)")]
                if smooth:
                    pushes.append((f"{g}.y", f"ivec2({j}, {w}.y)"))
            else:
                dj, surfaces[j] = yield (member, p, material)
                pushes = [(dj, f"ivec2({j}, 0)")]
            for value, who in pushes:
                if self.with_material:
                    keep = f" else if ({value} < {m}.y) {{ {second} = {who}; }}" if smooth else ""
                    self.lines.append(
                        f"if ({value} < {m}.x) {{ {second} = {first}; {first} = {who}; }}{keep}"
                    )
                self.lines.append(f"{m} = opJoinPush({m}, {value});")
        d = self.fresh("d")
        self.lines.append(f"float {d} = {self._call(op.glsl_name, m, node=n)};")
        if not self.with_material:
            return d, material
        one = set(surfaces.values())
        if len(one) == 1 and len(surfaces) == len(members):
            return d, one.pop()  # every member has the same surface: nothing to choose
        # The picks (the nearest, and for a blend the second) and their shares of the weight.
        whos = [first, second] if smooth else [first]
        if smooth:
            t = self._value("float", self._call(op.glsl_name + "Weight", m, node=n))
            high = self._value("bool", f"{t} > 0.5")
            shares, dominant = [self._value("float", f"1.0 - {t}"), t], [f"!{high}", high]
        else:
            shares, dominant = ["1.0"], ["true"]

        def share_of(conditions: list[str]) -> tuple[str, str]:
            """The weight and dominance of what the picks meeting `conditions` chose."""
            pairs = list(zip(conditions, shares, dominant, strict=True))
            w = " + ".join(f"({c} ? {x} : 0.0)" for c, x, _ in pairs)
            o = " || ".join(f"({c} && {x})" if x != "true" else c for c, _, x in pairs)
            return self._value("float", w), self._value("bool", o)

        parts = []
        for j, surface in surfaces.items():  # inline members
            parts.append(
                self._scaled(self._terms(surface), *share_of([f"{w}.x == {j}" for w in whos]))
            )
        groups = [(j, g) for j, g in enumerate(members) if isinstance(g, joins.Group)]
        fallen = [f"{w}.x < 0" for w in whos]  # picks of nothing: the context's surface
        if groups:
            # Each pick of a group's instance: its surface, evaluated once in a loop over the
            # picks (its body is inlined once), the context's where the instance has none.
            q, who, g, own = self.fresh("q"), self.fresh("who"), self.fresh("s"), self.fresh("o")
            share, context, tint = self.fresh("w"), self.fresh("s"), self.fresh("c")
            default = self.materialize(DEFAULT_SURFACE)
            # (element by element: Metal takes no array constructors, glsl/prelude.glsl)
            self.lines.append(f"SdfSurface {g}[2];")
            self.lines.append(f"{g}[0] = {default};")
            self.lines.append(f"{g}[1] = {default};")
            self.lines.append(f"bool {own}[2];")
            self.lines.append(f"{own}[0] = false;")
            self.lines.append(f"{own}[1] = false;")
            body = [
                f"ivec2 {who} = {q} == 0 ? {first} : {second};",
                f"float {share} = 0.0;  // the context's share",
            ]
            tinted = any(joins.colored(member) for _, member in groups)
            if tinted:  # the points' colours tint the context's share too
                body.append(f"vec3 {tint} = vec3(1.0);")
            branch = "if"
            for j, member in groups:
                h = self.group_slot[member.index]  # values row: h0.w, stride: h3.x
                body.append(f"{branch} ({who}.x == {j} && {who}.y >= 0) {{")
                body.append(f"    int row = int(SDF_P({h}).w) + {who}.y * int(SDF_P({h + 3}).x);")
                body.append(
                    f"    {g}[{q}] = sdf_group{member.index}_surface(p, {p}, row, {share});"
                )
                body.append(f"    {own}[{q}] = true;")
                if joins.colored(member):
                    at = joins.template_layout(member)[1]
                    colour = f"sdf_group{member.index}_value(row + {at}).xyz"
                    body.append(f"    {tint} = {colour};")
                body.append("}")
                branch = "else if"
            # why after the picks' branches: the context's Material is then inlined once,
            # not once per group
            body.append(f"if ({share} > 0.0) {{")
            body.append(f"    SdfSurface {context} = {self.materialize(material)};")
            body.append(f"    {g}[{q}].material = sdf_add_material(sdf_scaled_material(")
            body.append(f"        {g}[{q}].material, 1.0 - {share}), {context}.material, {share});")
            body.append(f"    {g}[{q}].id = {g}[{q}].id < 0 ? {context}.id : {g}[{q}].id;")
            body.append("}")
            if tinted:
                body.append(f"{g}[{q}].material.base_color *= {tint};")
            self.lines.append(f"for (int {q} = 0; {q} < {len(whos)}; {q}++) {{")
            self.lines.extend("    " + line for line in body)
            self.lines.append("}")
            for i, pick in enumerate(whos):
                w = self._value("float", f"{own}[{i}] ? {shares[i]} : 0.0")
                o = self._value("bool", f"{own}[{i}] && {dominant[i]}")
                parts.append([(("dynamic", f"{g}[{i}]"), w, o)])
                in_group = " || ".join(f"{pick}.x == {j}" for j, _ in groups)
                fallen[i] += f" || (({in_group}) && !{own}[{i}])"  # no instance there
        if self._terms(material):
            parts.append(self._scaled(self._terms(material), *share_of(fallen)))
        return d, ("mix", self._sum(*parts))

    def _emit_copies(self, n: ir.Node, op: Op, p: str, material: tuple):
        """The union of `op.copies` evaluations of the child, in a loop over the copy index.
        Values computed inside the loop body are scoped to it, so the memo is restored after,
        and a surface that depends on the loop is copied out where the copy is nearer."""
        d, s, copy, q = self.fresh("d"), self.fresh("s"), self.fresh("copy"), self.fresh("p")

        def body():
            self.lines.append(f"vec3 {q} = {self._call(op.glsl_name, p, copy, node=n)};")
            child, surface = yield (n.inputs[0], q, material)
            inner = surface != material and self.with_material
            if inner:  # the nearest copy's surface, evaluated where it is nearer
                outer, self.lines = self.lines, []
                value = self.materialize(surface)
                lines, self.lines = self.lines, outer
                self.lines.append(f"if ({child} < {d}) {{")
                self.lines += [
                    "    " + line for line in lines + [f"{d} = {child};", f"{s} = {value};"]
                ]
                self.lines.append("}")
            else:
                self.lines.append(f"{d} = min({d}, {child});")
            return inner

        inner, lines = yield from self._scoped(body())
        self.lines.append(f"float {d} = 1e30;")
        if inner:
            self.lines.append(f"SdfSurface {s} = {self.materialize(material)};")
        count = str(op.copies)
        if op.copies_arg:  # the copies this node needs, at most op.copies
            names = [a.name for a in op.arguments()]
            count = f"min({self.argument_text[id(n)][names.index(op.copies_arg)]}, {op.copies})"
        self.lines.append(f"for (int {copy} = 0; {copy} < {count}; {copy}++) {{")
        self.lines.extend("    " + line for line in lines)
        self.lines.append("}")
        return d, (("dynamic", s) if inner else material)


def _function(
    signature: str,
    e: _Emitter,
    root: ir.Node,
    material: tuple,
    point: str = "p",
    inherited: str | None = None,
) -> str:
    d, surface = e.emit(root, point, material)
    value = e.materialize(surface, inherited) if e.with_material else d
    body = "\n".join("    " + line for line in e.lines)
    return f"{signature} {{\n{body}\n    return {value};\n}}\n"


def _scene_args(root: ir.Node, literal: dict[int, np.ndarray]) -> dict[int, list[str]]:
    """The GPU arguments of the nodes with block slots, as GLSL (literals where folded)."""
    return {
        id(n): [_read(a, f"SDF_P({slot})", literal.get(slot)) for a, slot in slots]
        for n, slots in slot_layout(root)
    }


def _group_functions(
    group: joins.Group,
    headers: dict[int, int],
    scene_args: dict,
    scene_materials: list[ir.Node],
    scene_rows: list[str],
    plan: joins.Plan,
) -> str:
    """A group's body at the instance whose values start at `row`: `float sdf_group<i>_at(vec3
    p, int row)` and `SdfSurface sdf_group<i>_surface(vec3 p, vec3 q, int row, out float
    inherited)` (the share of the surface that is the caller's context's); and the grid
    search `vec2 sdf_group<i>(vec3 p, out ivec2 who)`: the two nearest candidates' distances
    (the fallback c R where there are fewer, joins.py) and their instance indices (-1: none)."""
    g, header = group.index, headers[group.index]
    layout, material_row, _ = joins.template_layout(group)
    value = f"sdf_group{g}_value"
    args = {
        id(n): [_read(a, f"{value}(row + {off})", _menu_literal(n, a)) for a, off in slots]
        for n, slots in layout
    }
    if group.points is None:  # the instances' Material nodes: their indices are values
        materials = [n for n, _ in layout if n.definition.kind is Kind.MATERIAL]
        ids = [
            f"int(sdf_data(row + {material_row + i // 4}).{'xyzw'[i % 4]})"
            for i in range(len(materials))
        ]
        first = {id(n): slots[0][1] for n, slots in layout if slots}
        rows, read = [f"row + {first[id(n)]}" for n in materials], value
        # Joins inside the instances have inline members only (joins._plan): no box tests
        # (the instances' values are rows, not block slots)
        nested = (plan, None, None)
    else:  # one input at every point: it reads its own slots, its materials are the scene's,
        # and Joins in it are the scene's (no box tests: their units differ per point)
        args = {**scene_args, **args}
        materials = scene_materials
        ids = [str(i + 1) for i in range(len(materials))]
        rows, read = scene_rows, "SDF_PV"
        nested = (plan, None, headers)
    distance = _function(
        f"float sdf_group{g}_at(vec3 p, int row)",
        _Emitter(False, args, materials, ids, *nested),
        group.template,
        INHERITED_SURFACE,
    )
    # p: the world point (a Material's world-space pattern reads it), q: the Join's point
    surface = _function(
        f"SdfSurface sdf_group{g}_surface(vec3 p, vec3 q, int row, out float inherited)",
        _Emitter(True, args, materials, ids, *nested, rows, read, fallback=-1),
        group.template,
        INHERITED_SURFACE,
        point="q",
        inherited="inherited",
    )
    cut = "m.y" if group.smooth else "m.x"
    keep = "else if (d < m.y) { who.y = i; m.y = d; }" if cut == "m.y" else ""
    h = [f"SDF_P({header + i})" for i in range(joins.HEAD_SLOTS)]
    test = """
        vec4 ball = sdf_data(row);
        if (h1.w * (length(p - ball.xyz) - ball.w) >= max(CUT, 0.0)) {
            continue;  // its bound is no nearer than what it would have to beat
        }""".replace("CUT", cut)
    search = f"""vec2 sdf_group{g}(vec3 p, out ivec2 who) {{
    vec4 h0 = {h[0]}, h1 = {h[1]}, h2 = {h[2]}, h3 = {h[3]};
    // the first level exact beyond the caller's slack, in the Join's units, or the coarsest
    // grid; all instances for plain tracing (joins.level_of)
    int levels = int(h0.y);
    float need = (sdf_slack + h3.y) / max(h3.z, 1e-30) / h0.z;
    int level = levels - 1;
    if (sdf_slack < {joins.EVERYTHING:g}) {{
        level = min(max(int(ceil(log2(max(need, 1.0)))), 0), max(levels - 2, 0));
    }}
    int at = {header + joins.HEAD_SLOTS} + {joins.LEVEL_ROWS} * level;
    vec4 l0 = SDF_P(at), l1 = SDF_P(at + 1), l2 = SDF_P(at + 2), l3 = SDF_P(at + 3);
    vec3 q = max(h1.xyz - p, p - h2.xyz);
    vec2 m = vec2(h1.w * max(length(max(q, 0.0)), l0.w));
    vec3 cell = floor((p - l0.xyz) / l1.xyz);
    int always = int(h2.w);
    int count = always;
    int start = 0;
    if (all(greaterThanEqual(cell, vec3(0.0))) && all(lessThan(cell, l2.xyz))) {{
        vec4 e = sdf_data(int(l3.x) + int(cell.x + l2.x * (cell.y + l2.y * cell.z)));
        start = int(e.x) - always;
        count += int(e.y);
    }}
    who = ivec2(-1);
    int lists = int(l3.y), values = int(h0.w), stride = int(h3.x);
    vec4 listed = vec4(0.0);  // LIST_WIDTH indices a row: one fetch for four candidates
    for (int j = 0; j < count; j++) {{
        int e = j < always ? j : start + j;
        if (j == 0 || j == always || (e & 3) == 0) {{
            listed = sdf_data(lists + (e >> 2));
        }}
        int i = int(listed[e & 3]);
        int row = values + i * stride;{test if joins.culled(group) else ""}
        float d = sdf_group{g}_at(p, row);
        if (d < m.x) {{ who = ivec2(i, who.x); m = vec2(d, m.x); }} {keep}
    }}
    return m;
}}
"""
    # (the material indices and balls are read unmixed: the same at both times)
    reader = f"vec4 {value}(int i) {{\n    return SDF_DM(i, SDF_P({header}).x);\n}}\n"
    return reader + distance + "\n" + surface + "\n" + search


def generate(
    root: ir.Node,
    constants: dict[int, np.ndarray] | None = None,
    probe: bool = False,
    path_tracing: bool = False,
    motion: bool = False,
    coverage: bool = False,
    uniform_slots: int = PORTABLE_UNIFORM_SLOTS,
) -> Program:
    """`constants`: op slots to write as literals (constant_slots()); None reads every value
    from the parameter block, so that a value edit needs no compile (the viewport). `probe`:
    the debug program that draws field slices (glsl/probe.glsl) instead of a picture; a
    program of its own, since the compiler inlines the field once more for it (measured: 0.7 s
    of the demo's 2.4 s compile on llvmpipe). `path_tracing`: the Path Tracing integrator's
    program; also one of its own, since its sampling code made every compile of the Direct
    one 0.3 s slower on llvmpipe (measured: a sphere's first draw 0.23 -> 0.53 s). `motion`:
    motion blur, which reads every value mixed between two blocks at the sample's time.
    `coverage`: coverage tracing of camera rays (Direct; glsl/main.glsl, sdf_coverage), a
    program of its own since it inlines the field once more. `uniform_slots`: the most the
    device's uniform block holds (at most MAX_UNIFORM_SLOTS); a larger block is read from the
    data texture."""
    flat, plan = prepared(root)
    used: dict[str, Op] = {}
    for n in [*ir.walk(flat), *(g.template for g in plan.groups)]:
        used.setdefault(n.op, n.definition)
    functions = "\n".join(used[k].glsl.strip() + "\n" for k in sorted(used))
    # The boxes follow the ops' slots and the groups' headers, in bounds.tested() order, the
    # root's last (bounds.pack). The material pass tests them too: at a surface point the
    # other bodies are far.
    literal = {**menu_constants(root), **(constants or {})}
    first = op_slot_count(root)
    headers = {g.index: first + joins.GROUP_SLOTS * g.index for g in plan.groups}
    first += joins.GROUP_SLOTS * len(plan.groups)
    tested = bounds.tested(flat, plan.inside)
    bound_slot = {id(n): first + bounds.SLOTS * i for i, n in enumerate(tested)}
    scene_box = first + bounds.SLOTS * len(tested)
    n_block = scene_box + bounds.SLOTS
    scene_args = _scene_args(root, literal)
    materials = ir.materials(flat)
    first_slot = {id(n): slots[0][1] for n, slots in slot_layout(root) if slots}
    # (a Material inside a Join's group has its values in the instances' rows instead)
    rows = [str(first_slot.get(id(n), -1)) for n in materials]

    def emitter(with_material: bool) -> _Emitter:
        ids = [str(i + 1) for i in range(len(materials))]
        return _Emitter(with_material, scene_args, materials, ids, plan, bound_slot, headers, rows)

    scene = (
        ("#define SDF_PROBE\n" if probe else "")
        + ("#define SDF_PATH_TRACING\n" if path_tracing else "")
        + ("#define SDF_COVERAGE\n" if coverage and not path_tracing else "")
        + f"#define SDF_SCENE_BOX {scene_box}\n"
        + "".join(  # in walk order: a group in another one's input comes first
            _group_functions(g, headers, scene_args, materials, rows, plan) + "\n"
            for g in plan.groups
        )
        + _function("float sdf_map(vec3 p)", emitter(False), flat, DEFAULT_SURFACE)
        + "\n"
        + _function("SdfSurface sdf_surface(vec3 p)", emitter(True), flat, DEFAULT_SURFACE)
    )
    key = ir.topology_key(flat) + ("-probe" if probe else "") + ("-path" if path_tracing else "")
    key += "-motion" if motion else ""
    key += "-coverage" if coverage and not path_tracing else ""
    if constants:
        folded = b"".join(np.int32(i).tobytes() + v.tobytes() for i, v in sorted(constants.items()))
        key += "-" + hashlib.sha1(folded).hexdigest()[:12]
    in_data = n_block > min(uniform_slots, MAX_UNIFORM_SLOTS)
    return Program(key, functions, scene, n_block, in_data, motion)
