"""Scene settings of the engine, all under `scene.sdf`."""

import bpy

from ...node_tree.ids import TREE_IDNAME
from .. import ir
from ..frame import Settings

_DEFAULTS = Settings()


def _is_sdf_tree(self, tree):
    return tree.bl_idname == TREE_IDNAME


_SOURCE = [
    ('SCENE', "Scene Tree", "The whole scene tree"),
    ('NODE', "Active Node", "The subtree of the node tree's active node (or the node named)"),
]


def _bounces(name: str, description: str, setting: str):
    """A Light Paths bounce limit, as Cycles names them."""
    return bpy.props.IntProperty(
        name=name, description=description, default=getattr(_DEFAULTS, setting), min=0, max=1024
    )


def _clamp(name: str, light: str, setting: str):
    return bpy.props.FloatProperty(
        name=name,
        description=f"Largest value a sample of {light} light may have, against fireflies "
        "(0: no limit)",
        default=getattr(_DEFAULTS, setting),
        min=0.0,
    )


class BakeProps:
    """The bake operators' settings (blender/bake.py); one a call leaves unset is read from
    the scene's (Render Properties > Bake)."""

    source: bpy.props.EnumProperty(name="Source", items=_SOURCE, default='SCENE')
    node: bpy.props.StringProperty(name="Node", description="The node whose subtree to bake")
    resolution_mode: bpy.props.EnumProperty(
        name="Resolution",
        items=[
            ('VOXEL', "Voxel Size", "Sample the field on voxels of this size"),
            ('TRIANGLES', "Triangle Budget", "Choose the voxel size for about this many triangles"),
        ],
        default='VOXEL',
    )
    voxel_size: bpy.props.FloatProperty(
        name="Voxel Size", default=0.02, min=1e-5, soft_min=1e-3, subtype='DISTANCE', precision=4
    )
    triangle_budget: bpy.props.IntProperty(
        name="Triangles", default=200_000, min=100, soft_max=10_000_000
    )
    adaptivity: bpy.props.FloatProperty(
        name="Adaptivity",
        description="Merge faces where the surface is flat (0 keeps every voxel's face)",
        default=0.0,
        min=0.0,
        max=1.0,
    )
    use_box: bpy.props.BoolProperty(
        name="Limit to Box", description="Bake only inside a box (needed for unbounded fields)"
    )
    box_min: bpy.props.FloatVectorProperty(name="Min", default=(-1.0, -1.0, -1.0), subtype='XYZ')
    box_max: bpy.props.FloatVectorProperty(name="Max", default=(1.0, 1.0, 1.0), subtype='XYZ')
    memory_limit: bpy.props.FloatProperty(
        name="Memory Limit",
        description="Refuse a bake whose estimate needs more memory (GiB)",
        default=4.0,
        min=0.01,
        soft_max=64.0,
    )


class SDFBakeSettings(BakeProps, bpy.types.PropertyGroup):
    filepath: bpy.props.StringProperty(
        name="File",
        description="Where Bake to Volume writes the .vdb (a frame range adds _0001 ... )",
        default="//bake/volume.vdb",
        subtype='FILE_PATH',
    )
    use_frame_range: bpy.props.BoolProperty(
        name="Frame Range", description="Bake to Volume writes every frame of the scene's range"
    )


class SDFSceneSettings(bpy.types.PropertyGroup):
    bake: bpy.props.PointerProperty(type=SDFBakeSettings)
    # why: a pointer from the Scene keeps the tree alive on save (unreferenced trees are dropped)
    node_tree: bpy.props.PointerProperty(
        name="Scene Tree",
        type=bpy.types.NodeTree,
        poll=_is_sdf_tree,
        description="The Spheretracer node tree that describes this scene",
    )
    max_steps: bpy.props.IntProperty(
        name="Max Steps",
        description="Most sphere-tracing steps per ray; rays that use them all count as misses",
        default=_DEFAULTS.max_steps,
        min=1,
        max=4096,
        soft_max=1024,
    )
    max_distance: bpy.props.FloatProperty(
        name="Max Distance",
        description="Rays that travel this far without a hit show the world",
        default=_DEFAULTS.max_distance,
        min=1e-3,
        soft_max=10000.0,
        subtype='DISTANCE',
    )
    epsilon: bpy.props.FloatProperty(
        name="Surface Epsilon",
        description="A ray hits when the distance falls below this fraction of the distance "
        "travelled, so far surfaces need less precision than near ones",
        default=_DEFAULTS.epsilon,
        min=1e-7,
        max=0.1,
        precision=6,
        step=0.001,
    )
    integrator: bpy.props.EnumProperty(
        name="Integrator",
        description="How light is transported",
        items=[
            (
                'DIRECT',
                "Direct",
                "Direct light with soft shadows, ambient occlusion, mirror reflections and one "
                "refracted ray: fast, for previews and the viewport",
            ),
            (
                'PATH',
                "Path Tracing",
                "Monte Carlo path tracing with light sampling: bounced light, colour bleeding, "
                "glossy and rough glass, converging to Cycles as samples grow",
            ),
        ],
        default=_DEFAULTS.integrator,
    )
    max_bounces: _bounces("Total", "Most bounces of a path (Path Tracing)", "max_bounces")
    diffuse_bounces: _bounces("Diffuse", "Most diffuse bounces (Path Tracing)", "diffuse_bounces")
    glossy_bounces: _bounces("Glossy", "Most glossy bounces (Path Tracing)", "glossy_bounces")
    transmission_bounces: _bounces(
        "Transmission", "Most refractions of a path (both integrators)", "transmission_bounces"
    )
    clamp_direct: _clamp("Clamp Direct", "direct", "clamp_direct")
    clamp_indirect: _clamp("Clamp Indirect", "indirect", "clamp_indirect")
    noise_threshold: bpy.props.FloatProperty(
        name="Noise Threshold",
        description="Path Tracing: a pixel stops taking samples once its noise falls below "
        "this, checked from 16 samples on, at each double; 0 gives every pixel every sample",
        default=_DEFAULTS.noise_threshold,
        min=0.0,
        max=1.0,
        soft_max=0.1,
        precision=4,
        step=0.1,
    )
    use_denoising: bpy.props.BoolProperty(
        name="Denoise",
        description="Denoise the final Combined pass with OpenImageDenoise (Cycles' "
        "denoiser, with its settings), guided by the first hit's albedo and normal",
        default=False,
    )
    time_limit: bpy.props.FloatProperty(
        name="Time Limit",
        description="Path Tracing: stop adding samples to a frame after this long (0: no "
        "limit); each tile gets its share of the time",
        default=0.0,
        min=0.0,
        subtype='TIME_ABSOLUTE',
        unit='TIME_ABSOLUTE',
    )
    bounces: bpy.props.IntProperty(
        name="Reflection Bounces",
        description="How many times a ray may follow mirror reflections (Direct)",
        default=_DEFAULTS.bounces,
        min=0,
        max=16,
    )
    shadows: bpy.props.BoolProperty(
        name="Shadows", description="Trace shadow rays towards every light", default=True
    )
    samples: bpy.props.IntProperty(
        name="Samples",
        description="Rays per pixel, stratified over the pixel, for anti-aliased edges and "
        "detail (depth, normal and index passes always come from the pixel centre)",
        default=4,
        min=1,
        max=1024,
        soft_max=64,
    )
    adaptive_threshold: bpy.props.FloatProperty(
        name="Adaptive Threshold",
        description="After a first sample at each pixel centre, only pixels whose neighbours "
        "differ in colour by more than this (or show another surface) get the other samples; "
        "0 gives every pixel every sample",
        default=_DEFAULTS.adaptive_threshold,
        min=0.0,
        max=1.0,
        soft_max=0.1,
        precision=3,
        step=0.1,
    )
    viewport_samples: bpy.props.IntProperty(
        name="Viewport Samples",
        description="Anti-aliasing samples the viewport adds, one pass at a time, once the view "
        "stops changing",
        default=4,
        min=1,
        max=4096,
        soft_max=64,
    )
    viewport_fps: bpy.props.IntProperty(
        name="Viewport Frame Rate",
        description="While the view or the scene changes, the viewport lowers its resolution "
        "and step count to draw this many frames per second",
        default=30,
        min=1,
        max=240,
    )
    soft_shadows: bpy.props.BoolProperty(
        name="Soft Shadows",
        description="Lights cast penumbrae as wide as their size (Radius, Angle); off: hard "
        "shadows from every light",
        default=True,
    )
    texture_filter: bpy.props.BoolProperty(
        name="Filter Textures",
        description="Image textures average each pixel's footprint from their mip levels, so "
        "a tiled floor does not alias or flicker at the horizon; off: every texel as Cycles "
        "reads it (sharper, and noisy where texels are smaller than a pixel)",
        default=True,
    )
    ao_distance: bpy.props.FloatProperty(
        name="AO Distance",
        description="How far nearby geometry occludes the world's ambient light",
        default=_DEFAULTS.ao_distance,
        min=1e-3,
        soft_max=10.0,
        subtype='DISTANCE',
    )
    ao_strength: bpy.props.FloatProperty(
        name="Ambient Occlusion",
        description="How much nearby geometry darkens the world's ambient light",
        default=_DEFAULTS.ao_strength,
        min=0.0,
        max=10.0,
        soft_max=2.0,
    )
    lod_scale: bpy.props.FloatProperty(
        name="LOD Scale",
        description="Scales how much detail every LOD node removes with distance; 0 turns "
        "level of detail off",
        default=_DEFAULTS.lod_scale,
        min=0.0,
        soft_max=4.0,
    )
    debug_mode: bpy.props.EnumProperty(
        name="Debug Output",
        description="Render a diagnostic image instead of the picture (final renders; the "
        "viewport keeps drawing the picture)",
        items=[
            ('NONE', "Off", "Render the picture"),
            (
                'FIELD',
                "Field Slices",
                "The distance (red) and material index (green) on a grid "
                "of points: X across, Y up within each band, one band per Z slice",
            ),
        ],
        default='NONE',
    )
    probe_min: bpy.props.FloatVectorProperty(
        name="Probe Min", default=(-1.0, -1.0, -1.0), subtype='TRANSLATION', size=3
    )
    probe_max: bpy.props.FloatVectorProperty(
        name="Probe Max", default=(1.0, 1.0, 1.0), subtype='TRANSLATION', size=3
    )
    probe_slices: bpy.props.IntProperty(name="Slices", default=4, min=1, max=1024)
    coverage: bpy.props.EnumProperty(
        name="Coverage",
        description="Camera rays composite each surface they meet by the share of their "
        "pixel it covers (four to eight taps across it), then go on behind it: averaged edges "
        "and fractal detail from one sample, at about three samples' cost (Direct, with "
        "Acceleration)",
        # (numbered: a file saved when this was a switch stored 0 or 1, and reads as Off or On)
        items=[
            ('OFF', "Off", "Plain samples", 0),
            ('ON', "On", "Coverage tracing", 1),
            (
                'AUTO',
                "Auto",
                "Coverage tracing for trees with a Level of Detail node (and LOD Scale above 0): "
                "it keeps the darkness of the holes the LOD operator closes; plain samples "
                "elsewhere",
                2,
            ),
        ],
        default='AUTO',
    )
    accelerate: bpy.props.BoolProperty(
        name="Acceleration",
        description="Over-relaxed steps, bounding boxes, hits within a quarter of a sample's "
        "footprint and shorter shadow and reflection rays. Off: plain sphere tracing, slower, "
        "for comparison",
        default=_DEFAULTS.accelerate,
    )
    fold_constants: bpy.props.BoolProperty(
        name="Fold Constants",
        description="Final renders write the scene's values into the shader, so it compiles "
        "to faster code (about twice as fast). A changed value then compiles anew; the "
        "viewport never folds, so editing stays free of compiles",
        default=True,
    )
    tile_size: bpy.props.IntProperty(
        name="Tile Size",
        description="Final renders are traced in square tiles of this size, so a large frame "
        "never stalls the GPU for long and can be cancelled between tiles",
        default=512,
        min=16,
        max=8192,
        subtype='PIXEL',
    )


def settings_of(scene, root: ir.Node | None = None) -> Settings:
    """The engine's settings from the scene's; the tree `root` decides what Coverage's Auto
    means (without it, plain samples)."""
    s = scene.sdf
    return Settings(
        max_steps=s.max_steps,
        max_distance=s.max_distance,
        epsilon=s.epsilon,
        bounces=s.bounces,
        shadows=s.shadows,
        ao_strength=s.ao_strength,
        ao_distance=s.ao_distance,
        samples=s.samples,
        # why not for path tracing: its noise is everywhere, not at edges the mask can find
        adaptive_threshold=s.adaptive_threshold if s.integrator == 'DIRECT' else 0.0,
        integrator=s.integrator,
        max_bounces=s.max_bounces,
        diffuse_bounces=s.diffuse_bounces,
        glossy_bounces=s.glossy_bounces,
        transmission_bounces=s.transmission_bounces,
        clamp_direct=s.clamp_direct,
        clamp_indirect=s.clamp_indirect,
        noise_threshold=s.noise_threshold,
        soft_shadows=s.soft_shadows,
        texture_filter=s.texture_filter,
        film_transparent=scene.render.film_transparent,
        lod_scale=s.lod_scale,
        accelerate=s.accelerate,
        coverage=s.coverage == 'ON' or (s.coverage == 'AUTO' and _lod_in_effect(root, s)),
        probe_slices=s.probe_slices if s.debug_mode == 'FIELD' else 0,
        probe_min=tuple(s.probe_min),
        probe_max=tuple(s.probe_max),
    )


def _lod_in_effect(root: ir.Node | None, s) -> bool:
    """Whether the tree has a Level of Detail node and LOD Scale lets it act. Why Coverage's
    Auto follows it: the LOD operator closes the holes finer than a pixel, which then come
    out lit (the face-on sponge 30% too bright), and coverage decides on the exact surface
    (within 1%; BENCHMARKS.md, image quality). Not the nodes' values: a value edit never
    compiles, and coverage is compiled in."""
    return root is not None and s.lod_scale > 0.0 and any(n.op == "lod" for n in ir.walk(root))


def _passes_changed(self, context):
    # why: the compositor's Render Layers node lists a pass only after this
    if context.view_layer is not None:
        context.view_layer.update_render_passes()


class SDFViewLayerSettings(bpy.types.PropertyGroup):
    use_pass_shadow: bpy.props.BoolProperty(
        name="Shadow",
        description="How much of the lights' irradiance reaches each point",
        update=_passes_changed,
    )
    use_pass_denoising: bpy.props.BoolProperty(
        name="Denoising Data",
        description="The Denoising Normal and Denoising Albedo passes, the guides of the "
        "compositor's Denoise node",
        update=_passes_changed,
    )
    use_pass_steps: bpy.props.BoolProperty(
        name="Steps",
        description="Sphere-tracing steps of the primary ray (a debug heatmap)",
        update=_passes_changed,
    )


class SDFWorldSettings(bpy.types.PropertyGroup):
    sky_gradient: bpy.props.BoolProperty(
        name="Sky Gradient",
        description="Blend from the background colour at the horizon to the zenith colour",
    )
    zenith_color: bpy.props.FloatVectorProperty(
        name="Zenith", subtype='COLOR', size=3, min=0.0, soft_max=1.0, default=(0.1, 0.25, 0.6)
    )


CLASSES = (SDFBakeSettings, SDFSceneSettings, SDFViewLayerSettings, SDFWorldSettings)
OWNERS = (
    ("Scene", SDFSceneSettings),
    ("ViewLayer", SDFViewLayerSettings),
    ("World", SDFWorldSettings),
)


def register() -> None:
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    for owner, cls in OWNERS:
        getattr(bpy.types, owner).sdf = bpy.props.PointerProperty(type=cls)


def unregister() -> None:
    for owner, _ in OWNERS:
        delattr(getattr(bpy.types, owner), "sdf")
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
