"""Files: a saved .blend renders the same after reloading; the demo writes its three files; the
packed extension installs the way Blender installs it and renders a saved file."""

import os
import subprocess
import sys
import textwrap

import bpy
import numpy as np
import pytest
from spheretracer.sdf_engine.ir import node
from support import CURRENT_NAMES, ROOT, new_scene, read_exr, render_passes


def test_save_reload_render_gives_the_same_image(tmp_path):
    scene = new_scene(
        node(
            "smooth_union",
            node("sphere"),
            node("transform", node("torus"), location=(0.6, 0, 0)),
            k=0.2,
        ),
        size=(48, 32),
    )
    before = render_passes(scene, tmp_path / "before.exr")["Combined"]
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "scene.blend"))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=str(tmp_path / "scene.blend"))
    scene = bpy.context.scene
    assert scene.sdf.node_tree is not None and scene.sdf.node_tree.name == "Scene"
    after = render_passes(scene, tmp_path / "after.exr")["Combined"]
    assert before[..., :3].std() > 0.01
    assert np.array_equal(before, after)


def _run(code: str, env_extra: dict, cwd) -> subprocess.CompletedProcess:
    env = dict(os.environ, **env_extra)
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=300,
    )


def test_make_demo_writes_png_exr_and_blend(tmp_path):
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "tools" / "render_demo.py"),
            "--output",
            str(tmp_path),
            "--percentage",
            "25",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert "320x180 rendered in" in done.stdout
    for name in ("demo.png", "demo.exr", "demo.blend"):
        assert (tmp_path / name).stat().st_size > 1000
    passes = read_exr(tmp_path / "demo.exr")
    from spheretracer.sdf_engine.blender.passes import PASSES

    # demo.exr carries every pass (read under 5.0's names, as the tests name them)
    assert {CURRENT_NAMES.get(spec.name, spec.name) for spec in PASSES} == set(passes)
    combined = passes["Combined"][..., :3]
    assert combined.mean() > 0.05 and combined.std() > 0.05  # lit, varied, not black
    assert (
        len(np.unique(passes["Material Index"])) >= 5
    )  # the demo's bodies have their own materials


def test_the_packed_extension_installs_and_renders_a_saved_file(tmp_path):
    from package import build

    archive = build(tmp_path / "dist")
    user = tmp_path / "user"  # why: Blender's user resources for this test only
    demo = tmp_path / "demo"
    made = subprocess.run(
        [
            sys.executable,
            str(ROOT / "tools" / "render_demo.py"),
            "--output",
            str(demo),
            "--percentage",
            "10",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert made.returncode == 0, made.stderr[-3000:]
    done = _run(
        f"""
        import bpy, addon_utils
        result = bpy.ops.extensions.package_install_files(
            filepath={str(archive)!r}, repo='user_default', enable_on_install=True)
        assert result == {{'FINISHED'}}, result
        assert 'bl_ext.user_default.spheretracer' in bpy.context.preferences.addons
        bpy.ops.wm.save_userpref()
        # What `blender -b demo.blend -f 1` does: open the file, render frame 1 as an
        # animation frame, and write it under the numbered output path.
        bpy.ops.wm.open_mainfile(filepath={str(demo / "demo.blend")!r})
        scene = bpy.context.scene
        scene.frame_start = scene.frame_end = 1
        scene.render.filepath = {str(tmp_path / "frame_")!r}
        bpy.ops.render.render(animation=True)
        import os, sys
        sys.stdout.flush()
        os._exit(0)  # why: bpy 4.5 can hang in its exit-time cleanup after GPU rendering
        """,
        {"BLENDER_USER_RESOURCES": str(user)},
        tmp_path,
    )
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
    assert (
        user / "extensions" / "user_default" / "spheretracer" / "blender_manifest.toml"
    ).exists()
    frame = tmp_path / "frame_0001.png"
    assert frame.stat().st_size > 1000
    import OpenImageIO as oiio

    pixels = oiio.ImageBuf(str(frame)).get_pixels(oiio.FLOAT)
    assert pixels[..., :3].std() > 0.05


def test_a_file_saved_by_an_earlier_version_renders(tmp_path):
    import shutil

    copy = tmp_path / "scene_v1.blend"
    shutil.copy(ROOT / "tests" / "blender" / "fixtures" / "scene_v1.blend", copy)
    bpy.ops.wm.open_mainfile(filepath=str(copy))
    combined = render_passes(bpy.context.scene, tmp_path / "v1.exr")["Combined"]
    assert combined[..., :3].std() > 0.02


def test_an_animation_render_follows_the_keyframes_of_the_tree_and_the_world(tmp_path):
    """What `blender -b file.blend -a` does: each frame renders the node values and the world
    colour keyed for it. (A render's depsgraph does not write animation back to the original
    tree and world, which the engine read: every frame rendered the first's.)"""
    scene = new_scene(node("transform", node("material", node("sphere", radius=0.3))))
    scene.camera.data.type, scene.camera.data.ortho_scale = 'ORTHO', 4.0  # (16 px a metre)
    moved = next(n for n in scene.sdf.node_tree.nodes if getattr(n, "sdf_op", "") == "transform")
    world = scene.world  # (4.5's new world has no nodes: its colour is the background)
    nodes = getattr(world, "node_tree", None)
    sky, key = (
        (nodes.nodes["Background"].inputs["Color"], "default_value") if nodes else (world, "color")
    )
    for frame, x, grey in ((1, -1.0, 0.1), (3, 1.0, 0.5)):
        moved.inputs["location"].default_value[0] = x
        moved.inputs["location"].keyframe_insert("default_value", index=0, frame=frame)
        setattr(sky, key, (grey, grey, grey, 1.0)[: len(getattr(sky, key))])
        sky.keyframe_insert(key, frame=frame)
    scene.frame_start, scene.frame_end = 1, 3
    scene.frame_set(1)
    scene.view_layers[0].use_pass_z = True
    from spheretracer.sdf_engine.blender.image_formats import use_multilayer_exr

    use_multilayer_exr(scene.render.image_settings)
    scene.render.filepath = str(tmp_path / "frame_")
    bpy.ops.render.render(animation=True)
    centres, skies = [], []
    for frame in (1, 2, 3):
        passes = read_exr(tmp_path / f"frame_{frame:04d}.exr")
        body = passes["Depth"][..., 0] < 1e9
        column = body.sum(axis=0)
        centres.append(float((column * np.arange(len(column))).sum() / column.sum()))
        skies.append(float(passes["Combined"][~body][:, 0].mean()))
    assert np.all(np.diff(centres) > 10.0), centres  # 1 m a frame (Bezier keys, symmetric)
    assert skies[0] == pytest.approx(0.1, rel=0.01) and skies[2] == pytest.approx(0.5, rel=0.01)
    assert 0.2 < skies[1] < 0.4, skies
