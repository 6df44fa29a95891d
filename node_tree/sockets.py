"""Sockets: the Shape socket that carries a distance field, and the mapping from op params to
Blender's built-in value sockets (which bring units and colour pickers with them)."""

import bpy

from ..sdf_engine.registry import BOOL, COLOR, FLOAT, INT, VEC3, Param

SHAPE_COLOR = (0.33, 0.78, 0.64, 1.0)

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
            INT: "NodeSocketInt", BOOL: "NodeSocketBool"}
# fmt: on


def value_socket_idname(param: Param) -> str:
    return _VALUE_SOCKETS.get((param.type, param.subtype), _BY_TYPE[param.type])


def default_for_socket(param: Param):
    if param.type is COLOR:
        return (*param.default, 1.0)
    return param.default


class SDFSocketShape(bpy.types.NodeSocket):
    """A signed distance field"""

    bl_idname = "SDFSocketShape"
    bl_label = "Shape"

    def draw(self, context, layout, node, text):
        layout.label(text=text)

    def draw_color(self, context, node):
        return SHAPE_COLOR

    @classmethod
    def draw_color_simple(cls):
        return SHAPE_COLOR


def register() -> None:
    bpy.utils.register_class(SDFSocketShape)


def unregister() -> None:
    bpy.utils.unregister_class(SDFSocketShape)
