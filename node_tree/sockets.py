"""Sockets: Shape (a distance field) and Matrix (an object's transform), with the interface
classes that let node groups expose them, and the mapping from op params to Blender's built-in
value sockets (which bring units and colour pickers with them)."""

import bpy

from ..sdf_engine.registry import BOOL, COLOR, FLOAT, INT, MATRIX, VEC3, Param, ParamType

SHAPE_COLOR = (0.33, 0.78, 0.64, 1.0)
MATRIX_COLOR = (0.78, 0.47, 0.67, 1.0)

# fmt: off
_VALUE_SOCKETS = {
    (FLOAT, 'DISTANCE'): "NodeSocketFloatDistance",
    (FLOAT, 'ANGLE'): "NodeSocketFloatAngle",
    (FLOAT, 'FACTOR'): "NodeSocketFloatFactor",
    (VEC3, 'TRANSLATION'): "NodeSocketVectorTranslation",
    (VEC3, 'EULER'): "NodeSocketVectorEuler",
    (VEC3, 'XYZ'): "NodeSocketVectorXYZ",
}
_BY_TYPE = {FLOAT: "NodeSocketFloat", VEC3: "NodeSocketVector", COLOR: "NodeSocketColor",
            INT: "NodeSocketInt", BOOL: "NodeSocketBool", MATRIX: "SDFSocketMatrix"}
# fmt: on


def socket_idname(type_: ParamType, subtype: str = 'NONE') -> str:
    return _VALUE_SOCKETS.get((type_, subtype), _BY_TYPE[type_])


def value_socket_idname(param: Param) -> str:
    return socket_idname(param.type, param.subtype)


def default_for_socket(param: Param):
    if param.type is COLOR:
        return (*param.default, 1.0)
    return param.default


def _socket_class(idname: str, label: str, color, doc: str) -> type:
    def draw(self, context, layout, node, text):
        layout.label(text=text)

    return type(
        idname,
        (bpy.types.NodeSocket,),
        {
            "__doc__": doc,
            "bl_idname": idname,
            "bl_label": label,
            "draw": draw,
            "draw_color": lambda self, context, node: color,
            "draw_color_simple": classmethod(lambda cls: color),
        },
    )


def _interface_class(socket: type) -> type:
    """What a node group's interface needs to offer a socket of this type."""
    color = socket.draw_color_simple()
    return type(
        socket.bl_idname + "Interface",
        (bpy.types.NodeTreeInterfaceSocket,),
        {
            "bl_socket_idname": socket.bl_idname,
            "draw": lambda self, context, layout: None,
            "draw_color": lambda self, context: color,
        },
    )


SDFSocketShape = _socket_class("SDFSocketShape", "Shape", SHAPE_COLOR, "A signed distance field")
SDFSocketMatrix = _socket_class("SDFSocketMatrix", "Matrix", MATRIX_COLOR, "An object's transform")
CLASSES = (SDFSocketShape, SDFSocketMatrix) + tuple(
    _interface_class(s) for s in (SDFSocketShape, SDFSocketMatrix)
)


def register() -> None:
    for cls in CLASSES:
        bpy.utils.register_class(cls)


def unregister() -> None:
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
