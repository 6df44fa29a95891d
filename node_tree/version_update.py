"""Upgrades Spheretracer data in files saved by older versions of the add-on, shaped like
Cycles' version_update: on load, each tree older than DATA_VERSION gets the steps it missed.
Every step is idempotent and changes only what the user could not have set."""

import bpy
from bpy.app.handlers import persistent

from ..sdf_engine import registry
from ..sdf_engine.registry import MATRIX, Kind
from . import sockets
from .ids import TREE_IDNAME
from .nodes import on_node

DATA_VERSION = 2


def stored_version(tree) -> int:
    # why: an RNA property reads as its (current) default until it is set, so a tree that never
    # stored its version counts as the first one, and is checked by every step (idempotent)
    return tree.sdf_data_version if tree.is_property_set("sdf_data_version") else 1


def add_missing_sockets(node) -> bool:
    """Gives a node the sockets its op has gained since the file was saved, with defaults, in
    the op's order. -> whether anything was added."""
    op_id = getattr(node, "sdf_op", None)
    if not op_id or not registry.exists(op_id) or registry.get(op_id).kind is Kind.INPUT:
        return False
    op = registry.get(op_id)
    wanted = [(name, sockets.SDFSocketShape.bl_idname, None) for name in op.inputs]
    # (menus, objects and a Blender material are node properties: a new one needs no socket)
    wanted += [(p.name, sockets.value_socket_idname(p), p) for p in op.params if not on_node(op, p)]
    added = False
    for index, (identifier, idname, param) in enumerate(wanted):
        position = next((i for i, s in enumerate(node.inputs) if s.identifier == identifier), None)
        if position is None:
            label = param.ui_label if param else identifier.replace("_", " ").title()
            socket = node.inputs.new(idname, label, identifier=identifier)
            if param is not None and param.type is not MATRIX:
                socket.default_value = sockets.default_for_socket(param)
            position = len(node.inputs) - 1
            added = True
        if position != index:
            node.inputs.move(position, index)
    return added


def upgrade_tree(tree) -> None:
    version = stored_version(tree)
    if version < 2:
        # v2: ops gained parameters (Material: specular, emission, patterns; LOD's options),
        # and nodes saved before have no sockets for them.
        for node in tree.nodes:
            add_missing_sockets(node)
    if version < DATA_VERSION:
        tree.sdf_data_version = DATA_VERSION


@persistent
def do_versions(_):
    # We don't modify the startup file: it has all the default values only.
    if not bpy.data.filepath:
        return
    for tree in bpy.data.node_groups:
        if tree.bl_idname == TREE_IDNAME:
            upgrade_tree(tree)


# why load_post: version_update runs only when Blender itself upgrades a file (one saved by
# another Blender version), but add-on data can be older in a file of the same Blender.
HANDLERS = bpy.app.handlers.load_post


def register() -> None:
    HANDLERS.append(do_versions)


def unregister() -> None:
    if do_versions in HANDLERS:
        HANDLERS.remove(do_versions)
