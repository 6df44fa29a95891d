"""Codegen's values: a frame's values in the slots layout.py gives them (pack_params), the
data texture's rows after the block (the ops' own data, a mesh's grid; the groups' grids and
instance rows, joins.pack_group), both blocks of motion blur (pack_motion), and which op slots
hold still across frames (constant_slots, which generate() may fold). Runs every frame, beside
the emission rather than after it: a value edit packs again and compiles nothing. Imports
layout.py and bounds, ir, joins, registry; nothing of the emitter."""

from __future__ import annotations

import contextlib
import gc
import weakref
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from .. import bounds, ir, joins
from ..registry import FrameContext, GpuArg
from . import layout
from .layout import PORTABLE_UNIFORM_SLOTS, block_size, box_rows, prepared, slot_layout

FLOAT32_MAX = float(np.finfo(np.float32).max)
DATA_WIDTH = 1 << 10  # texels per row of the data texture (glsl/prelude.glsl, SDF_DATA_SHIFT)
MAX_DATA_ROWS = 16384  # texture rows every OpenGL 4.3 driver here takes (16 M vec4s)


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
    in_data = size > min(uniform_slots, layout.MAX_UNIFORM_SLOTS)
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
        return _node_rows(n, n.arguments(), ctx)
    own = _ROWS.get(n)
    if own is None:
        key = ir.value_key(n)
        own = _ROWS_BY_VALUE.get(key) if key is not None else None
        if own is None:
            own = _node_rows(n, n.arguments(), ctx)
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
    packed = n.packed(ctx)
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
