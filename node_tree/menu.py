"""The Add menu of the Spheretracer editor: one submenu per op category, built from the registry."""

import bpy

from ..sdf_engine import registry
from .nodes import SDFNodeOutput, node_idname
from .tree import TREE_IDNAME

CATEGORY_ORDER = ("Primitives", "Combine", "Deform", "Material", "Output")


def _categories() -> list[str]:
    present = {op.category for op in registry.all_ops()} | {"Output"}
    known = [c for c in CATEGORY_ORDER if c in present]
    return known + sorted(present - set(known))


def _draw_category(self, context):
    layout = self.layout
    if self.sdf_category == "Output":
        layout.operator("node.add_node", text="Scene Output").type = SDFNodeOutput.bl_idname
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
    for cls in _MENUS:
        bpy.utils.register_class(cls)
    bpy.types.NODE_MT_add.append(_draw_add_menu)


def unregister() -> None:
    bpy.types.NODE_MT_add.remove(_draw_add_menu)
    for cls in reversed(_MENUS):
        bpy.utils.unregister_class(cls)
    _MENUS.clear()
