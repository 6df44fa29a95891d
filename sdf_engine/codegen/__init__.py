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

The pipeline, each module importing only those above it (tests/core/test_import_graph.py):

    layout.py    the prepared tree (Joins and their groups) and the block's slots: where
                 every value lives, the same for the values and for the source
      packing.py   per frame: the values into those slots and the data texture's rows
                   (pack_params, pack_motion), and which op slots may fold (constant_slots)
      emitter.py   per topology: GLSL for one function over a tree (_Emitter)
      groups.py    the functions of each group of a Join, built with the emitter
      program.py   generate(): the op functions, the groups', sdf_map and sdf_surface

This package re-exports the public names. A constant lives in the module that reads it
(MAX_UNIFORM_SLOTS in layout.py, read there as layout.MAX_UNIFORM_SLOTS by packing and
program): patch it there, not here, to change what the code reads."""

from ..registry import FrameContext
from .layout import (
    MAX_UNIFORM_SLOTS,
    PORTABLE_UNIFORM_SLOTS,
    block_size,
    box_rows,
    group_slot,
    menu_constants,
    op_slot_count,
    prepared,
    slot_layout,
)
from .packing import (
    DATA_WIDTH,
    MAX_DATA_ROWS,
    MotionError,
    constant_slots,
    data_texture,
    op_data,
    pack_motion,
    pack_params,
)
from .program import Program, generate

__all__ = [
    "DATA_WIDTH",
    "FrameContext",
    "MAX_DATA_ROWS",
    "MAX_UNIFORM_SLOTS",
    "PORTABLE_UNIFORM_SLOTS",
    "MotionError",
    "Program",
    "block_size",
    "box_rows",
    "constant_slots",
    "data_texture",
    "generate",
    "group_slot",
    "menu_constants",
    "op_data",
    "op_slot_count",
    "pack_motion",
    "pack_params",
    "prepared",
    "slot_layout",
]
