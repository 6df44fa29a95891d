"""Final renders through bpy.ops.render.render() on the real GPU path, compared with the numpy
reference tracer and with each other."""

import numpy as np
import pytest
from spheretracer.sdf_engine import ir, reference
from spheretracer.sdf_engine.blender import extract
from spheretracer.sdf_engine.blender.properties import settings_of
from spheretracer.sdf_engine.ir import node
from support import new_scene, render_passes, save_failure

VIEW = {"camera_location": (0.6, -7.5, 1.5), "camera_rotation": (1.45, 0.0, 0.08)}
SIMPLE = node(
    "union",
    node(
        "smooth_union",
        node("sphere", radius=0.8),
        node(
            "transform",
            node("box", half_size=(0.5, 0.3, 0.4)),
            location=(0.9, 0.0, 0.5),
            rotation=(0.3, 0.5, 0.2),
        ),
        k=0.3,
    ),
    node(
        "difference",
        node("plane", offset=-0.8),
        node("transform", node("torus"), location=(-1.2, 0.5, -0.8)),
    ),
)


def _compare_with_reference(scene, tmp_path, name, with_depth=True):
    """Hit mask (from depth, or from alpha over a transparent film) and depth vs numpy."""
    import bpy

    scene.view_layers[0].use_pass_z = with_depth
    scene.render.film_transparent = not with_depth
    scene.sdf.accelerate = False  # the reference is plain sphere tracing
    passes = render_passes(scene, tmp_path / f"{name}.exr")
    depsgraph = bpy.context.evaluated_depsgraph_get()
    expected = reference.trace(
        SIMPLE, extract.camera_of(depsgraph), extract.film_of(scene), settings_of(scene)
    )
    if with_depth:
        depth = passes["Depth"][..., 0]
        hit = depth < 1e9
    else:
        hit = passes["Combined"][..., 3] > 0.5
    agree = (hit == expected.hit).mean()
    evidence = {"combined": passes["Combined"], "ref_depth": expected.depth}
    if agree < 0.99:
        save_failure(name, evidence, ir.to_dict(SIMPLE))
    assert agree >= 0.99
    assert 0.1 < expected.hit.mean() < 0.95  # both hits and misses are compared
    if with_depth:
        both = hit & expected.hit
        rel = np.abs(depth[both] / expected.depth[both] - 1)
        if rel.max() > 1e-3:
            save_failure(name, {**evidence, "gpu_depth": depth}, ir.to_dict(SIMPLE))
        assert rel.max() <= 1e-3  # float32 on both sides, same algorithm: 1e-3 relative
    return passes


def test_hit_mask_and_depth_match_the_numpy_reference(tmp_path):
    scene = new_scene(SIMPLE, size=(64, 36), **VIEW)
    passes = _compare_with_reference(scene, tmp_path, "hit_mask")
    combined = passes["Combined"]
    assert combined.shape == (36, 64, 4)
    assert combined[..., :3].std() > 0.02, "an image of one flat colour is not a render"


@pytest.mark.parametrize(
    "camera", ["ortho", "shift_and_portrait_fit", "pixel_aspect", "percentage"]
)
def test_camera_settings_match_the_reference(tmp_path, camera):
    scene = new_scene(SIMPLE, size=(60, 40), **VIEW)
    cam = scene.camera.data
    if camera == "ortho":
        cam.type, cam.ortho_scale = 'ORTHO', 7.0
        scene.camera.rotation_euler.x = 1.5708  # level: parallel rays that look down all hit
        scene.camera.location.z = 0.3  # the lower rows start below the floor: hits at t = 0
    elif camera == "shift_and_portrait_fit":
        cam.shift_x, cam.shift_y, cam.sensor_fit = 0.2, -0.1, 'VERTICAL'
        scene.render.resolution_x, scene.render.resolution_y = 36, 64
    elif camera == "pixel_aspect":
        scene.render.pixel_aspect_x = 2.0
    else:
        scene.render.resolution_x, scene.render.resolution_y = 120, 80
        scene.render.resolution_percentage = 50
    # why: Blender 5.0 cannot write a multilayer EXR with non-square pixels ("Conflicting
    # attributes ... pixelAspectRatio"), so that case compares the alpha mask only.
    _compare_with_reference(
        scene, tmp_path, f"camera_{camera}", with_depth=camera != "pixel_aspect"
    )


@pytest.mark.parametrize("samples", [1, 4])
def test_tiles_do_not_change_the_image(tmp_path, samples):
    scene = new_scene(SIMPLE, size=(70, 45), **VIEW)
    scene.sdf.samples = samples  # 4: adaptive, whose mask must see across tile borders
    scene.sdf.tile_size = 512
    whole = render_passes(scene, tmp_path / "whole.exr")["Combined"]
    scene.sdf.tile_size = 16  # 5 x 3 tiles, the last ones partial
    tiled = render_passes(scene, tmp_path / "tiled.exr")["Combined"]
    assert np.array_equal(whole, tiled)


def test_light_shadows_and_reflections_each_change_the_image(tmp_path):
    scene = new_scene(SIMPLE, size=(64, 36), **VIEW)
    lit = render_passes(scene, tmp_path / "lit.exr")["Combined"][..., :3]
    scene.sdf.shadows = False
    unshadowed = render_passes(scene, tmp_path / "unshadowed.exr")["Combined"][..., :3]
    assert unshadowed.mean() > lit.mean() * 1.02  # shadow rays darken occluded areas
    scene.sdf.shadows = True
    scene.objects["Sun"].data.energy = 0.0
    dark = render_passes(scene, tmp_path / "dark.exr")["Combined"][..., :3]
    assert lit.mean() > 2 * dark.mean()  # the sun, not the world, lights most of the frame
    assert dark.mean() > 0.0  # the world colour still lights and shows


def test_film_transparent_leaves_the_background_empty(tmp_path):
    scene = new_scene(SIMPLE, size=(64, 36), **VIEW)
    scene.render.film_transparent = True
    scene.view_layers[0].use_pass_z = True
    passes = render_passes(scene, tmp_path / "transparent.exr")
    background = passes["Depth"][..., 0] > 1e9
    assert background.any()
    assert np.all(passes["Combined"][background] == 0.0)
    alpha = passes["Combined"][~background][..., 3]
    assert np.all(alpha > 0.0) and (alpha == 1.0).mean() > 0.8  # edges blend with samples


@pytest.mark.parametrize("threshold", [0.0, 0.02])
def test_a_fractal_at_many_samples_is_as_bright_as_at_a_few(tmp_path, threshold):
    """llvmpipe ends every loop of a pixel once all of them have run 65535 iterations: a
    sponge's pixel passes that near 64 samples, and drawn in one go it came out 35% dark at 256.
    So many samples are drawn a range at a time (frame.draws), which must add up to the same
    averages and leave the first sample's passes as they are."""
    sponge = node("material", node("menger", iterations=10), base_color=(0.9, 0.72, 0.5))
    scene = new_scene(sponge, size=(48, 27), camera_location=(0.0, -3.2, 0.0))
    scene.sdf.accelerate = False  # (exact hits: the most steps a pixel)
    scene.sdf.adaptive_threshold = threshold
    layer = scene.view_layers[0]
    layer.use_pass_z = layer.use_pass_normal = layer.use_pass_ambient_occlusion = True
    images = {}
    for samples in (16, 160):
        scene.sdf.samples = samples
        images[samples] = render_passes(scene, tmp_path / f"{samples}.exr")
    few, many = images[16], images[160]
    assert few["Combined"][..., :3].mean() > 0.1  # (a lit sponge)
    for name in ("Combined", "Ambient Occlusion"):
        ratio = many[name].mean() / few[name].mean()
        assert abs(ratio - 1.0) < 0.01, (name, ratio)
    for name in ("Depth", "Normal"):
        assert np.array_equal(many[name], few[name]), name
