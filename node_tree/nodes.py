"""Node classes. One class per op, generated from its registry definition, plus the Output and
Group nodes. A node stores its op id in `sdf_op` (class level), never anything derived from
names. Shape ops take their values as sockets (linkable from Input nodes); Input nodes hold
theirs as node properties and offer them as outputs."""

import bpy

from ..sdf_engine import registry
from ..sdf_engine.registry import (
    BLEND_MATERIAL,
    BOOL,
    COLOR,
    FLOAT,
    GRID,
    INT,
    MATRIX,
    OBJECT,
    POINTS,
    SURFACE,
    VEC3,
    Kind,
)
from . import sockets
from .ids import TREE_IDNAME

# Error text per (tree name, node name), shown on the node; runtime only, never saved, and
# written from the render thread without touching ID data (which only the main thread may edit).
ERRORS: dict[tuple[str, str], str] = {}
# Warnings per (tree name, node name) from the last conversion, shown on the node (what of a
# Blender material is not compiled); runtime only, as ERRORS.
NOTES: dict[tuple[str, str], list[str]] = {}
# The whole field's Lipschitz bound per tree name, from its last conversion (same rules).
BOUNDS: dict[str, float] = {}


class SDFNodeBase:
    @classmethod
    def poll(cls, tree):
        return tree.bl_idname == TREE_IDNAME

    def draw_buttons(self, context, layout):
        op = registry.get(self.sdf_op) if self.sdf_op else None
        for param in op.params if op is not None else ():
            if on_node(op, param):
                layout.prop(self, param.name, text="" if param.items else param.ui_label)
        if op is not None and op.kind is not Kind.INPUT and (op.step_factor or op.lipschitz != 1.0):
            _draw_lipschitz(self, op, layout)
        if op is not None and op.surface_param and getattr(self, op.surface_param) is not None:
            _draw_surface(self, op, layout)
        message = ERRORS.get((self.id_data.name, self.name))
        if message:
            layout.label(text=message, icon='ERROR')


def _draw_surface(node, op, layout):
    """A Material node with a Blender material: where to edit it, that its own values are not
    used, and what of the material is not compiled."""
    material = getattr(node, op.surface_param)
    edit = layout.operator(
        "sdf.edit_blender_material", text="Edit in Shader Editor", icon='NODETREE'
    )
    edit.material = material.name
    layout.label(text="Shaded by the material; values below unused", icon='INFO')
    notes = NOTES.get((node.id_data.name, node.name), [])
    for note in notes[:3]:
        layout.label(text=note.split(": ", 1)[-1], icon='ERROR')
    if len(notes) > 3:
        layout.label(text=f"and {len(notes) - 3} more (render report)", icon='ERROR')


def _draw_lipschitz(node, op, layout):
    """Shows why a deformation renders slower: the tracer divides its steps by this factor."""
    try:
        values = {p.name: p.coerce(_node_value(node, p)) for p in op.params}
        factor = op.steps_shorter(values)
    except (ValueError, TypeError, KeyError):
        return
    if factor > 1.0 + 1e-6:
        layout.label(text=f"Steps {factor:.2f}x shorter", icon='INFO')


def _node_value(node, param):
    """A param's unlinked value: from its socket, or from the node for menus."""
    if param.items:
        return [i[0] for i in param.items].index(getattr(node, param.name))
    value = getattr(node.inputs[param.name], "default_value", None)
    return tuple(value) if hasattr(value, "__len__") else value


def _camel(op_id: str) -> str:
    return "".join(part.capitalize() for part in op_id.split("_"))


def node_idname(op_id: str) -> str:
    return f"SDFNode{_camel(op_id)}"


def on_node(op: registry.Op, param: registry.Param) -> bool:
    """Drawn on the node as a property (an Input node's values, menus, the object whose points
    a node uses) rather than as an input socket."""
    return op.kind is Kind.INPUT or bool(param.items) or param.type in (POINTS, GRID, SURFACE)


def _init_shape_node(self, context):
    op = registry.get(self.sdf_op)
    for name in op.inputs:
        self.inputs.new(
            sockets.SDFSocketShape.bl_idname,
            name.replace("_", " ").title(),
            identifier=name,
            use_multi_input=op.variadic,  # any number of links, as Join Geometry's
        )
    for param in op.params:
        if on_node(op, param):  # a menu or an object on the node (see _property)
            continue
        socket = self.inputs.new(
            sockets.value_socket_idname(param), param.ui_label, identifier=param.name
        )
        if param.type is not MATRIX:
            socket.default_value = sockets.default_for_socket(param)
        if param.description:
            socket.description = param.description
    self.outputs.new(sockets.SDFSocketShape.bl_idname, "Shape", identifier="shape")


def _init_input_node(self, context):
    op = registry.get(self.sdf_op)
    for name, type_ in op.outputs:
        self.outputs.new(
            sockets.socket_idname(type_), name.replace("_", " ").title(), identifier=name
        )


def _property(param: registry.Param):
    """A node property for an Input node's param (drawn on the node, not linkable)."""
    common = {"name": param.ui_label, "description": param.description}
    if param.items:
        items = [(ident, label, desc, i) for i, (ident, label, desc) in enumerate(param.items)]
        return bpy.props.EnumProperty(items=items, default=param.items[param.default][0], **common)
    if param.type in (OBJECT, POINTS):  # points: read from the object (to_ir)
        return bpy.props.PointerProperty(type=bpy.types.Object, **common)
    if param.type is GRID:  # a mesh's distance grid: built from the object (to_ir)
        return bpy.props.PointerProperty(
            type=bpy.types.Object, poll=lambda _, obj: obj.type == 'MESH', **common
        )
    if param.type in (BLEND_MATERIAL, SURFACE):  # SURFACE: read as a shader graph (to_ir)
        return bpy.props.PointerProperty(type=bpy.types.Material, **common)
    limits = {}
    if param.min > -1e30:
        limits["min"] = param.min
    if param.max < 1e30:
        limits["max"] = param.max
    if param.type is FLOAT:
        return bpy.props.FloatProperty(
            default=param.default, subtype=param.subtype, **limits, **common
        )
    if param.type is INT:
        return bpy.props.IntProperty(default=param.default, **limits, **common)
    if param.type is BOOL:
        return bpy.props.BoolProperty(default=param.default, **common)
    if param.type in (VEC3, COLOR):
        return bpy.props.FloatVectorProperty(
            default=param.default, size=3, subtype=param.subtype, **limits, **common
        )
    raise TypeError(f"{param.type} cannot be an Input node property")


def _make_node_class(op: registry.Op) -> type:
    is_input = op.kind is Kind.INPUT
    namespace = {
        "bl_idname": node_idname(op.id),
        "bl_label": op.label,
        "bl_icon": op.icon,
        "bl_description": op.description or op.label,
        "sdf_op": op.id,
        "init": _init_input_node if is_input else _init_shape_node,
    }
    drawn = [p for p in op.params if on_node(op, p)]  # drawn on the node, not sockets
    if drawn:
        namespace["__annotations__"] = {p.name: _property(p) for p in drawn}
    return type(node_idname(op.id), (SDFNodeBase, bpy.types.Node), namespace)


class SDFNodeOutput(SDFNodeBase, bpy.types.Node):
    """The scene the render engine traces"""

    bl_idname = "SDFNodeOutput"
    bl_label = "Scene Output"
    bl_icon = 'OUTPUT'
    sdf_op = None

    def init(self, context):
        self.inputs.new(sockets.SDFSocketShape.bl_idname, "Shape", identifier="shape")

    def draw_buttons(self, context, layout):
        bound = BOUNDS.get(self.id_data.name, 1.0)
        if bound > 1.0 + 1e-6:  # deformations and fractals multiply up to this
            layout.label(text=f"Steps {bound:.2f}x shorter", icon='INFO')
        super().draw_buttons(context, layout)


class SDFNodeGroup(SDFNodeBase, bpy.types.NodeCustomGroup):
    """A node group: a Spheretracer tree used as one node, with the tree's interface as sockets"""

    bl_idname = "SDFNodeGroup"
    bl_label = "Group"
    bl_icon = 'NODETREE'
    sdf_op = None

    def draw_buttons(self, context, layout):
        layout.template_ID(self, "node_tree")
        super().draw_buttons(context, layout)

    def update(self):
        self.sync_sockets()

    def sync_sockets(self):
        """Makes the node's sockets match its tree's interface (kept links survive)."""
        items = [] if self.node_tree is None else list(_interface_sockets(self.node_tree))
        for in_out, collection in (('INPUT', self.inputs), ('OUTPUT', self.outputs)):
            wanted = [i for i in items if i.in_out == in_out]
            ids = {i.identifier for i in wanted}
            for socket in [s for s in collection if s.identifier not in ids]:
                collection.remove(socket)
            for item in wanted:
                existing = next((s for s in collection if s.identifier == item.identifier), None)
                if existing is not None and existing.bl_idname != item.socket_type:
                    collection.remove(existing)
                    existing = None
                if existing is None:
                    existing = collection.new(
                        item.socket_type, item.name, identifier=item.identifier
                    )
                    if in_out == 'INPUT' and hasattr(item, "default_value"):
                        existing.default_value = item.default_value
                existing.name = item.name


def _interface_sockets(tree):
    for item in tree.interface.items_tree:
        if item.item_type == 'SOCKET':
            yield item


def sync_groups_using(tree) -> None:
    """After a group's interface changed: every group node that uses it follows. (A tree
    never holds itself: skipping it keeps building a tree of thousands of nodes linear.)"""
    for other in bpy.data.node_groups:
        if other.bl_idname == TREE_IDNAME and other != tree:
            for node in other.nodes:
                if node.bl_idname == SDFNodeGroup.bl_idname and node.node_tree == tree:
                    node.sync_sockets()


OP_NODE_CLASSES: list[type] = []


def register() -> None:
    OP_NODE_CLASSES[:] = [_make_node_class(op) for op in registry.all_ops()]
    for cls in (SDFNodeOutput, SDFNodeGroup, *OP_NODE_CLASSES):
        bpy.utils.register_class(cls)


def unregister() -> None:
    for cls in reversed((SDFNodeOutput, SDFNodeGroup, *OP_NODE_CLASSES)):
        bpy.utils.unregister_class(cls)
    OP_NODE_CLASSES.clear()
    ERRORS.clear()
    NOTES.clear()
    BOUNDS.clear()
