"""Codegen's first step: where every value lives. The prepared tree (unions flattened into
Joins and their groups, joins.py), the parameter block's slots in walk order (the ops'
arguments, the groups' headers, then the bounding boxes of bounds.pack), the menu slots every
program folds, and the block's size limits. Both later steps read it: packing.py fills the
slots, the emitter (program.py) reads them. Imports bounds, ir, joins and registry; nothing
else of codegen."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from .. import bounds, ir, joins
from ..registry import GpuArg

# why 4096: 64 KiB of vec4s, the uniform block size llvmpipe and desktop GPUs give; a larger
# block is read from the data texture instead (SDF_PARAMS_IN_DATA), so no tree fails to link
# (packing.py and program.py read it as layout.MAX_UNIFORM_SLOTS: a test patches it here)
MAX_UNIFORM_SLOTS = 4096
# The block every device takes: OpenGL 4.3 and Vulkan guarantee 16 KiB (MAX_UNIFORM_BLOCK_SIZE,
# maxUniformBufferRange). A device known to take more says so (gpu_runtime.device_limits), and
# the caller passes its slots to generate() and pack_motion(): on llvmpipe, a block of 1,184
# slots read from the texture instead of a 64 KiB block drew 4x slower (2.7 s -> 10.9 s).
PORTABLE_UNIFORM_SLOTS = 1024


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
        for arg in n.arguments():
            args.append((arg, slot))
            slot += 1
        yield n, args


def op_slot_count(root: ir.Node) -> int:
    return sum(len(args) for _, args in slot_layout(root))


def group_slot(root: ir.Node, group: joins.Group) -> int:
    """The first of a group's header slots: after the ops' slots."""
    return op_slot_count(root) + joins.GROUP_SLOTS * group.index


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
