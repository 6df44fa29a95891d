"""Vector: three numbers to link into any vector input (locations, sizes, spacings)."""

from ...registry import VEC3, Kind, Param, op


@op(
    id="vector",
    kind=Kind.INPUT,
    label="Vector",
    category="Input",
    icon='ORIENTATION_GLOBAL',
    params=[Param("vector", VEC3, (0.0, 0.0, 0.0), subtype='XYZ')],
    outputs=(("vector", VEC3),),
)
def input_vector(params, scene):
    return {"vector": params["vector"]}
