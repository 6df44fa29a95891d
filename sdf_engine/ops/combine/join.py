"""Join: any number of bodies in one node, as Geometry Nodes' Join Geometry, by union or by
smooth union. Where many inputs share a topology the tracer loops over their values and asks a
grid which of them can matter at a point (joins.py), so a thousand bodies cost about one.

Union is min over the inputs (exact outside them). Smooth Union blends the nearest body with
the second nearest: with m1 <= m2 the two smallest distances, m1 - k/4 h^2 where
h = max(k - (m2 - m1), 0) / k (Quilez's quadratic smooth minimum of the two). For two inputs
that is exactly the Smooth Union node. It does not depend on the order of the links, bodies
farther than m1 + k have no effect (so a grid may leave them out and the field stays exactly
the same), it lies at most k/4 below the union, and its gradient (1 - h/2) grad m1 +
h/2 grad m2 is a convex combination: the field stays 1-Lipschitz, however many bodies meet."""

from ...bounds import hull
from ...registry import FLOAT, INT, Kind, Param, op
from ._join import GLSL, MODES, reduce, weight


def _bound(q, children, ctx):
    box = hull(children)
    return box.lowered(q["k"] / 4.0, reach=q["k"]) if q["mode"] == 1 else box


@op(
    id="join",
    kind=Kind.COMBINE,
    label="Join",
    category="Combine",
    bound=_bound,
    icon='NODE_COMPOSITING',
    description="Any number of bodies in one node, by union or by smooth union",
    inputs=("shapes",),
    variadic=True,
    params=[
        Param("mode", INT, 0, min=0, max=len(MODES) - 1, items=MODES),
        Param("k", FLOAT, 0.25, min=0.0, subtype='DISTANCE', label="Blend Radius"),
    ],
    weight_fn=weight,
    glsl_name="opJoin",
    glsl=GLSL,
)
def op_join(distances, mode, k):
    """(K, N) distances of the K inputs -> (N,)."""
    return reduce(distances, mode, k)
