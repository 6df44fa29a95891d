"""The node tree type that holds a Spheretracer scene."""

import bpy

from .ids import TREE_IDNAME
from .nodes import sync_groups_using


class SDFNodeTree(bpy.types.NodeTree):
    """Signed distance scene for the Spheretracer render engine"""

    bl_idname = TREE_IDNAME
    bl_label = "Spheretracer"
    bl_icon = 'META_BALL'

    sdf_data_version: bpy.props.IntProperty(
        name="Data Version",
        description="Version of the Spheretracer add-on data this tree was saved with",
        default=2,  # keep equal to version_update.DATA_VERSION; new trees store it explicitly
        options={'HIDDEN'},
    )

    def update(self):
        sync_groups_using(self)


def register() -> None:
    bpy.utils.register_class(SDFNodeTree)


def unregister() -> None:
    bpy.utils.unregister_class(SDFNodeTree)
