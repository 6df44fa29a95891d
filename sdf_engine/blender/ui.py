"""Render Properties panels, and Blender's stock panels (Output, Format, Dimensions, Colour
Management, lights, camera, world) opened to this engine the way Cycles does it."""

import bpy

from ...node_tree.tree import TREE_IDNAME
from .render_engine import ENGINE_ID


class SDFPanel:
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "render"
    COMPAT_ENGINES = {ENGINE_ID}

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES


class SDF_OT_scene_tree_new(bpy.types.Operator):
    """Create a Spheretracer node tree with a Scene Output node and use it for this scene"""

    bl_idname = "sdf.scene_tree_new"
    bl_label = "New Scene Tree"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        tree = bpy.data.node_groups.new("Spheretracer Scene", TREE_IDNAME)
        tree.nodes.new("SDFNodeOutput")
        context.scene.sdf.node_tree = tree
        return {'FINISHED'}


class SDF_PT_render_scene(SDFPanel, bpy.types.Panel):
    bl_label = "Scene Tree"

    def draw(self, context):
        self.layout.template_ID(context.scene.sdf, "node_tree", new=SDF_OT_scene_tree_new.bl_idname)


class SDF_PT_render_tracing(SDFPanel, bpy.types.Panel):
    bl_label = "Tracing"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        settings = context.scene.sdf
        for name in ("max_steps", "max_distance", "epsilon"):
            layout.prop(settings, name)


class SDF_PT_render_light_paths(SDFPanel, bpy.types.Panel):
    bl_label = "Light Paths"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        settings = context.scene.sdf
        for name in ("bounces", "shadows", "ao_strength"):
            layout.prop(settings, name)


class SDF_PT_render_performance(SDFPanel, bpy.types.Panel):
    bl_label = "Performance"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.prop(context.scene.sdf, "tile_size")


CLASSES = (
    SDF_OT_scene_tree_new,
    SDF_PT_render_scene,
    SDF_PT_render_tracing,
    SDF_PT_render_light_paths,
    SDF_PT_render_performance,
)

# Stock panels that describe things this engine does not use.
_EXCLUDED_PANELS = {"RENDER_PT_simplify", "RENDER_PT_motion_blur", "RENDER_PT_freestyle"}


def stock_panels():
    """Blender's panels written for every render engine (they list 'BLENDER_RENDER')."""
    for panel in bpy.types.Panel.__subclasses__():
        engines = getattr(panel, "COMPAT_ENGINES", None)
        if engines is not None and 'BLENDER_RENDER' in engines:
            if panel.__name__ not in _EXCLUDED_PANELS:
                yield panel


def register() -> None:
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    for panel in stock_panels():
        panel.COMPAT_ENGINES.add(ENGINE_ID)


def unregister() -> None:
    for panel in stock_panels():
        panel.COMPAT_ENGINES.discard(ENGINE_ID)
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
