"""Every Blender camera (issue 16): panoramic mappings against Cycles' own rays, pixel by
pixel; the tracer's rays against camera.rays(); each panorama's picture against Cycles'; stereo
and multiview views."""

import math
import sys
from dataclasses import replace

import bpy
import numpy as np
import pytest
from spheretracer.sdf_engine.camera import Camera, Film, Stereo, rays
from spheretracer.sdf_engine.ir import node
from support import ROOT, blur_radius_px, new_scene, point_scene, render_passes

sys.path.insert(0, str(ROOT))
from bench import light_scenes  # noqa: E402

# (panorama type, Blender camera properties): each away from its defaults where it has any
PANORAMAS = [
    ('EQUIRECTANGULAR', {"longitude_min": -1.6, "longitude_max": 0.5, "latitude_min": -0.5,
                         "latitude_max": 1.0, "shift_x": 0.05}),
    ('EQUIANGULAR_CUBEMAP_FACE', {}),
    ('MIRRORBALL', {"shift_y": -0.1}),
    ('FISHEYE_EQUIDISTANT', {"fisheye_fov": math.radians(200)}),
    ('FISHEYE_EQUIDISTANT', {"fisheye_fov": math.radians(400)}),  # past 360: it wraps, as Cycles'
    ('FISHEYE_EQUISOLID', {"fisheye_fov": math.radians(200), "fisheye_lens": 8.0,
                           "sensor_fit": 'VERTICAL', "sensor_height": 20.0}),
    ('FISHEYE_LENS_POLYNOMIAL', {"fisheye_fov": math.radians(30)}),
    ('CENTRAL_CYLINDRICAL', {"central_cylindrical_range_u_min": -1.7,
                             "central_cylindrical_range_u_max": 1.0,
                             "central_cylindrical_range_v_min": -0.5,
                             "central_cylindrical_range_v_max": 1.5,
                             "central_cylindrical_radius": 2.0}),
]  # fmt: skip
IDS = [f"{kind.lower()}-{i}" for i, (kind, _) in enumerate(PANORAMAS)]


def _panoramic(camera, kind: str, props: dict) -> None:
    camera.data.type = 'PANO'
    camera.data.panorama_type = kind
    for key, value in props.items():
        setattr(camera.data, key, value)


def _our_camera(scene) -> Camera:
    from spheretracer.sdf_engine.blender import extract

    return extract.camera_of(bpy.context.evaluated_depsgraph_get())


def _cycles_directions(scene, tmp_path) -> np.ndarray:
    """Cycles' camera ray of each pixel centre, in world space: its world emits 0.5 + 0.5 d
    for the direction d a ray leaves in (zero where the camera has no ray)."""
    scene.render.engine = 'CYCLES'
    c = scene.cycles
    c.device, c.samples, c.use_denoising, c.use_adaptive_sampling = 'CPU', 1, False, False
    c.pixel_filter_type, c.filter_width = 'BOX', 0.01
    scene.view_settings.view_transform = 'Standard'
    if scene.world.node_tree is None:  # 4.5: a world made through bpy.data has no nodes
        scene.world.use_nodes = True
    tree = scene.world.node_tree
    tree.nodes.clear()
    coordinates = tree.nodes.new("ShaderNodeTexCoord")
    scaled = tree.nodes.new("ShaderNodeVectorMath")
    scaled.operation = 'MULTIPLY_ADD'
    scaled.inputs[1].default_value = scaled.inputs[2].default_value = (0.5, 0.5, 0.5)
    background = tree.nodes.new("ShaderNodeBackground")
    output = tree.nodes.new("ShaderNodeOutputWorld")
    tree.links.new(coordinates.outputs["Generated"], scaled.inputs[0])
    tree.links.new(scaled.outputs[0], background.inputs["Color"])
    tree.links.new(background.outputs[0], output.inputs["Surface"])
    return render_passes(scene, tmp_path / "directions.exr")["Combined"][..., :3] * 2.0 - 1.0


@pytest.mark.parametrize("kind, props", PANORAMAS, ids=IDS)
def test_each_panorama_casts_the_rays_cycles_casts(kind, props, tmp_path):
    scene = new_scene(size=(64, 40))
    scene.camera.rotation_euler = (1.2, 0.1, 0.4)
    _panoramic(scene.camera, kind, props)
    _, ours, _, _ = rays(_our_camera(scene), Film(64, 40))
    theirs = _cycles_directions(scene, tmp_path)
    has_ray = np.abs(np.linalg.norm(theirs, axis=-1) - 1.0) < 0.05
    ours_has = np.linalg.norm(ours, axis=-1) > 0.5
    assert has_ray.sum() > 0.3 * has_ray.size
    assert np.sum(has_ray != ours_has) <= 2  # (pixel centres exactly on a fisheye's rim)
    both = has_ray & ours_has
    cosine = np.sum(ours[both] * theirs[both], axis=-1) / np.linalg.norm(theirs[both], axis=-1)
    assert np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))).max() < 0.2  # (half floats)


@pytest.mark.parametrize("kind, props", PANORAMAS[:1] + PANORAMAS[2:4] + PANORAMAS[5:],
                         ids=IDS[:1] + IDS[2:4] + IDS[5:])  # fmt: skip
def test_the_tracer_casts_the_rays_camera_py_computes(kind, props, tmp_path):
    # from inside a hollow sphere of radius 9, off its centre: every ray hits it once, at
    # the point camera.rays() predicts; pixels without a ray stay black
    root = node("difference", node("sphere", radius=10.0), node("sphere", radius=9.0))
    scene = new_scene(root, size=(64, 40), camera_location=(0.5, -0.3, 0.2))
    scene.camera.rotation_euler = (1.2, 0.1, 0.4)
    _panoramic(scene.camera, kind, props)
    scene.sdf.accelerate = False  # (its hits a quarter of a pixel early would move the points)
    scene.view_layers[0].use_pass_position = True
    scene.view_layers[0].use_pass_z = True
    passes = render_passes(scene, tmp_path / "shell.exr")
    origins, dirs, _, _ = rays(_our_camera(scene), Film(64, 40))
    has_ray = np.linalg.norm(dirs, axis=-1) > 0.5
    b = np.sum(origins * dirs, axis=-1)
    t = -b + np.sqrt(np.maximum(b * b - (np.sum(origins * origins, axis=-1) - 81.0), 0.0))
    expected = origins + t[..., None] * dirs
    position = passes["Position"][..., :3]
    assert np.abs(position - expected)[has_ray].max() < 0.02
    assert np.all(passes["Combined"][..., :3][~has_ray] == 0.0)
    depth = passes["Depth"][..., 0]  # a panorama's depth: the distance along the ray
    assert np.abs(depth - t)[has_ray].max() < 0.02


def _look_through(scene, kind, props):
    camera = scene.camera
    camera.location = (0.0, -1.3, 0.8)
    camera.rotation_euler = (math.radians(90), 0.0, 0.0)
    _panoramic(camera, kind, props)
    scene.sdf.max_bounces = 0  # direct light only
    scene.sdf.samples = 16


COMPARED = [
    ('EQUIRECTANGULAR', {}),
    ('EQUIANGULAR_CUBEMAP_FACE', {}),
    ('MIRRORBALL', {}),
    ('FISHEYE_EQUIDISTANT', {}),
    ('FISHEYE_EQUISOLID', {"fisheye_lens": 6.0}),
    ('FISHEYE_LENS_POLYNOMIAL', {"fisheye_polynomial_k1": -0.05}),
    ('CENTRAL_CYLINDRICAL', {}),
]


@pytest.mark.parametrize("kind, props", COMPARED, ids=[k.lower() for k, _ in COMPARED])
def test_each_panorama_renders_the_bodies_where_and_as_cycles_does(kind, props, tmp_path):
    scene = light_scenes.build("outdoor", (160, 80))
    _look_through(scene, kind, props)
    scene.view_layers[0].use_pass_material_index = True
    for index, name in enumerate(("Red", "White"), start=1):
        bpy.data.materials[name].pass_index = index
    ours = render_passes(scene, tmp_path / "ours.exr")
    light_scenes.use_cycles(scene, 16)
    scene.cycles.max_bounces = 0
    scene.cycles.filter_width = 0.01  # pixel centres: the material index of ours
    theirs = render_passes(scene, tmp_path / "cycles.exr")
    for index in (1, 2):  # the sphere, the box
        mask = np.rint(theirs["Material Index"][..., 0]) == index
        assert mask.sum() > 20, f"body {index} is too small in this view"
        ours_index = np.bincount(np.rint(ours["Material Index"][..., 0][mask]).astype(int)).argmax()
        mine = np.rint(ours["Material Index"][..., 0]) == ours_index
        iou = np.sum(mine & mask) / np.sum(mine | mask)
        assert iou >= 0.98, (index, iou, mask.sum())
        both = mine & mask
        lit = ours["Combined"][..., :3][both].mean(axis=0)
        expected = theirs["Combined"][..., :3][both].mean(axis=0)
        assert np.all(np.abs(lit / expected - 1.0) < 0.05) or np.abs(lit - expected).max() < 0.01
    assert abs(ours["Combined"][..., :3].mean() / theirs["Combined"][..., :3].mean() - 1) < 0.05


def _stereo_render(scene, tmp_path, name="stereo") -> dict[str, dict]:
    """Renders every view to its own file (Views Format: Individual) -> {suffix: passes}."""
    from spheretracer.sdf_engine.blender.image_formats import use_multilayer_exr
    from support import read_exr

    use_multilayer_exr(scene.render.image_settings)
    scene.render.image_settings.views_format = 'INDIVIDUAL'
    scene.render.filepath = str(tmp_path / f"{name}.exr")
    scene.render.use_file_extension = False
    bpy.ops.render.render(write_still=True)
    return {
        view.file_suffix: read_exr(tmp_path / f"{name}{view.file_suffix}.exr")
        for view in scene.render.views
        if view.use
    }


def _centre_x(passes) -> float:
    """The x of the middle of what the rays hit, in pixels."""
    hit = passes["Depth"][..., 0] < 1e9
    assert 20 < hit.sum() < hit.size / 2
    return float(np.nonzero(hit)[1].mean())


@pytest.mark.parametrize("distance", [1.95, 1.0])
def test_off_axis_stereo_views_meet_at_the_convergence_plane(distance, tmp_path):
    # a small sphere `distance` ahead: at the convergence distance (Blender's default 1.95 m)
    # both eyes see it in the same place; nearer, its disparity is the off-axis formula's
    root = node("sphere", radius=0.08)
    scene = new_scene(root, size=(96, 48), camera_location=(0.0, -distance, 0.0))
    scene.render.use_multiview = True
    scene.render.views_format = 'STEREO_3D'
    scene.view_layers[0].use_pass_z = True
    stereo = scene.camera.data.stereo
    assert stereo.convergence_mode == 'OFFAXIS'
    views = _stereo_render(scene, tmp_path)
    assert set(views) == {"_L", "_R"}  # the render result carried both views
    disparity = _centre_x(views["_L"]) - _centre_x(views["_R"])
    focal_px = 96 / (scene.camera.data.sensor_width / scene.camera.data.lens)
    expected = stereo.interocular_distance * (1 / distance - 1 / stereo.convergence_distance)
    assert disparity == pytest.approx(expected * focal_px, abs=0.25)
    if distance < stereo.convergence_distance:
        assert disparity > 3.0  # (a measurable test: 4.2 pixels at 1 m)


def test_spherical_stereo_offsets_each_ray_as_camera_py_does(tmp_path):
    # an equirectangular VR 360 pair inside the hollow sphere: each eye's hit points are
    # those camera.stereo_rays() gives that eye
    root = node("difference", node("sphere", radius=10.0), node("sphere", radius=9.0))
    scene = new_scene(root, size=(64, 32), camera_location=(0.3, -0.2, 0.1))
    _panoramic(scene.camera, 'EQUIRECTANGULAR', {})
    stereo = scene.camera.data.stereo
    stereo.use_spherical_stereo = True
    stereo.interocular_distance = 0.5  # (large, so that the views differ by whole pixels)
    stereo.pivot = 'CENTER'
    stereo.use_pole_merge = True
    scene.render.use_multiview = True
    scene.render.views_format = 'STEREO_3D'
    scene.sdf.accelerate = False
    scene.view_layers[0].use_pass_position = True
    scene.view_layers[0].use_pass_z = True
    views = _stereo_render(scene, tmp_path)

    # Camera > Stereoscopy, as Cycles reads it: the eyes half the interocular distance either
    # side of the pivot (Center), aiming at the convergence plane, merged near the poles
    centre = replace(_our_camera(scene), stereo=None)
    for view, suffix in (("left", "_L"), ("right", "_R")):
        eye = Stereo(
            0.25 * (1 if view == "right" else -1),
            stereo.convergence_distance,
            (stereo.pole_merge_angle_from, stereo.pole_merge_angle_to),
        )
        camera = replace(centre, stereo=eye)
        origins, dirs, _, _ = rays(camera, Film(64, 32))
        b = np.sum(origins * dirs, axis=-1)
        t = -b + np.sqrt(b * b - (np.sum(origins * origins, axis=-1) - 81.0))
        expected = origins + t[..., None] * dirs
        assert np.abs(views[suffix]["Position"][..., :3] - expected).max() < 0.02
    moved = views["_L"]["Position"][..., :3] - views["_R"]["Position"][..., :3]
    assert np.abs(moved).max() > 0.2  # the eyes see different points


def test_multi_view_renders_each_view_with_the_camera_of_its_suffix(tmp_path):
    # Multi-View: a view's camera is named as the scene camera with the view's suffix in place
    # of its own; a view with no camera of its suffix gets the scene camera (Blender's rule)
    root = node("sphere", radius=0.5)
    scene = new_scene(root, size=(48, 32))
    scene.render.use_multiview = True
    scene.render.views_format = 'MULTIVIEW'
    scene.view_layers[0].use_pass_z = True
    scene.camera.name = "Camera_R"
    moved = scene.camera.copy()
    moved.name = "Camera_L"
    moved.location = (0.8, -6.0, 0.0)
    scene.collection.objects.link(moved)
    extra = scene.render.views.new("middle")
    extra.camera_suffix = extra.file_suffix = "_M"
    views = _stereo_render(scene, tmp_path, "multi")
    centre = {suffix: _centre_x(passes) for suffix, passes in views.items()}
    assert set(centre) == {"_L", "_R", "_M"}
    assert centre["_R"] == pytest.approx(23.5, abs=0.5)  # the scene camera, looking at it
    assert centre["_L"] < 23.5 - 3.0  # the camera moved right sees the sphere to the left
    assert centre["_M"] == pytest.approx(centre["_R"], abs=0.01)


def test_a_panorama_renders_the_same_in_one_tile_or_many_and_every_time(tmp_path):
    # tiles draw full-frame pixel positions, so a panorama's mapping, its adaptive
    # anti-aliasing and its passes do not see where a tile begins
    scene = light_scenes.build("outdoor", (96, 48))
    _look_through(scene, 'FISHEYE_EQUISOLID', {"fisheye_lens": 6.0})
    scene.sdf.integrator = 'DIRECT'
    scene.sdf.samples = 4  # adaptive: the second pass only where the first differs
    scene.view_layers[0].use_pass_z = True
    scene.view_layers[0].use_pass_normal = True
    scene.sdf.tile_size = 1024
    whole = render_passes(scene, tmp_path / "whole.exr")
    scene.sdf.tile_size = 32
    tiled = render_passes(scene, tmp_path / "tiled.exr")
    again = render_passes(scene, tmp_path / "again.exr")
    for name in ("Combined", "Depth", "Normal"):
        assert np.array_equal(tiled[name], again[name]), name
        assert np.allclose(whole[name], tiled[name], atol=1e-6), name
    hit = whole["Depth"][..., 0] < 1e9
    assert 0.1 < hit.mean() < 0.9  # the floor and bodies; sky, and the rim without rays


def test_a_panoramas_depth_of_field_blurs_as_a_lens_facing_each_ray(tmp_path):
    # a bright point 4 m ahead through a narrow equirectangular window, focused at 2 m: the
    # lens of radius R facing the ray spreads it over R |1/4 - 1/2| radians
    from spheretracer.sdf_engine.blender import extract

    scene = point_scene(256, 'DIRECT')
    window = {
        "longitude_min": -0.3,
        "longitude_max": 0.3,
        "latitude_min": -0.3,
        "latitude_max": 0.3,
    }
    _panoramic(scene.camera, 'EQUIRECTANGULAR', window)
    scene.camera.data.dof.focus_distance = 2.0
    blurred = blur_radius_px(render_passes(scene, tmp_path / "blur.exr")["Combined"])
    radius = extract.camera_of(bpy.context.evaluated_depsgraph_get()).aperture_radius
    expected = radius * (1 / 2.0 - 1 / 4.0) / (0.6 / 160)  # radians over radians a pixel
    assert expected > 6.0
    assert abs(blurred / expected - 1.0) < 0.05, (blurred, expected)
    scene.camera.data.dof.focus_distance = 4.0
    sharp = blur_radius_px(render_passes(scene, tmp_path / "sharp.exr")["Combined"])
    assert sharp < 0.25 * blurred


def test_the_lod_operator_takes_each_panoramic_rays_own_pixel(tmp_path):
    # A LOD node of p = 40 pixels over a sphere straight ahead of a fisheye, whose pixels
    # are narrower at its centre than at its rim: along the centre ray the LOD field
    # (|x - c| - R - k t) / (1 + k) meets zero at t = (D - R) / (1 + k), with k the centre
    # pixel's angle times 40, not the widest pixel's
    from spheretracer.sdf_engine.frame import pixel_angle

    distance, radius, factor = 6.0, 1.0, 40.0
    root = node("lod", node("sphere", radius=radius), factor=factor)
    scene = new_scene(root, size=(65, 65), camera_location=(0.0, -distance, 0.0))
    _panoramic(scene.camera, 'FISHEYE_EQUISOLID', {"fisheye_fov": 2 * math.pi, "fisheye_lens": 6.0,
                                                   "sensor_fit": 'HORIZONTAL'})  # fmt: skip
    scene.sdf.accelerate = False
    scene.view_layers[0].use_pass_z = True
    depth = render_passes(scene, tmp_path / "lod.exr")["Depth"][32, 32, 0]
    camera = _our_camera(scene)
    _, dirs, _, _ = rays(camera, Film(65, 65))
    # the centre pixel's own angle, from its neighbours' rays (one pixel apart)
    own = float(np.arccos(np.clip(np.dot(dirs[32, 31], dirs[32, 33]), -1, 1))) / 2.0
    widest = pixel_angle(camera, Film(65, 65))
    assert widest > 1.5 * own  # (a test that can tell the two apart)
    expected = (distance - radius) / (1.0 + factor * own)
    assert depth == pytest.approx(expected, rel=0.01), (depth, expected, widest)
