"""Node classes. One class per op, generated from its registry definition, plus the Output
node. A node stores its op id in `sdf_op` (class level), never anything derived from names."""

import bpy

from ..sdf_engine import registry
from . import sockets
from .tree import TREE_IDNAME

# Error text per (tree name, node name), shown on the node; runtime only, never saved, and
# written from the render thread without touching ID data (which only the main thread may edit).
ERRORS: dict[tuple[str, str], str] = {}


class SDFNodeBase:
    @classmethod
    def poll(cls, tree):
        return tree.bl_idname == TREE_IDNAME

    def draw_buttons(self, context, layout):
        message = ERRORS.get((self.id_data.name, self.name))
        if message:
            layout.label(text=message, icon='ERROR')


def _camel(op_id: str) -> str:
    return "".join(part.capitalize() for part in op_id.split("_"))


def node_idname(op_id: str) -> str:
    return f"SDFNode{_camel(op_id)}"


def _init_from_op(self, context):
    op = registry.get(self.sdf_op)
    for name in op.inputs:
        self.inputs.new(
            sockets.SDFSocketShape.bl_idname, name.replace("_", " ").title(), identifier=name
        )
    for param in op.params:
        socket = self.inputs.new(
            sockets.value_socket_idname(param), param.ui_label, identifier=param.name
        )
        socket.default_value = sockets.default_for_socket(param)
        if param.description:
            socket.description = param.description
    self.outputs.new(sockets.SDFSocketShape.bl_idname, "Shape", identifier="shape")


def _make_node_class(op: registry.Op) -> type:
    return type(
        node_idname(op.id),
        (SDFNodeBase, bpy.types.Node),
        {
            "bl_idname": node_idname(op.id),
            "bl_label": op.label,
            "bl_icon": op.icon,
            "bl_description": op.description or op.label,
            "sdf_op": op.id,
            "init": _init_from_op,
        },
    )


class SDFNodeOutput(SDFNodeBase, bpy.types.Node):
    """The scene the render engine traces"""

    bl_idname = "SDFNodeOutput"
    bl_label = "Scene Output"
    bl_icon = 'OUTPUT'
    sdf_op = None

    def init(self, context):
        self.inputs.new(sockets.SDFSocketShape.bl_idname, "Shape", identifier="shape")


OP_NODE_CLASSES: list[type] = []


def register() -> None:
    OP_NODE_CLASSES[:] = [_make_node_class(op) for op in registry.all_ops()]
    for cls in (SDFNodeOutput, *OP_NODE_CLASSES):
        bpy.utils.register_class(cls)


def unregister() -> None:
    for cls in reversed((SDFNodeOutput, *OP_NODE_CLASSES)):
        bpy.utils.unregister_class(cls)
    OP_NODE_CLASSES.clear()
    ERRORS.clear()
