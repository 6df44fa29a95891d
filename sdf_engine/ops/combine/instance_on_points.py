"""Instance on Points: the input shape placed at every point of a Blender object (a mesh's
vertices, a point cloud, a Geometry Nodes instancer's instances, a particle system), with
each point's rotation and scale, joined by union or smooth union as the Join node joins its
inputs (its reduction and its GLSL). The points are values: when they move, or their number
changes, only data rows are packed again (joins.py), the program stays. With Point Color the
points' colour attribute multiplies the instances' base colour.

Each instance is the input at the inverse-mapped point, its distance times the map's smallest
singular value: a bound that stays 1-Lipschitz whatever the map (as the Transform node's)."""

import numpy as np

from ...bounds import box
from ...points import ORIGIN, boxes
from ...registry import FLOAT, INT, POINTS, GpuArg, Kind, Param, op
from ._join import GLSL, MODES, reduce, weight

COLORS = (
    ('NONE', "No Color", "The instances keep their materials' colours"),
    ('POINTS', "Point Color", "The points' colour attribute multiplies the base colour"),
)


def _bound(q, children, ctx):
    points, child = q["points"], children[0]
    if len(points) == 0:  # nothing placed: no body anywhere, any box is a bound
        return box((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    lo, hi, rate = boxes(points, child.lo, child.hi, child.rate)
    # scale: the least distance per unit of the input's, so that what a caller needs exact
    # converts to the input's units conservatively (bounds.to_root; the Join's grids inside)
    placed = box(lo.min(axis=0), hi.max(axis=0), float(rate.min()))
    placed = placed.with_(scale=float(points.singular[:, -1].min()))
    return placed.lowered(q["k"] / 4.0, reach=q["k"]) if q["mode"] == 1 else placed


@op(
    id="instance_on_points",
    kind=Kind.COMBINE,
    label="Instance on Points",
    category="Combine",
    bound=_bound,
    icon='PARTICLES',
    description="The shape at every point of an object: its vertices, points, instances or "
    "particles",
    inputs=("instance",),
    params=[
        Param("points", POINTS, ORIGIN, label="Object", description="Where the instances go"),
        Param("mode", INT, 0, min=0, max=len(MODES) - 1, items=MODES),
        Param("k", FLOAT, 0.25, min=0.0, subtype='DISTANCE', label="Blend Radius"),
        # a menu, so topology: without colour the program leaves the multiply out
        Param("color", INT, 0, min=0, max=len(COLORS) - 1, items=COLORS),
    ],
    # the points are data rows (joins.py): only the reduction's values are arguments
    gpu_args=(GpuArg("mode", "int"), GpuArg("k", "float")),
    weight_fn=weight,
    glsl_name="opJoin",
    glsl=GLSL,
)
def op_instance_on_points(distances, mode, k):
    """(N points, P) distances of the instances -> (P,): the Join's reduction."""
    if len(distances) == 0:
        return np.full(np.shape(distances)[1:], 1e30)
    return reduce(distances, mode, k)
