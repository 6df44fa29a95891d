"""RGB Curves' and Float Curve's curves -> lookup tables in the image pool (sdf_engine/shading/
nodes/curves.py), as Cycles bakes them: Blender's own evaluation of the curve at TABLE points
over the curves' range, so the engine's values are Blender's."""

from __future__ import annotations

import numpy as np

from ..sdf_engine.shading.nodes.curves import TABLE, table_slot


def slot_of(node, rgb: bool) -> float:
    """The pool slot of the node's table (made once a shape of curve)."""
    mapping = node.mapping
    mapping.initialize()  # (Blender's evaluation tables, as a render makes them)
    curves = list(mapping.curves)[: 4 if rgb else 1]
    lo = min(c.points[0].location[0] for c in curves)
    hi = max(c.points[-1].location[0] for c in curves)
    hi = hi if hi > lo else lo + 1.0
    xs = lo + (hi - lo) * np.arange(TABLE) / (TABLE - 1)
    table = np.zeros((1, TABLE + 1, 4), np.float32)
    table[0, 0] = (lo, 1.0 / (hi - lo), float(mapping.extend == 'EXTRAPOLATED'), 0.0)
    for i, x in enumerate(xs):
        if rgb:  # each channel's curve after the combined one, as Blender composes them
            combined = mapping.evaluate(curves[3], float(x))
            table[0, i + 1, :3] = [mapping.evaluate(curves[c], combined) for c in range(3)]
        else:
            table[0, i + 1, 0] = mapping.evaluate(curves[0], float(x))
    return table_slot(table, f"{node.name} curve")
