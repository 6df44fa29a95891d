"""Mirror: reflects the positive side of the child onto the negative side across the chosen
planes (X mirrors across the YZ plane, and so on), p -> |p| per chosen axis (Quilez, "distance
functions": symmetry). A bound where the child crosses a plane; |.| is 1-Lipschitz, so L = 1."""

import numpy as np

from ...bounds import mirrored
from ...registry import BOOL, Kind, Param, op


@op(
    id="mirror",
    kind=Kind.DOMAIN,
    label="Mirror",
    category="Deform",
    bound=lambda q, ch, ctx: mirrored(ch[0], (q["x"], q["y"], q["z"])),
    icon='MOD_MIRROR',
    description="Copies the positive side of the body onto the negative side of each chosen axis",
    inputs=("shape",),
    params=[
        Param("x", BOOL, True, label="X", description="Mirror across the YZ plane"),
        Param("y", BOOL, False, label="Y", description="Mirror across the XZ plane"),
        Param("z", BOOL, False, label="Z", description="Mirror across the XY plane"),
    ],
    lipschitz=1.0,
    glsl_name="opMirror",
    glsl="""
vec3 opMirror(vec3 p, bool x, bool y, bool z) {
    return vec3(x ? abs(p.x) : p.x, y ? abs(p.y) : p.y, z ? abs(p.z) : p.z);
}""",
)
def op_mirror(p, x, y, z):
    return np.stack(
        [
            np.where(x, np.abs(p[:, 0]), p[:, 0]),
            np.where(y, np.abs(p[:, 1]), p[:, 1]),
            np.where(z, np.abs(p[:, 2]), p[:, 2]),
        ],
        axis=-1,
    )
