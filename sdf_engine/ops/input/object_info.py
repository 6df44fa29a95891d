"""Object Info: a Blender object's evaluated world matrix and location, so an Empty (or any
object) moves, rotates, scales and animates a body through Object Transform."""

from ...registry import MATRIX, OBJECT, VEC3, Kind, Param, op


@op(
    id="object_info",
    kind=Kind.INPUT,
    label="Object Info",
    category="Input",
    icon='OBJECT_DATA',
    params=[Param("object", OBJECT, None)],
    outputs=(("matrix", MATRIX), ("location", VEC3)),
)
def input_object_info(params, scene):
    obj = params["object"]
    if obj is None:
        raise ValueError("no object is chosen")
    matrix = scene.object_matrix(obj)
    return {"matrix": matrix, "location": (matrix[3], matrix[7], matrix[11])}
