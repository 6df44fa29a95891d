"""Bad input renders or fails clearly; names from the file never reach generated code; the same
frame renders the same, in any order."""

import re

import bpy
import numpy as np
import pytest
from spheretracer.node_tree.nodes import node_idname
from spheretracer.node_tree.to_ir import convert
from spheretracer.sdf_engine import codegen
from spheretracer.sdf_engine.blender.extract import scene_context_of
from spheretracer.sdf_engine.ir import node
from support import ROOT, new_scene, render_passes

VIEW = {"camera_location": (0.0, -6.0, 1.0), "camera_rotation": (1.45, 0.0, 0.0)}
HOSTILE = [
    '*/ } void main(){ discard; }',
    "#define sdSphere 0",
    "\\\n#version 110",
    "\" ); drop",
    "F.march.x = 0.0;",
]


def test_hostile_names_never_reach_the_generated_glsl(tmp_path):
    root = node("union", node("material", node("sphere")), node("transform", node("box")))
    scene = new_scene(root, **VIEW)
    tree = scene.sdf.node_tree
    for hostile, item in zip(HOSTILE * 3, list(tree.nodes), strict=False):
        item.name = hostile
        item.label = hostile
    tree.name = HOSTILE[0]
    scene.camera.name = HOSTILE[1]
    scene.objects["Sun"].name = HOSTILE[2]
    bpy.data.materials.new(HOSTILE[3])
    source = codegen.generate(convert(tree).root).source
    for hostile in HOSTILE:
        assert hostile not in source
    for name in (n.name for n in tree.nodes):
        assert name not in source
    combined = render_passes(scene, tmp_path / "hostile.exr")["Combined"]
    assert combined[..., :3].std() > 0.01  # and it renders as usual


def test_no_eval_or_exec_anywhere_in_the_add_on():
    pattern = re.compile(r"\b(eval|exec)\s*\(")
    for path in list((ROOT / "sdf_engine").rglob("*.py")) + list(
        (ROOT / "node_tree").rglob("*.py")
    ):
        assert not pattern.search(path.read_text()), path


def test_an_iteration_count_above_its_cap_is_clamped_with_a_warning():
    scene = new_scene(node("menger", iterations=15), **VIEW)
    menger = next(n for n in scene.sdf.node_tree.nodes if n.bl_idname == node_idname("menger"))
    menger.inputs["iterations"].default_value = 1_000_000
    conversion = convert(
        scene.sdf.node_tree, scene_context_of(bpy.context.evaluated_depsgraph_get())
    )
    assert conversion.root.params["iterations"] == 15
    assert any("Iterations was clamped to 0 to 15" in w for w in conversion.warnings)


def test_the_camera_inside_a_body_renders_without_hanging(tmp_path):
    scene = new_scene(node("sphere", radius=20.0), **VIEW)
    passes = render_passes(scene, tmp_path / "inside.exr")
    assert np.isfinite(passes["Combined"]).all()  # every ray starts inside: it hits at once


def test_a_light_with_zero_power_leaves_only_the_world_light(tmp_path):
    scene = new_scene(node("union", node("sphere"), node("plane", offset=-1)), **VIEW)
    scene.objects["Sun"].data.energy = 0.0
    dark = render_passes(scene, tmp_path / "dark.exr")["Combined"][..., :3]
    assert np.isfinite(dark).all() and 0.0 < dark.mean() < 0.15


def test_a_frame_too_small_to_have_pixels_is_an_error(tmp_path):
    scene = new_scene(node("sphere"), size=(4, 4), **VIEW)
    scene.render.resolution_percentage = 1  # 4 * 1% rounds to no pixels
    # Blender stops it first ("Image too small"); the engine checks too, for other callers.
    with pytest.raises(RuntimeError, match="Image too small|resolution above zero"):
        bpy.ops.render.render()


def _animated_scene():
    """A sphere whose radius follows the frame through a Time node."""
    scene = new_scene(
        node("union", node("sphere"), node("plane", offset=-1.0)), size=(40, 24), **VIEW
    )
    tree = scene.sdf.node_tree
    time = tree.nodes.new(node_idname("time"))
    sphere = next(n for n in tree.nodes if n.bl_idname == node_idname("sphere"))
    tree.links.new(time.outputs["seconds"], sphere.inputs["radius"])
    scene.render.fps = 4
    return scene


def test_frames_rendered_out_of_order_equal_frames_rendered_in_order(tmp_path):
    scene = _animated_scene()
    in_order, out_of_order = {}, {}
    for frame in (1, 2, 3):
        scene.frame_set(frame)
        in_order[frame] = render_passes(scene, tmp_path / f"a{frame}.exr")["Combined"]
    for frame in (3, 1, 2):
        scene.frame_set(frame)
        out_of_order[frame] = render_passes(scene, tmp_path / f"b{frame}.exr")["Combined"]
    assert not np.array_equal(in_order[1], in_order[3])  # the animation changes the image
    for frame in (1, 2, 3):
        assert np.array_equal(in_order[frame], out_of_order[frame])


def test_a_cancelled_render_stops_after_the_tile_in_progress():
    # Escape in the UI and test_break() headless both make the per-tile callback return False;
    # Blender gives no way to press Escape headless, so the callback stands in for it here.
    from spheretracer.sdf_engine import frame
    from spheretracer.sdf_engine.blender import gpu_runtime
    from spheretracer.sdf_engine.camera import Camera, Film
    from support import run_in_gpu_context

    root = node("sphere")
    film = Film(256, 256)
    camera = Camera(((1, 0, 0, 0), (0, 0, -1, -5), (0, 1, 0, 0), (0, 0, 0, 1)))
    f = frame.Frame(camera, film, frame.Settings(samples=4))  # adaptive: two passes a tile
    seen = []

    def job():
        compiled = gpu_runtime.CompiledShader(codegen.generate(root))
        gpu_runtime.draw_tiles(
            compiled,
            f,
            codegen.pack_params(root),
            64,
            lambda tile, images: seen.append(tile) or len(seen) < 2,
        )
        return len(list(gpu_runtime.tiles(256, 256, 64)))

    (total,) = run_in_gpu_context([job])
    assert total == 16 and len(seen) == 2  # stopped right after the tile that saw the request


def test_a_16384_square_frame_renders_in_tiles_with_bounded_memory():
    # About 90 s on llvmpipe. Blender itself holds the 4.3 GB float result; tiling keeps what the
    # engine adds to a few tiles' worth (a whole-frame read-back of five targets would be 21 GB).
    import resource

    scene = new_scene(
        node("sphere", radius=1.0),
        size=(16384, 16384),
        camera_location=(0, -6, 0),
        camera_rotation=(1.5708, 0, 0),
    )
    scene.sdf.shadows, scene.sdf.ao_strength = False, 0.0
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    bpy.ops.render.render()
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    result_bytes = 16384 * 16384 * 4 * 4  # Blender's RGBA float Combined pass
    assert peak - before < 1.25 * result_bytes
