"""The Add menu of the Spheretracer editor: one submenu per op category, built from the
registry, plus Group (a group node per existing tree) and Output."""

import bpy

from ..sdf_engine import registry
from .ids import TREE_IDNAME
from .nodes import SDFNodeGroup, SDFNodeOutput, node_idname

CATEGORY_ORDER = (
    "Primitives",
    "Combine",
    "Deform",
    "Fractals",
    "LOD",
    "Material",
    "Input",
    "Group",
    "Output",
)


def _categories() -> list[str]:
    present = {op.category for op in registry.all_ops()} | {"Group", "Output"}
    known = [c for c in CATEGORY_ORDER if c in present]
    return known + sorted(present - set(known))


class SDF_OT_add_group_node(bpy.types.Operator):
    """Add a group node that uses this node tree"""

    bl_idname = "sdf.add_group_node"
    bl_label = "Add Group Node"
    bl_options = {'REGISTER', 'UNDO'}

    tree_name: bpy.props.StringProperty()

    @classmethod
    def poll(cls, context):
        space = context.space_data
        return getattr(space, "tree_type", None) == TREE_IDNAME and space.edit_tree is not None

    def execute(self, context):
        group_tree = bpy.data.node_groups.get(self.tree_name)
        edit_tree = context.space_data.edit_tree
        if group_tree is None or group_tree == edit_tree:
            self.report({'ERROR'}, f"cannot use \"{self.tree_name}\" as a group here")
            return {'CANCELLED'}
        for node in edit_tree.nodes:
            node.select = False
        node = edit_tree.nodes.new(SDFNodeGroup.bl_idname)
        node.node_tree = group_tree
        node.sync_sockets()
        node.location = context.space_data.cursor_location
        return {'FINISHED'}


def _draw_category(self, context):
    layout = self.layout
    if self.sdf_category == "Output":
        layout.operator("node.add_node", text="Scene Output").type = SDFNodeOutput.bl_idname
        return
    if self.sdf_category == "Group":
        layout.operator("node.add_node", text="Group").type = SDFNodeGroup.bl_idname
        edit_tree = context.space_data.edit_tree
        for tree in bpy.data.node_groups:
            if tree.bl_idname == TREE_IDNAME and tree != edit_tree:
                layout.operator(
                    SDF_OT_add_group_node.bl_idname, text=tree.name, icon='NODETREE'
                ).tree_name = tree.name
        return
    for op in registry.all_ops():
        if op.category == self.sdf_category:
            props = layout.operator("node.add_node", text=op.label, icon=op.icon)
            props.type = node_idname(op.id)
            props.use_transform = True


def _menu_idname(category: str) -> str:
    return "NODE_MT_sdf_" + category.lower().replace(" ", "_")


_MENUS: list[type] = []


def _draw_add_menu(self, context):
    if context.space_data.tree_type != TREE_IDNAME:
        return
    for category in _categories():
        self.layout.menu(_menu_idname(category), text=category)


def register() -> None:
    _MENUS[:] = [
        type(
            _menu_idname(c),
            (bpy.types.Menu,),
            {
                "bl_idname": _menu_idname(c),
                "bl_label": c,
                "sdf_category": c,
                "draw": _draw_category,
            },
        )
        for c in _categories()
    ]
    for cls in (SDF_OT_add_group_node, *_MENUS):
        bpy.utils.register_class(cls)
    bpy.types.NODE_MT_add.append(_draw_add_menu)


def unregister() -> None:
    bpy.types.NODE_MT_add.remove(_draw_add_menu)
    for cls in reversed((SDF_OT_add_group_node, *_MENUS)):
        bpy.utils.unregister_class(cls)
    _MENUS.clear()
