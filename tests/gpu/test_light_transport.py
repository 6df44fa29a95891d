"""The Path Tracing integrator (issue 15): energy (white furnaces), depth of field against the
thin-lens formula, progressive final renders (determinism, the time limit) and the denoiser's
passes; against Cycles on scenes that mesh exactly."""

import math
import sys

import bpy
import numpy as np
import pytest
from spheretracer.sdf_engine.ir import node
from support import (
    ROOT,
    blur_radius_px,
    glsl_probe,
    new_scene,
    point_scene,
    render_passes,
    set_world_color,
)

sys.path.insert(0, str(ROOT))
from bench import light_scenes  # noqa: E402


def _furnace(material: dict, size=(40, 40)):
    """A sphere filling the middle of the frame under a uniform world of 1 and no lights."""
    root = node("material", node("sphere", radius=1.0), **material)
    scene = new_scene(root, size=size, camera_location=(0.0, -4.0, 0.0))
    bpy.data.objects.remove(scene.objects["Sun"])
    set_world_color(scene, (1.0, 1.0, 1.0))
    scene.sdf.integrator = 'PATH'
    scene.sdf.samples = 64
    return scene


def _sphere_mean(passes) -> float:
    on = passes["Depth"][..., 0] < 1e9
    assert on.mean() > 0.2
    return float(passes["Combined"][..., :3][on].mean())


@pytest.mark.parametrize("bounces", [0, 1, 4])
def test_white_furnace_a_diffuse_sphere_of_albedo_one_renders_one(bounces, tmp_path):
    scene = _furnace({"base_color": (1.0, 1.0, 1.0), "roughness": 1.0, "specular": 0.0})
    scene.sdf.max_bounces = bounces
    scene.view_layers[0].use_pass_z = True
    mean = _sphere_mean(render_passes(scene, tmp_path / "furnace.exr"))
    assert abs(mean - 1.0) < 0.01, mean


def test_white_furnace_energy_never_grows_with_roughness(tmp_path):
    means = []
    for roughness in (0.05, 0.35, 0.65, 1.0):
        scene = _furnace({"base_color": (1.0, 1.0, 1.0), "metallic": 1.0, "roughness": roughness})
        scene.view_layers[0].use_pass_z = True
        means.append(_sphere_mean(render_passes(scene, tmp_path / f"{roughness}.exr")))
    assert all(m <= 1.005 for m in means), means
    assert all(b <= a + 0.005 for a, b in zip(means, means[1:], strict=False)), means
    assert means[0] > 0.97, means  # a near-mirror conductor of reflectance 1 keeps it all


def test_white_furnace_clear_glass_keeps_the_light(tmp_path):
    glass = {"base_color": (1.0, 1.0, 1.0), "roughness": 0.0, "transmission": 1.0, "ior": 1.5}
    scene = _furnace(glass)
    scene.view_layers[0].use_pass_z = True
    mean = _sphere_mean(render_passes(scene, tmp_path / "glass.exr"))
    assert 0.96 < mean <= 1.005, mean


def _thin_lens_radius_px(scene, subject: float, focus: float) -> float:
    """Half the circle of confusion of a point at `subject`, by the thin-lens formula
    c = A |S2 - S1| / S2 * f / (S1 - f), on a sensor of the camera's width in pixels."""
    camera = scene.camera.data
    f = camera.lens * 1e-3
    aperture = f / camera.dof.aperture_fstop
    c = aperture * abs(subject - focus) / subject * f / (focus - f)
    return 0.5 * c / (camera.sensor_width * 1e-3 / scene.render.resolution_x)


@pytest.mark.parametrize("integrator", ['DIRECT', 'PATH'])
def test_depth_of_field_blurs_a_point_as_the_thin_lens_formula_says(integrator, tmp_path):
    scene = point_scene(256, integrator)
    scene.camera.data.dof.focus_distance = 2.0
    blurred = render_passes(scene, tmp_path / "blur.exr")["Combined"]
    measured = blur_radius_px(blurred)
    expected = _thin_lens_radius_px(scene, 4.0, 2.0)
    assert expected > 6.0  # a disc many pixels wide, so the measure means something
    assert abs(measured / expected - 1.0) < 0.05, (measured, expected)
    # focused on the point (here through a focus object), it is sharp again
    target = bpy.data.objects.new("Target", None)
    target.location = (0.3, 0.0, 0.2)  # 4 m along the view axis, off it sideways
    scene.collection.objects.link(target)
    scene.camera.data.dof.focus_object = target
    sharp = render_passes(scene, tmp_path / "sharp.exr")["Combined"]
    assert blur_radius_px(sharp) < 0.25 * measured


def test_path_traced_frames_are_identical_render_to_render(tmp_path):
    scene = light_scenes.build("outdoor", (48, 27))
    scene.sdf.samples = 8
    first = render_passes(scene, tmp_path / "a.exr")["Combined"]
    second = render_passes(scene, tmp_path / "b.exr")["Combined"]
    assert first[..., :3].mean() > 0.05
    assert np.array_equal(first, second)


def test_the_time_limit_ends_a_render_early(tmp_path):
    scene = light_scenes.build("outdoor", (48, 27))
    scene.sdf.samples = 100000
    scene.sdf.time_limit = 1.0
    started = __import__("time").perf_counter()
    image = render_passes(scene, tmp_path / "limited.exr")["Combined"]
    took = __import__("time").perf_counter() - started
    assert took < 20.0
    assert image[..., :3].mean() > 0.05  # what it had sampled, averaged: not black


def test_denoising_passes_hold_the_albedo_and_the_normal(tmp_path):
    root = node("material", node("sphere", radius=1.0), base_color=(0.2, 0.5, 0.7))
    scene = new_scene(root, size=(32, 32), camera_location=(0.0, -4.0, 0.0))
    scene.sdf.integrator = 'PATH'
    scene.view_layers[0].sdf.use_pass_denoising = True
    passes = render_passes(scene, tmp_path / "denoise.exr")
    albedo, normal = passes["Denoising Albedo"], passes["Denoising Normal"]
    centre = albedo[16, 16]
    assert np.allclose(centre, (0.2, 0.5, 0.7), atol=1e-4)
    assert np.allclose(normal[16, 16], (0.0, -1.0, 0.0), atol=0.05)  # facing the camera


def _against_cycles(name: str, size, samples: int, tmp_path):
    """Our path-traced render and Cycles' of a light_scenes scene, and our material index."""
    scene = light_scenes.build(name, size)
    scene.sdf.samples = samples
    scene.view_layers[0].use_pass_material_index = True
    ours = render_passes(scene, tmp_path / "ours.exr")
    light_scenes.use_cycles(scene, samples)
    theirs = render_passes(scene, tmp_path / "cycles.exr")["Combined"]
    return ours["Combined"], theirs, ours["Material Index"][..., 0]


def test_outdoor_light_matches_cycles_in_the_light_and_in_the_shade(tmp_path):
    ours, theirs, _ = _against_cycles("outdoor", (96, 54), 64, tmp_path)
    lum = lambda image: image[..., :3].mean(axis=-1)  # noqa: E731
    assert abs(lum(ours).mean() / lum(theirs).mean() - 1.0) < 0.02
    shade = lum(theirs) < np.percentile(lum(theirs), 22)  # shadows, faces away from the sun
    assert abs(lum(ours)[shade].mean() / lum(theirs)[shade].mean() - 1.0) < 0.05
    # the floor's red bleeding: the sphere's shadow is redder than grey in both
    red = lambda image: image[..., 0][shade].mean() / image[..., 2][shade].mean()  # noqa: E731
    assert abs(red(ours) / red(theirs) - 1.0) < 0.08
    assert light_scenes.psnr(ours, theirs) > 25.0


def test_a_glass_sphere_refracts_the_checker_floor_as_cycles_does(tmp_path):
    ours, theirs, index = _against_cycles("glass", (96, 54), 64, tmp_path)
    assert abs(ours[..., :3].mean() / theirs[..., :3].mean() - 1.0) < 0.07
    # within the sphere (the material in the middle of the frame): the floor seen through
    # it, upside down
    sphere = index == index[index.shape[0] // 2, index.shape[1] // 2]
    assert 0.03 < sphere.mean() < 0.3
    inside = lambda image: image[sphere][..., :3]  # noqa: E731
    if bpy.app.version < (5, 0, 0):
        # Cycles 4.5 refracts this checker into another pattern than Cycles 5.0 does (the
        # floor around it agrees); ours matches 5.0's (correlation 0.995), so only 5.0 judges
        pytest.skip("the refracted pattern is compared with Cycles 5.0's")
    assert light_scenes.psnr(inside(ours), inside(theirs)) > 20.0
    # with no refraction (IOR 1) the pattern would be another
    assert np.corrcoef(inside(ours).ravel(), inside(theirs).ravel())[0, 1] > 0.8


def test_sample_sequences_are_stratified_per_pixel_and_differ_between_pixels():
    """The numbers sdf_random2 gives a pixel over 64 samples: one in each 1/64 of [0, 1) in
    every dimension (Sobol points are (0, m, 2)-nets), shuffled differently per pixel."""
    probe = (
        "sdf_begin_sample(pixel, int(F.sampling.w));"
        "out_color = vec4(sdf_random2(), sdf_random2());"
    )
    values = glsl_probe(probe, (8, 8), range(64))  # (sample, y, x, dimension)
    cells = np.floor(values * 64).astype(int)
    for y, x, d in np.ndindex(8, 8, 4):
        assert len(set(cells[:, y, x, d])) == 64  # every cell once
    assert len({tuple(values[0, y, x]) for y, x in np.ndindex(8, 8)}) == 64  # no two pixels alike
    assert abs(np.corrcoef(values[..., 0].ravel(), values[..., 2].ravel())[0, 1]) < 0.05


def _moving_scene(what: str):
    """A ball of radius 0.3 before an orthographic camera 4 m wide (32 px a metre), moved by
    an Empty through Object Info (or the camera moves), 2 m a frame along X. "points": a
    column of 20 small balls on the vertices of a moving object (Instance on Points); "join":
    20 such balls, each in a Transform whose Location is animated (the Join makes them a
    group, whose values live in the data texture, and the tree's own animation moves them)."""
    from spheretracer.node_tree.nodes import node_idname
    from spheretracer.sdf_engine.points import Points

    ball = node("material", node("sphere", radius=0.15 if what in ("points", "join") else 0.3))
    heights = np.linspace(-1.8, 1.8, 20)
    if what == "points":
        matrices = np.tile(np.eye(4), (len(heights), 1, 1))
        matrices[:, 2, 3] = heights
        root = node("instance_on_points", ball, points=Points(matrices))
    elif what == "join":
        root = node("join", *(node("transform", ball, location=(0.0, 0.0, z)) for z in heights))
    else:
        root = ball
    scene = new_scene(root, size=(128, 64))
    scene.camera.data.type, scene.camera.data.ortho_scale = 'ORTHO', 4.0
    scene.render.film_transparent = True
    scene.sdf.samples = 64
    scene.sdf.adaptive_threshold = 0.0
    mover = scene.camera
    if what == "points":
        mover = next(o for o in scene.objects if o.type == 'MESH')
    if what == "object":
        tree = scene.sdf.node_tree
        mover = bpy.data.objects.new("Mover", None)
        scene.collection.objects.link(mover)
        info = tree.nodes.new(node_idname("object_info"))
        info.object = mover
        moved = tree.nodes.new(node_idname("object_transform"))
        output = tree.nodes["Scene Output"]
        tree.links.new(output.inputs[0].links[0].from_socket, moved.inputs["shape"])
        tree.links.new(info.outputs["matrix"], moved.inputs["matrix"])
        tree.links.new(moved.outputs["shape"], output.inputs[0])
    if what == "join":
        tree = scene.sdf.node_tree
        for socket in (n.inputs["location"] for n in tree.nodes if n.sdf_op == "transform"):
            for frame, x in ((1, -2.0), (3, 2.0)):
                socket.default_value[0] = x
                socket.keyframe_insert("default_value", index=0, frame=frame)
        mover = tree
    else:
        for frame, x in ((1, -2.0), (3, 2.0)):
            mover.location.x = x
            mover.keyframe_insert("location", index=0, frame=frame)
    for curve in _fcurves(mover):
        for key in curve.keyframe_points:
            key.interpolation = 'LINEAR'
    scene.frame_set(2)
    return scene


def _fcurves(obj):
    """An object's animation curves: in its action's slot (layered actions, 4.4 on), else
    the action's own."""
    animation = obj.animation_data
    slot = getattr(animation, "action_slot", None)
    if slot is not None and getattr(animation.action, "layers", None):
        from bpy_extras import anim_utils

        return anim_utils.action_get_channelbag_for_slot(animation.action, slot).fcurves
    return animation.action.fcurves


def _spread_px(alpha) -> tuple[float, float]:
    """Coverage in pixels and the variance of its horizontal position."""
    x = np.arange(alpha.shape[1]) + 0.5
    column = alpha.sum(axis=0)
    mean = (column * x).sum() / column.sum()
    return float(column.sum()), float((column * (x - mean) ** 2).sum() / column.sum())


@pytest.mark.parametrize("what", ["object", "camera", "points", "join"])
@pytest.mark.parametrize("integrator", ['DIRECT', 'PATH'])
def test_motion_blur_smears_a_moving_body_over_its_travel_in_the_shutter(
    what, integrator, tmp_path
):
    """(Before, the bodies of a group (joins.py), whose values are in the data texture, held
    still at the shutter's open and lost two thirds of their coverage.)"""
    scene = _moving_scene(what)
    scene.sdf.integrator = integrator
    _assert_smeared_over_its_travel(scene, tmp_path)


def test_motion_blur_of_a_block_read_from_the_data_texture(tmp_path, monkeypatch):
    """A tree too large for the uniform block reads its values from the data texture, which
    then holds both times' blocks (it held the bodies still before, with a warning)."""
    from spheretracer.sdf_engine import codegen

    monkeypatch.setattr(codegen.layout, "MAX_UNIFORM_SLOTS", 4)
    _assert_smeared_over_its_travel(_moving_scene("object"), tmp_path)


def _assert_smeared_over_its_travel(scene, tmp_path):
    still = render_passes(scene, tmp_path / "still.exr")["Combined"][..., 3]
    scene.render.use_motion_blur = True
    scene.render.motion_blur_shutter = 0.5  # centred on frame 2: x from -0.5 m to +0.5 m
    blurred = render_passes(scene, tmp_path / "blurred.exr")["Combined"][..., 3]
    area, variance = _spread_px(still)
    blurred_area, blurred_variance = _spread_px(blurred)
    assert area > 50
    assert abs(blurred_area / area - 1.0) < 0.05  # the ball's coverage, spread out
    # a box of width w adds w^2 / 12 to the variance: the travel, 1 m = 32 px
    travel = math.sqrt(12.0 * (blurred_variance - variance))
    assert abs(travel / 32.0 - 1.0) < 0.05, travel
    assert 0.1 < blurred.max() < 0.9  # no pixel is covered all the time


def test_denoise_brings_a_few_samples_close_to_many(tmp_path):
    scene = light_scenes.build("outdoor", (96, 54))
    scene.sdf.samples = 256
    reference = render_passes(scene, tmp_path / "reference.exr")["Combined"]
    scene.sdf.samples = 8
    noisy = render_passes(scene, tmp_path / "noisy.exr")["Combined"]
    scene.sdf.use_denoising = True
    scene.view_layers[0].use_pass_z = True  # the other passes are written again, unharmed
    passes = render_passes(scene, tmp_path / "clean.exr")
    clean = passes["Combined"]
    assert (passes["Depth"][..., 0] < 1e9).mean() > 0.5
    gain = light_scenes.psnr(clean, reference) - light_scenes.psnr(noisy, reference)
    assert gain > 3.0, gain
    assert abs(clean[..., :3].mean() / reference[..., :3].mean() - 1.0) < 0.02
    assert np.array_equal(clean[..., 3], noisy[..., 3])  # alpha untouched


def test_adaptive_sampling_stops_pixels_whose_noise_is_below_the_threshold(tmp_path):
    scene = light_scenes.build("outdoor", (48, 27))
    scene.sdf.noise_threshold = 0.0
    scene.sdf.samples = 32
    thirty_two = render_passes(scene, tmp_path / "32.exr")["Combined"]
    scene.sdf.samples = 256
    full = render_passes(scene, tmp_path / "full.exr")["Combined"]
    # a threshold nothing is above: every pixel stops at the second check, 32 samples
    scene.sdf.noise_threshold = 1.0
    stopped = render_passes(scene, tmp_path / "stopped.exr")["Combined"]
    assert np.array_equal(stopped, thirty_two)
    # in between, the noisy pixels (edges, penumbrae, glossy) go on and the rest stop
    scene.sdf.noise_threshold = 0.04
    adaptive = render_passes(scene, tmp_path / "adaptive.exr")["Combined"]
    assert not np.array_equal(adaptive, full) and not np.array_equal(adaptive, thirty_two)
    assert light_scenes.psnr(adaptive, full) > light_scenes.psnr(thirty_two, full) + 3.0


def test_paths_through_a_fractal_leave_no_pixel_nan(tmp_path):
    """A Mandelbulb's estimate is flat (no gradient) in a shell of points that do not escape,
    and a bounce sampled around a zero normal was NaN: 5% of S3_mandelbulb's pixels, path
    traced, were NaN (the NaN then spread through the denoiser and the compositor)."""
    bulb = node(
        "material",
        node("transform", node("mandelbulb"), location=(0.0, 0.0, 1.3)),
        base_color=(0.85, 0.5, 0.3),
        roughness=0.5,
    )
    scene = new_scene(
        node("union", node("plane"), bulb),
        size=(120, 68),
        camera_location=(0.0, -3.4, 2.0),
        camera_rotation=(1.34, 0.0, 0.0),
    )
    scene.sdf.integrator = 'PATH'
    scene.sdf.samples = 2
    image = render_passes(scene, tmp_path / "bulb.exr")["Combined"]
    assert np.isfinite(image).all(), f"{(~np.isfinite(image)).any(axis=-1).sum()} pixels"
    assert image[..., :3].mean() > 0.05  # lit, not a black image
