"""Mesh Object: a Blender mesh object (evaluated, with its modifiers) as a Shape that works in
every boolean and blend. Its signed distance grid is built by OpenVDB in the mesh's own space
(grids.py, from the node's Resolution) and read from the data texture; the object's matrix
places it as Object Transform places a child (the inverse rows, times the smallest scale),
so moving the object changes block slots only: no rebuild, no compile. Exact within the
grid's narrow band (up to trilinear interpolation), a bound outside it."""

from ...bounds import box, inverse_mapped
from ...grids import DEFAULT, GLSL, sample
from ...registry import GRID, INT, GpuArg, Param, op
from ..domain import object_transform, transform


def _placement(placed, ctx):
    """Object Transform's inverse rows and smallest scale for the object's matrix."""
    return object_transform._pack({"matrix": placed.matrix}, ctx)


def _pack(params, ctx):
    placed = params["mesh"]
    return {**_placement(placed, ctx), "data": (0.0, 0.0, 0.0, 0.0)}


def _bound(q, children, ctx):
    grid = q["mesh"].grid
    placement = _placement(q["mesh"], ctx)
    return inverse_mapped(box(tuple(grid.lo), tuple(grid.hi)), **placement)


@op(
    id="mesh_object",
    label="Mesh Object",
    category="Primitives",
    icon='MESH_MONKEY',
    description="A mesh object as a shape: its distance grid, built by OpenVDB",
    params=[
        Param("mesh", GRID, DEFAULT, label="Object", description="The mesh object to use"),
        Param(
            "resolution",
            INT,
            128,
            min=8,
            max=512,
            description="Voxels of the distance grid along the mesh's longest side",
        ),
    ],
    pack=_pack,
    data=lambda params: params["mesh"].grid.rows(),
    gpu_args=(
        GpuArg("r0", "vec4"),
        GpuArg("r1", "vec4"),
        GpuArg("r2", "vec4"),
        GpuArg("s", "float"),
        GpuArg("data", "vec4"),
    ),
    bound=_bound,
    cost=4.0,  # eight texel fetches
    glsl_name="sdMeshObject",
    glsl=GLSL
    + """
float sdMeshObject(vec3 p, vec4 r0, vec4 r1, vec4 r2, float s, vec4 data) {
    vec3 q = vec3(dot(r0.xyz, p) + r0.w, dot(r1.xyz, p) + r1.w, dot(r2.xyz, p) + r2.w);
    return sdMeshGrid(q, int(data.x)) * s;
}""",
)
def sd_mesh_object(p, r0, r1, r2, s, data):
    """`data`: the grid's rows (Op.data), which the GPU reads from the data texture."""
    return sample(data, transform.op_transform(p, r0, r1, r2, s)) * s
