"""Coverage tracing (issue 17, Render Properties > Performance > Coverage): one camera ray per
pixel composites the silhouettes it passes within its pixel by the share of the pixel they
cover, so one sample comes closer to many; the passes keep the surface that covers the pixel."""

import bpy
import numpy as np
from spheretracer.sdf_engine.ir import node
from support import new_scene, render_passes


def _spheres():
    """-> (scene, its tree): three spheres at different depths on an empty (transparent)
    background, so every edge is a silhouette, over the background or another sphere."""
    body = lambda x, y, r, c: node(  # noqa: E731
        "material",
        node("transform", node("sphere", radius=r), location=(x, y, 0.0)),
        base_color=c,
    )
    root = node(
        "join",
        body(-0.9, 0.0, 0.9, (0.8, 0.2, 0.1)),
        body(0.5, -1.0, 0.6, (0.1, 0.6, 0.9)),
        body(1.2, 1.5, 1.0, (0.9, 0.9, 0.2)),
    )
    scene = new_scene(root, size=(96, 54))
    scene.render.film_transparent = True
    scene.view_layers[0].use_pass_z = True
    scene.view_layers[0].use_pass_position = True
    return scene, root


def test_one_covered_sample_comes_closer_to_many_samples_than_one_plain_sample(tmp_path):
    scene, root = _spheres()
    # the reference: 64 samples a pixel, plain sphere tracing (exact hits: the accelerated
    # ones, a quarter of a pixel early, widen every silhouette by as much)
    scene.sdf.samples = 64
    scene.sdf.adaptive_threshold = 0.0
    scene.sdf.accelerate = False
    reference = render_passes(scene, tmp_path / "reference.exr")["Combined"]
    scene.sdf.accelerate = True
    scene.sdf.samples = 1
    plain = render_passes(scene, tmp_path / "plain.exr")
    scene.sdf.coverage = 'ON'
    covered = render_passes(scene, tmp_path / "covered.exr")
    error = {
        name: np.abs(passes["Combined"] - reference)
        for name, passes in (("plain", plain), ("covered", covered))
    }
    # the edges (where the reference is neither empty nor full, or its colour changes): a
    # plain sample is all or nothing there, a covered one its share
    edge = np.any(np.abs(reference - plain["Combined"]) > 0.05, axis=-1)
    assert edge.sum() > 100
    assert error["covered"][edge].mean() < 0.6 * error["plain"][edge].mean()
    alpha = covered["Combined"][..., 3]
    assert np.sum((alpha > 0.05) & (alpha < 0.95)) > 50  # partial coverage on the silhouettes
    # inside the bodies nothing changes (but for a few pixels an edge barely enters, where
    # plain sampling was right by chance), and the passes stay those of the covering surface
    inner = ~np.any(np.abs(reference - plain["Combined"]) > 0.01, axis=-1)
    assert np.mean(np.any(error["covered"][inner] > 0.01, axis=-1)) < 0.002
    # the passes are a surface's, never a blend of two: the Position pass is within the
    # pixel's cone of the surface (the accelerated hit threshold; behind a surface covering
    # less than half the pixel, along a ray through the part it leaves open)
    from spheretracer.sdf_engine import evaluate
    from spheretracer.sdf_engine.blender import extract
    from spheretracer.sdf_engine.camera import rays
    from spheretracer.sdf_engine.frame import pixel_angle

    depsgraph = bpy.context.evaluated_depsgraph_get()
    camera, film = extract.camera_of(depsgraph), extract.film_of(scene)
    origins, dirs, _, _ = rays(camera, film)
    depth = covered["Depth"][..., 0]
    hit = depth < 1e9
    points = covered["Position"][hit]
    t = np.linalg.norm(points - origins[hit], axis=-1)
    field = evaluate.distance(root, points)
    assert np.all(np.abs(field) <= 0.55 * pixel_angle(camera, film) * t + 1e-3)


def test_coverage_keeps_the_brightness_that_the_lod_operator_closes_away(tmp_path):
    """The LOD operator thickens a fractal by about a pixel, closing the holes finer than
    that: the face-on sponge comes out much too bright. Coverage decides on the exact surface,
    so the holes it averages keep their darkness; the LOD field still carries every other ray.
    Coverage's default, Auto, traces it for this tree: the defaults render the right
    brightness (and a tree whose LOD nodes do nothing the plain image, at plain cost)."""
    sponge = node("material", node("menger", iterations=10), base_color=(0.9, 0.72, 0.5))
    scene = new_scene(node("lod", sponge), size=(192, 108), camera_location=(0.0, -3.2, 0.0))
    assert scene.sdf.coverage == 'AUTO' and scene.sdf.lod_scale == 1.0  # the defaults
    scene.sdf.adaptive_threshold = 0.0
    scene.sdf.samples, scene.sdf.accelerate, scene.sdf.lod_scale = 64, False, 0.0
    reference = render_passes(scene, tmp_path / "reference.exr")["Combined"][..., :3].mean()
    scene.sdf.samples, scene.sdf.accelerate = 4, True
    images = {}
    settings = ((1.0, 'OFF'), (1.0, 'ON'), (1.0, 'AUTO'), (0.0, 'OFF'), (0.0, 'AUTO'))
    for lod_scale, coverage in settings:
        scene.sdf.lod_scale, scene.sdf.coverage = lod_scale, coverage
        path = tmp_path / f"{lod_scale}-{coverage}.exr"
        images[lod_scale, coverage] = render_passes(scene, path)["Combined"][..., :3]
    bias = {key: image.mean() / reference - 1.0 for key, image in images.items()}
    assert bias[1.0, 'OFF'] > 0.15, bias  # (what the LOD operator does alone)
    assert abs(bias[1.0, 'ON']) < 0.05, bias
    assert np.array_equal(images[1.0, 'AUTO'], images[1.0, 'ON'])
    assert np.array_equal(images[0.0, 'AUTO'], images[0.0, 'OFF'])
    assert not np.array_equal(images[0.0, 'OFF'], images[1.0, 'OFF'])  # (LOD did something)


def test_coverage_on_a_panorama_keeps_the_image(tmp_path):
    """An equirectangular camera's rays run along every axis of the camera, its x included,
    across which the taps span the pixel otherwise: the image stays the plain one but at
    the silhouettes, nowhere empty or not a number, and its coverage is nearer the exact one
    (plain sampling's hits at the pixel's footprint widen every silhouette)."""
    scene, _ = _spheres()
    scene.render.resolution_x, scene.render.resolution_y = 96, 48
    scene.camera.data.type, scene.camera.data.panorama_type = 'PANO', 'EQUIRECTANGULAR'
    scene.camera.location = (0.0, -1.8, 0.0)  # (close: the bodies fill much of the sphere)
    scene.sdf.accelerate = False
    exact = render_passes(scene, tmp_path / "exact.exr")["Combined"]
    scene.sdf.accelerate = True
    plain = render_passes(scene, tmp_path / "plain.exr")["Combined"]
    scene.sdf.coverage = 'ON'
    covered = render_passes(scene, tmp_path / "covered.exr")["Combined"]
    assert np.all(np.isfinite(covered))
    assert exact[..., 3].mean() > 0.08  # (the bodies are in view)
    assert np.any(np.abs(covered - plain) > 0.05, axis=-1).mean() < 0.05  # the silhouettes
    coverage = {
        name: image[..., 3].mean() for name, image in (("plain", plain), ("covered", covered))
    }
    assert abs(coverage["covered"] - exact[..., 3].mean()) < abs(
        coverage["plain"] - exact[..., 3].mean()
    )


def test_auto_coverage_is_for_trees_whose_lod_is_in_effect():
    from spheretracer.sdf_engine.blender.properties import settings_of

    sphere = node("sphere")
    scene = new_scene(node("lod", sphere))
    traced = lambda root: settings_of(scene, root).coverage  # noqa: E731
    assert traced(node("lod", sphere)) and not traced(sphere)
    assert traced(node("union", sphere, node("lod", sphere, factor=0.0)))  # (by nodes, not values)
    scene.sdf.lod_scale = 0.0
    assert not traced(node("lod", sphere))
    scene.sdf.lod_scale, scene.sdf.coverage = 1.0, 'ON'
    assert traced(sphere)
    scene.sdf.coverage = 'OFF'
    assert not traced(node("lod", sphere))
