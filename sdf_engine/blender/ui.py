"""Render Properties panels, and Blender's stock panels (Output, Format, Dimensions, Colour
Management, lights, camera, world) opened to this engine the way Cycles does it."""

import bpy

from ...node_tree.ids import TREE_IDNAME
from ...node_tree.version_update import DATA_VERSION
from .extract import world_output_source
from .ids import ENGINE_ID
from .passes import PASSES, owner_and_name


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
        tree.sdf_data_version = DATA_VERSION
        tree.nodes.new("SDFNodeOutput")
        context.scene.sdf.node_tree = tree
        return {'FINISHED'}


class SDF_OT_edit_blender_material(bpy.types.Operator):
    """Show this material's nodes in a Shader Editor, pinned to it (the Shader Editor shows the
    active object's material otherwise, and a body is no object)"""

    bl_idname = "sdf.edit_blender_material"
    bl_label = "Edit Blender Material"
    bl_options = {'REGISTER'}

    material: bpy.props.StringProperty(name="Material")

    @classmethod
    def poll(cls, context):
        return context.screen is not None

    def execute(self, context):
        material = bpy.data.materials.get(self.material)
        if material is None:
            self.report({'ERROR'}, f"no material \"{self.material}\"")
            return {'CANCELLED'}
        if material.node_tree is None or (bpy.app.version < (5, 0) and not material.use_nodes):
            material.use_nodes = True  # what the Shader Editor's Use Nodes button does
        area = _shader_editor(context)
        if area is None:
            self.report({'ERROR'}, "open a Shader Editor (or any editor but this one) first")
            return {'CANCELLED'}
        area.type = 'NODE_EDITOR'
        space = area.spaces.active
        space.tree_type = 'ShaderNodeTree'
        space.shader_type = 'OBJECT'
        space.pin = True
        space.node_tree = material.node_tree
        return {'FINISHED'}


def _shader_editor(context):
    """A Shader Editor of this screen; else a node editor beside the one asking; else the
    largest other editor but the 3D views (their Rendered shading is what the artist watches)."""
    areas = [a for a in context.screen.areas if a != context.area]
    for test in (
        lambda a: a.type == 'NODE_EDITOR' and a.spaces.active.tree_type == 'ShaderNodeTree',
        lambda a: a.type == 'NODE_EDITOR',
        lambda a: a.type not in ('VIEW_3D', 'PROPERTIES', 'OUTLINER'),
    ):
        found = sorted((a for a in areas if test(a)), key=lambda a: -a.width * a.height)
        if found:
            return found[0]
    return None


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
        for name in ("max_steps", "max_distance", "epsilon", "lod_scale"):
            layout.prop(settings, name)


class SDF_PT_render_sampling(SDFPanel, bpy.types.Panel):
    bl_label = "Sampling"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        settings = context.scene.sdf
        layout.prop(settings, "samples")
        if settings.integrator == 'PATH':
            layout.prop(settings, "noise_threshold")
            layout.prop(settings, "time_limit")
        else:
            layout.prop(settings, "adaptive_threshold")
        layout.prop(settings, "texture_filter")
        layout.prop(settings, "viewport_samples")
        layout.prop(settings, "use_denoising")


class SDF_PT_render_light_paths(SDFPanel, bpy.types.Panel):
    bl_label = "Light Paths"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        settings = context.scene.sdf
        layout.prop(settings, "integrator")
        if settings.integrator == 'PATH':
            column = layout.column(align=True, heading="Max Bounces")
            for name in ("max_bounces", "diffuse_bounces", "glossy_bounces"):
                column.prop(settings, name)
            column.prop(settings, "transmission_bounces")
            column = layout.column(align=True)
            column.prop(settings, "clamp_direct")
            column.prop(settings, "clamp_indirect")
            layout.prop(settings, "shadows")
            return
        for name in (
            "bounces",
            "transmission_bounces",
            "shadows",
            "soft_shadows",
            "ao_strength",
            "ao_distance",
        ):
            layout.prop(settings, name)


class SDF_PT_render_motion_blur(SDFPanel, bpy.types.Panel):
    bl_label = "Motion Blur"
    bl_options = {'DEFAULT_CLOSED'}

    def draw_header(self, context):
        self.layout.prop(context.scene.render, "use_motion_blur", text="")

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        render = context.scene.render
        layout.active = render.use_motion_blur
        layout.prop(render, "motion_blur_position", text="Position")
        layout.prop(render, "motion_blur_shutter")


class SDF_PT_render_performance(SDFPanel, bpy.types.Panel):
    bl_label = "Performance"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.prop(context.scene.sdf, "accelerate")
        row = layout.row()
        row.active = context.scene.sdf.accelerate and context.scene.sdf.integrator == 'DIRECT'
        row.prop(context.scene.sdf, "coverage")
        layout.prop(context.scene.sdf, "fold_constants")
        layout.prop(context.scene.sdf, "tile_size")
        layout.prop(context.scene.sdf, "viewport_fps")


class SDF_PT_render_debug(SDFPanel, bpy.types.Panel):
    bl_label = "Debug"
    bl_parent_id = "SDF_PT_render_performance"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        settings = context.scene.sdf
        layout.prop(settings, "debug_mode")
        if settings.debug_mode == 'FIELD':
            for name in ("probe_min", "probe_max", "probe_slices"):
                layout.prop(settings, name)


class SDF_PT_view_layer_passes(SDFPanel, bpy.types.Panel):
    bl_label = "Passes"
    bl_context = "view_layer"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        shown = set()  # (a switch may enable several passes)
        for spec in PASSES:
            if spec.flag is not None and spec.flag not in shown:
                shown.add(spec.flag)
                owner, name = owner_and_name(context.view_layer, spec.flag)
                layout.prop(owner, name, text=spec.label)


class SDF_PT_world(SDFPanel, bpy.types.Panel):
    bl_label = "Background"
    bl_context = "world"

    @classmethod
    def poll(cls, context):
        return super().poll(context) and context.world is not None

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        world = context.world
        _, source = world_output_source(world)
        if source is not None and source.type == 'BACKGROUND':
            layout.prop(source.inputs["Color"], "default_value", text="Color")
            layout.prop(source.inputs["Strength"], "default_value", text="Strength")
        else:
            layout.prop(world, "color")
        layout.prop(world.sdf, "sky_gradient")
        if world.sdf.sky_gradient:
            layout.prop(world.sdf, "zenith_color")


class SDF_PT_light(SDFPanel, bpy.types.Panel):
    bl_label = "Shape"
    bl_context = "data"

    @classmethod
    def poll(cls, context):
        return super().poll(context) and context.light is not None

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        light = context.light
        if light.type == 'SUN':
            layout.prop(light, "angle")
        elif light.type == 'AREA':
            layout.prop(light, "shape")
            column = layout.column(align=True)
            if light.shape in {'SQUARE', 'DISK'}:
                column.prop(light, "size")
            else:
                column.prop(light, "size", text="Size X")
                column.prop(light, "size_y", text="Y")
        else:
            layout.prop(light, "shadow_soft_size", text="Radius")
        if light.type == 'SPOT':
            layout.prop(light, "spot_size")
            layout.prop(light, "spot_blend")


# A panoramic camera's settings by type, as (property, label) rows; aligned pairs share a block
_PANORAMA_ROWS = {
    'EQUIRECTANGULAR': (
        (("latitude_min", "Latitude Min"), ("latitude_max", "Max")),
        (("longitude_min", "Longitude Min"), ("longitude_max", "Max")),
    ),
    'FISHEYE_EQUIDISTANT': ((("fisheye_fov", None),),),
    'FISHEYE_EQUISOLID': ((("fisheye_lens", "Lens"), ("fisheye_fov", None)),),
    'FISHEYE_LENS_POLYNOMIAL': (
        (("fisheye_fov", None),),
        tuple((f"fisheye_polynomial_k{i}", f"K{i}") for i in range(5)),
    ),
    'CENTRAL_CYLINDRICAL': (
        (("central_cylindrical_range_v_min", "Height Min"),
         ("central_cylindrical_range_v_max", "Max")),
        (("central_cylindrical_range_u_min", "Longitude Min"),
         ("central_cylindrical_range_u_max", "Max")),
        (("central_cylindrical_radius", "Cylinder Radius"),),
    ),
}  # fmt: skip


class SDF_PT_camera_panorama(SDFPanel, bpy.types.Panel):
    """Camera > Lens of a panoramic camera: Blender's stock panel draws its type and settings
    for Cycles alone; this engine renders all of them as Cycles does."""

    bl_label = "Panorama"
    bl_context = "data"
    bl_parent_id = "DATA_PT_lens"
    bl_options = {'HIDE_HEADER'}

    @classmethod
    def poll(cls, context):
        return (
            super().poll(context) and context.camera is not None and context.camera.type == 'PANO'
        )

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        camera = context.camera
        layout.prop(camera, "panorama_type")
        for block in _PANORAMA_ROWS.get(camera.panorama_type, ()):
            column = layout.column(align=True)
            for prop, label in block:
                column.prop(camera, prop, text=label) if label else column.prop(camera, prop)


CLASSES = (
    SDF_OT_scene_tree_new,
    SDF_OT_edit_blender_material,
    SDF_PT_render_scene,
    SDF_PT_render_tracing,
    SDF_PT_render_sampling,
    SDF_PT_render_light_paths,
    SDF_PT_render_motion_blur,
    SDF_PT_render_performance,
    SDF_PT_render_debug,
    SDF_PT_view_layer_passes,
    SDF_PT_world,
    SDF_PT_light,
    SDF_PT_camera_panorama,
)

# Stock panels for features this engine does not have (Freestyle, light probes, simplify);
# motion blur has a panel of its own above.
_EXCLUDED_PREFIXES = (
    "VIEWLAYER_PT_freestyle",
    "RENDER_PT_freestyle",
    "DATA_PT_lightprobe",
    "DATA_PT_context_lightprobe",
    "RENDER_PT_simplify",
)


def stock_panels():
    """Blender's panels written for every render engine (they list 'BLENDER_RENDER')."""
    for panel in bpy.types.Panel.__subclasses__():
        engines = getattr(panel, "COMPAT_ENGINES", None)
        if engines is not None and 'BLENDER_RENDER' in engines:
            if not panel.__name__.startswith(_EXCLUDED_PREFIXES):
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
