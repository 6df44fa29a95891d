"""Helpers for tests that drive the real bpy: a clean scene, rendering to a multilayer EXR
and reading its passes back through OpenImageIO, and saving failure evidence."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FAILURES = ROOT / "test_failures"


def new_scene(
    root=None,
    *,
    size=(64, 36),
    camera_location=(0.0, -6.0, 0.0),
    camera_rotation=(1.5707963, 0.0, 0.0),
):
    """Factory-fresh file with the engine on, a camera on -Y looking at the origin, one sun,
    and (if given) the IR `root` as the scene tree."""
    import bpy
    from spheretracer.node_tree.build import build_tree
    from spheretracer.sdf_engine.blender.render_engine import ENGINE_ID

    bpy.ops.wm.read_factory_settings(use_empty=True)
    if _TEXELS:  # (again: the graph every_shader_node gave names it)
        _texels_slot()
    scene = bpy.context.scene
    scene.render.engine = ENGINE_ID
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.sdf.samples = 1  # why: most tests compare pixel centres; anti-aliasing tests set more
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.location = camera_location
    camera.rotation_euler = camera_rotation
    scene.collection.objects.link(camera)
    scene.camera = camera
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", 'SUN'))
    sun.data.energy = 3.0  # why: lights made through bpy.data default to 10
    sun.rotation_euler = (0.9, 0.0, 0.8)
    scene.collection.objects.link(sun)
    scene.world = bpy.data.worlds.new("World")
    set_world_color(scene, (0.1, 0.1, 0.1))
    if root is not None:
        scene.sdf.node_tree = build_tree("Scene", root)
    return scene


def set_world_color(scene, rgb) -> None:
    """The world's background colour, whether the world uses nodes (5.0's default) or not."""
    scene.world.color = rgb
    if getattr(scene.world, "node_tree", None) is not None:
        scene.world.node_tree.nodes["Background"].inputs["Color"].default_value = (*rgb, 1.0)


def render_passes(scene, path: Path) -> dict[str, np.ndarray]:
    """Renders through bpy.ops.render.render() and reads the multilayer EXR it writes.
    -> {pass name: (H, W, C) float32}, rows bottom-up like Blender's render result."""
    import bpy
    from spheretracer.sdf_engine.blender.image_formats import use_multilayer_exr

    use_multilayer_exr(scene.render.image_settings)
    scene.render.filepath = str(path)
    scene.render.use_file_extension = False
    bpy.ops.render.render(write_still=True)
    return read_exr(path)


def silhouette_iou(scene, tmp_path: Path, name: str, hide=None) -> tuple[float, int]:
    """Renders `scene` with this engine and with Cycles (pixel-centre samples, as ours at 1
    sample), transparent film, and compares what each covers. `hide`: an object only Cycles
    draws (a baked mesh). -> (IoU of the two masks, our pixel count); below 0.99 the masks
    go to test_failures/<name>/."""
    scene.render.film_transparent = True
    if hide is not None:
        hide.hide_render = True
    ours = render_passes(scene, tmp_path / "ours.exr")["Combined"][..., 3] > 0.5
    if hide is not None:
        hide.hide_render = False
    engine = scene.render.engine
    scene.render.engine = 'CYCLES'
    scene.cycles.samples = 2
    scene.cycles.filter_width = 0.01  # why: our 1 sample is the pixel centre; so are these
    scene.cycles.device = 'CPU'
    theirs = render_passes(scene, tmp_path / "cycles.exr")["Combined"][..., 3] > 0.5
    scene.render.engine = engine
    iou = float(np.sum(ours & theirs) / np.sum(ours | theirs))
    if iou < 0.99:  # evidence for a person to look at, should the caller's bar be missed
        save_failure(name, {"ours": ours * 1.0, "cycles": theirs * 1.0})
    return iou, int(ours.sum())


# The tests name passes as Blender 5.0 does; 4.5 writes these under their old names
CURRENT_NAMES = {"IndexMA": "Material Index", "AO": "Ambient Occlusion", "Emit": "Emission"}


def read_exr(path: Path) -> dict[str, np.ndarray]:
    import OpenImageIO as oiio

    passes: dict[str, np.ndarray] = {}
    image = oiio.ImageInput.open(str(path))
    assert image is not None, oiio.geterror()
    try:
        subimage = 0
        # Blender 5 writes one EXR part per pass, 4.5 one part with every channel: group the
        # channels of each part by pass ("ViewLayer.Depth.Z" -> "Depth") either way.
        while image.seek_subimage(subimage, 0):
            pixels = np.asarray(image.read_image(oiio.FLOAT))[::-1]  # top-down file -> bottom-up
            groups: dict[str, list[int]] = {}
            for index, channel in enumerate(image.spec().channelnames):
                groups.setdefault(channel.split(".")[-2], []).append(index)
            for name, indices in groups.items():
                passes[CURRENT_NAMES.get(name, name)] = pixels[..., indices].copy()
            subimage += 1
    finally:
        image.close()
    return passes


def save_failure(name: str, images: dict[str, np.ndarray], ir_dict=None) -> Path:
    """Writes evidence of a failed comparison to test_failures/<name>/ for a person to look at."""
    import OpenImageIO as oiio

    folder = FAILURES / name
    folder.mkdir(parents=True, exist_ok=True)
    for key, array in images.items():
        a = np.asarray(array, dtype=np.float32)
        a = a[..., None] if a.ndim == 2 else a
        spec = oiio.ImageSpec(a.shape[1], a.shape[0], a.shape[2], oiio.FLOAT)
        out = oiio.ImageOutput.create(str(folder / f"{key}.exr"))
        out.open(str(folder / f"{key}.exr"), spec)
        out.write_image(np.ascontiguousarray(a[::-1]))
        out.close()
    if ir_dict is not None:
        (folder / "scene_ir.json").write_text(json.dumps(ir_dict, indent=1))
    return folder


def probe_field(root, tmp_path: Path, *, width=48, band=24, slices=4, extent=1.5, fold=True):
    """Renders the 'field slices' debug output of `root` and evaluates the same grid in numpy.
    -> {"gpu"|"numpy": {"distance", "material", "red"}} of (H, W) arrays: the distance, the
    material index and the blended base colour's red channel. `fold`: Fold Constants (off:
    every value read from the block, as the viewport's program does)."""
    import bpy
    from spheretracer.sdf_engine import evaluate
    from spheretracer.sdf_engine.blender import extract
    from spheretracer.sdf_engine.blender.properties import settings_of
    from spheretracer.sdf_engine.frame import frame_context, probe_points

    scene = new_scene(root, size=(width, band * slices))
    root = _with_meshes(scene, root)
    settings = scene.sdf
    settings.debug_mode = 'FIELD'
    settings.fold_constants = fold
    settings.probe_slices = slices
    settings.probe_min = (-extent,) * 3
    settings.probe_max = (extent,) * 3
    combined = render_passes(scene, tmp_path / "probe.exr")["Combined"]
    film = extract.film_of(scene)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    ctx = frame_context(extract.camera_of(depsgraph), film, settings_of(scene))
    points = probe_points(film, settings_of(scene)).reshape(-1, 3)
    shape = (film.height, film.width)
    surface = evaluate.surface(root, points, ctx)
    return {
        "gpu": {
            "distance": combined[..., 0],
            "material": combined[..., 1],
            "red": combined[..., 2],
        },
        "numpy": {
            "distance": evaluate.distance(root, points, ctx).reshape(shape),
            "material": surface["id"].reshape(shape),
            "red": surface["base_color"][:, 0].reshape(shape),
        },
    }


def glsl_probe(statements: str, size: tuple[int, int], samples=(0,)) -> np.ndarray:
    """The tracer's own GLSL functions run per pixel: `statements` replace the colour output
    of a sphere's program (they see `pixel` and write `out_color`), drawn by the standalone
    runner at `size` once per sample index. -> (len(samples), H, W, 4) colour."""
    import pytest

    pytest.importorskip("moderngl", reason="the standalone runner's development dependency")
    from dataclasses import replace

    from spheretracer.sdf_engine import codegen, shader, standalone
    from spheretracer.sdf_engine import frame as fr
    from spheretracer.sdf_engine.camera import Camera, Film
    from spheretracer.sdf_engine.ir import node

    runner = standalone.Runner()
    root = node("sphere")
    source = shader.assemble(codegen.generate(root, None), False, runner.local_params)
    fragment = source.fragment.replace("out_color = vec4(sum.radiance, sum.alpha);", statements)
    assert fragment != source.fragment
    compiled = runner.compile_source(replace(source, fragment=fragment))
    camera, film = Camera(tuple(tuple(r) for r in np.eye(4))), Film(*size)
    params = codegen.pack_params(root, fr.frame_context(camera, film, fr.Settings()))
    draws = []
    for k in samples:
        block = fr.pack(fr.Frame(camera, film, sample_index=k))
        draws.append(runner.render(compiled, block, params, *size)[0]["color"])
    return np.array(draws)


def _with_meshes(scene, root):
    """A tree with Mesh Object nodes gets a mesh for each (an ico sphere of radius 0.5: the
    IR's default grid cannot be built back into a mesh). -> the IR the render converts, for
    the numpy side; `root` itself for every other tree."""
    import bpy
    from spheretracer.node_tree.to_ir import convert
    from spheretracer.sdf_engine import registry
    from spheretracer.sdf_engine.blender import extract

    grids = [
        (n, p.name)
        for n in scene.sdf.node_tree.nodes
        if getattr(n, "sdf_op", None)
        for p in registry.get(n.sdf_op).params
        if p.type is registry.GRID
    ]
    if not grids:
        return root
    for shape, name in grids:
        bpy.ops.mesh.primitive_ico_sphere_add(radius=0.5, subdivisions=3)
        setattr(shape, name, bpy.context.active_object)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return convert(scene.sdf.node_tree, extract.scene_context_of(depsgraph)).root


def param_range(op, param) -> tuple[float, float]:
    """The range property tests draw a parameter from: the op's test range where it has one,
    else its declared range capped to sizes (3) or counts (12) that fit the test scenes."""
    from spheretracer.sdf_engine import registry

    if param.name in op.test_ranges:
        return op.test_ranges[param.name]
    cap = 12.0 if param.type is registry.INT else 3.0
    lo = max(param.min, -cap)
    return lo, min(param.max, lo + 2 * cap)


def make_group(name="Blob"):
    """A group: smooth union of its Shape input with a sphere whose radius is an input."""
    import bpy
    from spheretracer.node_tree.nodes import node_idname

    group = bpy.data.node_groups.new(name, "SDFNodeTree")
    group.interface.new_socket("Shape", in_out='INPUT', socket_type='SDFSocketShape')
    radius = group.interface.new_socket("Radius", in_out='INPUT', socket_type='NodeSocketFloat')
    radius.default_value = 0.4
    group.interface.new_socket("Shape", in_out='OUTPUT', socket_type='SDFSocketShape')
    inputs, outputs = group.nodes.new("NodeGroupInput"), group.nodes.new("NodeGroupOutput")
    blend = group.nodes.new(node_idname("smooth_union"))
    sphere = group.nodes.new(node_idname("sphere"))
    group.links.new(inputs.outputs[0], blend.inputs["a"])
    group.links.new(inputs.outputs[1], sphere.inputs["radius"])
    group.links.new(sphere.outputs["shape"], blend.inputs["b"])
    group.links.new(blend.outputs["shape"], outputs.inputs[0])
    return group


def add_group_node(tree, group):
    group_node = tree.nodes.new("SDFNodeGroup")
    group_node.node_tree = group
    group_node.sync_sockets()
    return group_node


def run_in_gpu_context(jobs):
    """Runs callables inside a real GPU context (RenderEngine.render of a test engine with
    bl_use_gpu_context) and returns their results: what the gpu module needs in background
    mode, for tests that compile or draw many programs in one go."""
    import bpy

    results: list = []

    class SDFTestGpuContext(bpy.types.RenderEngine):
        bl_idname = "SDF_TEST_GPU_CONTEXT"
        bl_label = "GPU context for tests"
        bl_use_gpu_context = True

        def render(self, depsgraph):
            for job in jobs:
                results.append(job())

    bpy.utils.register_class(SDFTestGpuContext)
    scene = bpy.context.scene
    previous = scene.render.engine
    if scene.camera is None:  # Blender renders nothing without one
        scene.camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
        scene.collection.objects.link(scene.camera)
    try:
        scene.render.engine = SDFTestGpuContext.bl_idname
        scene.render.resolution_x, scene.render.resolution_y = 4, 4
        bpy.ops.render.render()
    finally:
        scene.render.engine = previous
        bpy.utils.unregister_class(SDFTestGpuContext)
    return results


def random_params(op, draw):
    """Random values for every param of an op within its test ranges (hypothesis `draw`)."""
    from hypothesis import strategies as st
    from spheretracer.sdf_engine.registry import ParamType

    params = {}
    for p in op.params:
        lo, hi = param_range(op, p)
        if p.type.width == 3:
            params[p.name] = draw(st.tuples(*[st.floats(lo, hi)] * 3))
        elif p.type is ParamType.INT:
            params[p.name] = draw(st.integers(int(np.ceil(lo)), int(np.floor(hi))))
        elif p.type is ParamType.BOOL:
            params[p.name] = draw(st.booleans())
        elif p.type is ParamType.FLOAT:
            params[p.name] = draw(st.floats(lo, hi))
    return params


def point_scene(samples: int, integrator: str):
    """A small bright sphere 4 m ahead of a camera with a wide-open lens, on black (depth of
    field tests)."""
    import bpy
    from spheretracer.sdf_engine.ir import node

    root = node("material", node("sphere", radius=0.02), emission=(1, 1, 1), emission_strength=50.0)
    scene = new_scene(root, size=(160, 160), camera_location=(0.0, -4.0, 0.0))
    bpy.data.objects.remove(scene.objects["Sun"])
    set_world_color(scene, (0.0, 0.0, 0.0))
    scene.sdf.integrator = integrator
    scene.sdf.samples = samples
    scene.sdf.adaptive_threshold = 0.0
    camera = scene.camera.data
    camera.lens, camera.sensor_width, camera.sensor_fit = 50.0, 36.0, 'HORIZONTAL'
    camera.dof.use_dof = True
    camera.dof.aperture_fstop = 0.2
    return scene


def blur_radius_px(image) -> float:
    """The radius of a uniform disc with the image's energy-weighted second moment."""
    energy = image[..., :3].sum(axis=-1)
    h, w = energy.shape
    y, x = np.mgrid[0:h, 0:w] + 0.5
    total = energy.sum()
    cx, cy = (energy * x).sum() / total, (energy * y).sum() / total
    second = (energy * ((x - cx) ** 2 + (y - cy) ** 2)).sum() / total
    return math.sqrt(2.0 * second)  # a disc of radius R: <r^2> = R^2 / 2


def _curve_slot(rgb: bool) -> float:
    """A curve's table in the pool for every_shader_node: Blender's default curve of the node
    where bpy runs (what the material built from the graph reads back), else a bent one."""
    bpy = sys.modules.get("bpy")
    if bpy is None:
        from spheretracer.sdf_engine.shading.nodes.curves import TABLE, table_slot

        x = np.linspace(0.0, 1.0, TABLE)
        table = np.zeros((1, TABLE + 1, 4), np.float32)
        table[0, 0] = (0.0, 1.0, 1.0, 0.0)
        table[0, 1:, :3] = (x**1.5)[:, None]
        return table_slot(table, "curve")
    from spheretracer.node_tree import curves

    material = bpy.data.materials.get("Every Node Curves") or bpy.data.materials.new(
        "Every Node Curves"
    )
    if material.node_tree is None:
        material.use_nodes = True
    node = material.node_tree.nodes.new("ShaderNodeRGBCurve" if rgb else "ShaderNodeFloatCurve")
    slot = curves.slot_of(node, rgb)
    bpy.data.materials.remove(material)
    return slot


_TEXELS: list[bool] = []


def _texels_slot() -> float:
    """An image of the pool for every_shader_node's Image Texture: a Blender image where bpy
    runs (so the material built from the graph reads back the same slot), else its pixels."""
    rng = np.random.default_rng(3)
    pixels = rng.uniform(0.0, 1.0, (6, 9, 4)).astype(np.float32)
    pixels[..., 3] = rng.uniform(0.3, 1.0, (6, 9))
    bpy = sys.modules.get("bpy")
    if bpy is None:
        from spheretracer.sdf_engine.shading.images import POOL

        return float(POOL.add(("every node texels",), "texels", pixels, srgb=True, byte=True))
    from spheretracer.node_tree import images

    _TEXELS.append(True)
    image = bpy.data.images.get("Every Node Texels")
    if image is None:
        image = bpy.data.images.new("Every Node Texels", 9, 6, alpha=True)
        image.pixels.foreach_set(pixels.ravel())
        image.pack()
    return images.slot_of(image, print, "every_shader_node")


def every_shader_node():
    """A Blender material's graph (sdf_engine/shading) in which every shader node type takes
    part, each fed by the others: the programs' check of them all at once."""
    from spheretracer.sdf_engine.shading import GNode, Graph, Link, all_types
    from spheretracer.sdf_engine.shading.nodes.math import OP
    from spheretracer.sdf_engine.shading.nodes.vector_math import OP as VOP

    def k(node, output=0):
        return Link(node, output)

    # Voronoi's cell hash as the running Blender reads it (a probe goes through its nodes)
    bpy = sys.modules.get("bpy")
    pcg = int(bpy is None or bpy.app.version >= (5, 0))

    nodes = (
        GNode("texture_coordinate", (0,)),  # 0
        GNode("geometry"),  # 1
        GNode("value", (), (0.4,)),  # 2
        GNode("rgb", (), ((0.2, 0.5, 0.7),)),  # 3
        GNode("separate_xyz", (), (), (k(0, 3),)),  # 4
        GNode("math", (OP["MULTIPLY_ADD"], 0), (0, 0, 0.1), (k(4), k(2))),  # 5
        GNode("combine_xyz", (), (), (k(4, 1), k(5), k(2))),  # 6
        GNode("mix_float", (1,), (), (k(2), k(4, 2), k(5))),  # 7
        GNode("mix_vector", (1, 1), (), (None, k(0), k(6), k(1))),  # 8
        GNode("mix_color", (8, 1, 0), (), (k(7), k(3), k(8))),  # 9 (Overlay)
        GNode("checker_texture", (), (None, None, (0.9, 0.1, 0.3), 3.0), (None, k(9))),  # 10
        GNode("gradient_texture", (6,), (), (k(0, 3),)),  # 11 (Radial)
        GNode("invert", (), (), (k(11, 1), k(10))),  # 12
        GNode("rgb_to_bw", (), (), (k(12),)),  # 13
        GNode("gamma", (), (None, 2.2), (k(12),)),  # 14
        GNode("bright_contrast", (), (None, 0.1, 0.2), (k(14),)),  # 15
        GNode("clamp", (1,), (None, 0.8, 0.1), (k(13),)),  # 16
        GNode("map_range", (2, 1), (None, 0.0, 0.9, 0.2, 0.7, 4.0), (k(16),)),  # 17
        GNode("separate_color", (2,), (), (k(15),)),  # 18 (HSL)
        GNode("combine_color", (1,), (), (k(18, 2), k(18), k(17))),  # 19 (HSV)
        GNode(
            "principled_bsdf",
            (),
            (None, None, 0.4, 1.45, 0.5, 0.0, (1, 0.5, 0), 0.2),
            (k(19), k(26)),
        ),
        GNode("diffuse_bsdf", (), (), (k(27),)),  # 21
        GNode("glossy_bsdf", (), (), (k(10), k(13))),  # 22
        GNode("emission", (), (None, 0.5), (k(3),)),  # 23
        GNode("mix_shader", (), (), (k(13), k(20), k(21))),  # 24
        GNode("mix_shader", (), (0.3,), (None, k(24), k(22))),  # 25
        GNode(  # 26 (3D fBM, W unused)
            "noise_texture", (2, 3, 1), (None, 0.0, 4.0, 2.5, 0.5, 2.0, 0.0, 1.0, 0.2), (k(0, 3),)
        ),
        GNode(  # 27: three stops (Linear)
            "color_ramp",
            (3, 2, 0),
            (None, 0.1, (1, 0, 0), 1.0, 0.5, (0, 1, 0), 0.5, 0.9, (0, 0, 1), 1.0),
            (k(13),),
        ),
        GNode("vector_math", (VOP["CROSS_PRODUCT"],), (), (k(0, 3), k(8))),  # 28
        GNode("map_range_vector", (3, 1), (None, (-1, -1, -1)), (k(28),)),  # 29 (Smootherstep)
        GNode("vector_rotate", (0, 1), (None, None, None, 0.7), (k(29, 1),)),  # 30 (inverted)
        GNode("vector_math", (VOP["FLOOR"],), (), (k(30),)),  # 31 (a hash wants whole inputs)
        GNode("white_noise", (2,), (), (k(31),)),  # 32 (3D)
        GNode("wave_texture", (1, 0, 3, 2), (None, 3.0, 0.5), (k(30), None, k(32))),  # 33
        GNode("hue_saturation", (), (None, 0.8), (k(33, 1), None, None, None, k(33))),  # 34
        GNode("magic_texture", (3,), (None, 2.0, 1.2), (k(34),)),  # 35 (Depth 3)
        GNode("diffuse_bsdf", (), (), (k(35),)),  # 36
        GNode("mix_shader", (), (0.2,), (None, k(25), k(36))),  # 37
        GNode("voronoi_texture", (2, 0, 0, 0, pcg), (None, 3.0), (k(0, 3),)),  # 38 (3D F1)
        GNode("mapping", (0,), (None, (0.1, 0, 0), (0.3, 0.2, 0.1)), (k(38, 2),)),  # 39 (Point)
        GNode("brick_texture", (2, 3), (None,) * 10 + (0.4, 0.7), (k(39),)),  # 40
        GNode("glass_bsdf", (), (None, 0.2, 1.4), (k(40),)),  # 41
        GNode("fresnel", (), (1.45,)),  # 42 (the shading normal)
        GNode("layer_weight", (), (0.3,), (None, k(0, 3))),  # 43 (a linked normal)
        GNode("mix_shader", (), (), (k(42), k(37), k(41))),  # 44
        GNode("mix_shader", (), (), (k(43, 1), k(44), k(23))),  # 45
        # 46: Cubic, Box, Mirror, its Alpha used
        GNode("image_texture", (2, 1, 3, 1), (None, 0.3, _texels_slot()), (k(39),)),
        GNode("diffuse_bsdf", (), (), (k(46),)),  # 47
        GNode("rgb_curves", (), (0.8, None, _curve_slot(True)), (None, k(46))),  # 48
        GNode("float_curve", (), (None, None, _curve_slot(False)), (None, k(46, 1))),  # 49
        GNode("principled_bsdf", (), (), (k(48), None, k(49))),  # 50
        GNode("mix_shader", (), (0.3,), (None, k(47), k(50))),  # 51
        GNode("mix_shader", (), (), (k(46, 1), k(45), k(51))),  # 52: the surface, last
    )
    graph = Graph(nodes, ((-0.6, -0.6, -0.6), (0.6, 0.6, 0.6)), "Every Node")
    assert {n.type for n in graph.nodes} == {t.id for t in all_types()}
    return graph
