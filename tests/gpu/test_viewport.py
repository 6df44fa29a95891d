"""The viewport session, drawn headless: from explicit view and projection matrices into an
offscreen framebuffer, inside RenderEngine.render() of a small test engine (the only place the
gpu module works without a window). Real GPU code throughout."""

from dataclasses import replace
from types import SimpleNamespace

import bpy
import numpy as np
import pytest
from mathutils import Matrix
from spheretracer.node_tree.nodes import ERRORS, node_idname
from spheretracer.sdf_engine import camera as core_camera
from spheretracer.sdf_engine import ir
from spheretracer.sdf_engine.blender import display, extract, final, gpu_runtime, viewport
from spheretracer.sdf_engine.blender.view import (
    View,
    _rows,
    border_rect,
    depth_of_field,
    view_from_context,
)
from spheretracer.sdf_engine.ir import node
from support import new_scene, render_passes, save_failure

VIEW = {"camera_location": (0.6, -7.5, 1.5), "camera_rotation": (1.45, 0.0, 0.08)}
SIMPLE = node(
    "union",
    node(
        "smooth_union",
        node("sphere", radius=0.8),
        node("transform", node("box", half_size=(0.5, 0.3, 0.4)), location=(0.9, 0.0, 0.5)),
        k=0.3,
    ),
    node("plane", offset=-0.8),
)
SIZE = (64, 36)


class SDFViewportTestEngine(bpy.types.RenderEngine):
    """Runs `job(engine)` inside render(), where the gpu module has a context."""

    bl_idname = "SDF_VIEWPORT_TEST"
    bl_label = "Viewport test"
    bl_use_gpu_context = True
    job = None
    outcome = None

    def render(self, depsgraph):
        cls = type(self)
        try:
            cls.outcome = (True, cls.job(self))
        except Exception as error:  # re-raised in the test, outside Blender's render call
            cls.outcome = (False, error)


@pytest.fixture(scope="module", autouse=True)
def _test_engine():
    bpy.utils.register_class(SDFViewportTestEngine)
    yield
    bpy.utils.unregister_class(SDFViewportTestEngine)


def in_gpu_context(job):
    """job(engine) run inside a render of the test engine; -> its result."""
    scene = bpy.context.scene
    saved = (scene.render.engine, scene.render.resolution_x, scene.render.resolution_y)
    scene.render.engine = SDFViewportTestEngine.bl_idname
    scene.render.resolution_x = scene.render.resolution_y = 4
    SDFViewportTestEngine.job, SDFViewportTestEngine.outcome = job, None
    try:
        bpy.ops.render.render()
    finally:
        scene.render.engine, scene.render.resolution_x, scene.render.resolution_y = saved
    ok, value = SDFViewportTestEngine.outcome
    if not ok:
        raise value
    return value


def camera_view(scene, size=SIZE, border=None) -> View:
    """The scene camera's view, as the viewport has it when looking through the camera."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    cam = scene.camera.evaluated_get(depsgraph)
    projection = cam.calc_matrix_camera(depsgraph, x=size[0], y=size[1])
    return View(_rows(cam.matrix_world.inverted()), _rows(projection), *size, border)


def converge(session, view, target, scene, limit=500):
    """Draws until the session has nothing more to show; -> the frames drawn."""
    for frames in range(1, limit + 1):
        if not viewport.draw_offscreen(session, view, target, scene):
            return frames
    raise AssertionError(f"no convergence in {limit} frames: {session.status}")


def sync(session):
    session.sync(bpy.context.evaluated_depsgraph_get())


def _tree_node(tree, op_id):
    return next(n for n in tree.nodes if n.bl_idname == node_idname(op_id))


# Camera maths ---------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["PERSP", "ORTHO"])
def test_a_camera_from_blenders_matrices_has_the_cameras_view_plane_and_clip_range(kind):
    scene = new_scene(SIMPLE, size=(60, 40), **VIEW)
    data = scene.camera.data
    data.type, data.ortho_scale = kind, 5.0
    data.shift_x, data.shift_y, data.clip_start, data.clip_end = 0.1, -0.05, 0.3, 250.0
    depsgraph = bpy.context.evaluated_depsgraph_get()
    view = camera_view(scene, (60, 40))
    derived = core_camera.camera_from_matrices(view.view_matrix, view.projection)
    expected = extract.camera_of(depsgraph)
    film = extract.film_of(scene)
    assert derived.type == kind
    assert np.allclose(
        core_camera.view_plane(derived, film), core_camera.view_plane(expected, film), atol=1e-5
    )
    assert np.allclose(derived.matrix_world, expected.matrix_world, atol=1e-5)
    assert derived.clip_start == pytest.approx(data.clip_start, rel=1e-4)
    assert derived.clip_end == pytest.approx(data.clip_end, rel=1e-3)


def test_border_rects_of_the_camera_frame_and_of_the_viewport():
    assert border_rect((10, 20, 110, 70), (0.5, 0.0, 1.0, 0.5), (200, 100)) == (
        60,
        20,
        50,
        25,
    )
    assert border_rect((0, 0, 100, 100), (0.2, 0.2, 0.2, 0.9), (100, 100)) is None
    scene = new_scene(SIMPLE, **VIEW)
    base = camera_view(scene)
    space = SimpleNamespace(
        use_render_border=True,
        render_border_min_x=0.25,
        render_border_min_y=0.0,
        render_border_max_x=0.75,
        render_border_max_y=0.5,
    )
    rv3d = SimpleNamespace(
        view_perspective='PERSP',
        view_matrix=Matrix(base.view_matrix),
        window_matrix=Matrix(base.projection),
    )
    context = SimpleNamespace(
        region=SimpleNamespace(width=SIZE[0], height=SIZE[1]), region_data=rv3d, space_data=space
    )
    assert view_from_context(context, scene).border == (16, 0, 32, 18)
    # Camera view with the scene's render region: fractions of the camera frame, which here
    # fills the region (the projection is the camera's own).
    rv3d.view_perspective = 'CAMERA'
    rv3d.perspective_matrix = Matrix(base.projection) @ Matrix(base.view_matrix)
    scene.render.use_border = True
    scene.render.border_min_x, scene.render.border_max_x = 0.5, 1.0
    scene.render.border_min_y, scene.render.border_max_y = 0.0, 1.0
    assert view_from_context(context, scene).border == (32, 0, 32, 36)


def test_the_rate_control_settles_where_the_trace_fits_the_budget():
    rate = viewport._RateControl()
    budget, overhead, cost = 1 / 30, 0.01, 2e-5  # seconds; per pixel at full resolution
    for _ in range(40):
        trace = cost * (1280 * 720) / rate.scale**2
        rate.measured(trace, trace + overhead, budget)
    trace = cost * (1280 * 720) / rate.scale**2
    assert trace + overhead == pytest.approx(rate.HEADROOM * budget, rel=0.05)
    assert 2.0 ** (round(8 * np.log2(rate.scale)) / 8) == rate.quantized


# Drawing --------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["PERSP", "ORTHO", "COVERAGE", "AUTO_LOD"])
def test_the_converged_viewport_matches_a_final_render_of_the_same_camera(tmp_path, kind):
    """(AUTO_LOD: Coverage's default traces a tree under a LOD node in both alike.)"""
    scene = new_scene(node("lod", SIMPLE) if kind == "AUTO_LOD" else SIMPLE, size=SIZE, **VIEW)
    if kind == "ORTHO":  # level, so that the upper rows miss
        scene.camera.data.type, scene.camera.data.ortho_scale = 'ORTHO', 6.0
        scene.camera.rotation_euler.x, scene.camera.location.z = 1.5708, 0.3
    # (coverage's taps: the same pattern in both)
    scene.sdf.coverage = {"COVERAGE": 'ON', "AUTO_LOD": 'AUTO'}.get(kind, 'OFF')
    scene.view_layers[0].use_pass_z = True
    scene.sdf.viewport_samples = 1  # sample 0 is the pixel centre: a 1-sample final render
    scene.sdf.fold_constants = False  # then the viewport can reuse the final render's shader
    passes = render_passes(scene, tmp_path / "final.exr")
    compiles = final.SHADERS.compiles
    view = camera_view(scene)

    def job(engine):
        session = viewport.ViewportSession(engine)  # shares final.SHADERS
        sync(session)
        target = display.Offscreen(*SIZE)
        frames = converge(session, view, target, scene)
        return frames, session, target.read()

    frames, session, image = in_gpu_context(job)
    assert frames >= 2  # a preview first, then the refinement
    assert final.SHADERS.compiles == compiles, "the final render's shader is reused"
    assert session.samples == 1 and "Sample 1/1" in session.status
    color, expected = image["color"], passes["Combined"]
    hit = passes["Depth"][..., 0] < 1e9
    viewport_hit = image["depth"] < 1.0
    evidence = {"viewport": color, "final": expected, "viewport_depth": image["depth"]}
    # The display target is half float (Blender's viewport format): 2^-11 relative, and rays
    # from the derived matrices differ from the camera's by float rounding, which can move a
    # pixel at a silhouette: so 99% of the pixels, to 2e-3 plus 2e-3 relative.
    close = np.all(np.abs(color - expected) <= 2e-3 + 2e-3 * np.abs(expected), axis=-1)
    if close.mean() < 0.99 or (viewport_hit == hit).mean() < 0.99:
        save_failure(f"viewport_vs_final_{kind}", evidence)
    assert close.mean() >= 0.99
    assert (viewport_hit == hit).mean() >= 0.99
    assert 0.1 < hit.mean() < 0.95
    # Depth for overlays: the final render's planar depth through the projection matrix.
    both = hit & viewport_hit
    want = core_camera.window_depth(passes["Depth"][..., 0], view.projection)
    assert np.quantile(np.abs(image["depth"][both] - want[both]), 0.99) < 1e-5


def test_looking_through_a_camera_with_depth_of_field_blurs_as_its_final_render(tmp_path):
    scene = new_scene(SIMPLE, size=SIZE, **VIEW)
    dof = scene.camera.data.dof
    dof.use_dof, dof.aperture_fstop, dof.focus_distance = True, 0.2, 1.5  # all behind focus
    scene.sdf.samples, scene.sdf.adaptive_threshold, scene.sdf.viewport_samples = 64, 0.0, 64
    final_image = render_passes(scene, tmp_path / "final.exr")["Combined"]
    lens = depth_of_field(extract.camera_of(bpy.context.evaluated_depsgraph_get()))
    assert lens is not None and lens[1] == pytest.approx(1.5)

    def job(engine):
        session = viewport.ViewportSession(engine, gpu_runtime.ShaderCache())
        target = display.Offscreen(*SIZE)
        sync(session)
        images = []
        for view_lens in (None, lens):
            converge(session, replace(camera_view(scene), lens=view_lens), target, scene)
            images.append(target.read()["color"])
        return images

    sharp, blurred = in_gpu_context(job)

    def edges(image):  # the image's gradient energy: what a blur takes away
        luma = image[..., :3].mean(axis=-1)
        return float(np.abs(np.diff(luma, axis=0)).mean() + np.abs(np.diff(luma, axis=1)).mean())

    assert edges(sharp) > 1.3 * edges(final_image)  # (the blur is there to see)
    assert edges(blurred) == pytest.approx(edges(final_image), rel=0.2)
    assert np.abs(blurred - final_image)[..., :3].mean() < 0.02


@pytest.mark.parametrize("kind", ["EQUIRECTANGULAR", "FISHEYE_EQUISOLID"])
def test_looking_through_a_panoramic_camera_draws_its_final_render(tmp_path, kind):
    scene = new_scene(SIMPLE, size=SIZE, **VIEW)
    scene.camera.data.type, scene.camera.data.panorama_type = 'PANO', kind
    scene.sdf.viewport_samples = 1
    scene.sdf.fold_constants = False
    expected = render_passes(scene, tmp_path / "final.exr")["Combined"]
    # camera view, as view_from_context finds it: the panorama fills the camera's frame
    base = camera_view(scene)
    rv3d = SimpleNamespace(
        view_perspective='CAMERA',
        view_matrix=Matrix(base.view_matrix),
        window_matrix=Matrix(base.projection),
        perspective_matrix=Matrix(base.projection) @ Matrix(base.view_matrix),
    )
    context = SimpleNamespace(
        region=SimpleNamespace(width=SIZE[0], height=SIZE[1]),
        region_data=rv3d,
        space_data=SimpleNamespace(use_render_border=False),
        evaluated_depsgraph_get=bpy.context.evaluated_depsgraph_get,
    )
    view = view_from_context(context, scene)
    assert view.panorama is not None
    assert np.allclose(view.panorama[1], (0, 0, *SIZE), atol=1e-3)

    def job(engine):
        session = viewport.ViewportSession(engine)
        sync(session)
        target = display.Offscreen(*SIZE)
        converge(session, view, target, scene)
        return target.read()

    image = in_gpu_context(job)
    color = image["color"]
    close = np.all(np.abs(color - expected) <= 2e-3 + 2e-3 * np.abs(expected), axis=-1)
    if close.mean() < 0.99:
        save_failure(f"viewport_panorama_{kind}", {"viewport": color, "final": expected})
    assert close.mean() >= 0.99
    assert expected[..., :3].std() > 0.02  # a picture, not a flat colour
    assert np.all(image["depth"] == 1.0)  # overlays draw over a panorama


def test_the_viewport_accumulates_path_traced_samples_as_the_final_render_does(tmp_path):
    scene = new_scene(SIMPLE, size=SIZE, **VIEW)
    scene.sdf.integrator = 'PATH'
    scene.sdf.samples = scene.sdf.viewport_samples = 8
    scene.sdf.fold_constants = False
    expected = render_passes(scene, tmp_path / "final.exr")["Combined"]
    view = camera_view(scene)

    def job(engine):
        session = viewport.ViewportSession(engine)
        sync(session)
        target = display.Offscreen(*SIZE)
        converge(session, view, target, scene)
        return session, target.read()

    session, image = in_gpu_context(job)
    assert session.samples == 8 and "Sample 8/8" in session.status
    color = image["color"]
    # the same sample sequences, summed in another order: equal to the half float's precision
    close = np.all(np.abs(color - expected) <= 4e-3 + 4e-3 * np.abs(expected), axis=-1)
    if close.mean() < 0.98:
        save_failure("viewport_vs_final_path", {"viewport": color, "final": expected})
    assert close.mean() >= 0.98
    assert expected[..., :3].std() > 0.05  # a picture, not a flat colour


def test_progressive_samples_anti_alias_edges_and_are_counted():
    scene = new_scene(SIMPLE, size=SIZE, **VIEW)
    view = camera_view(scene)

    def job(engine):
        session = viewport.ViewportSession(engine, gpu_runtime.ShaderCache())
        target = display.Offscreen(*SIZE)
        images = []
        for samples, threshold in ((1, 0.02), (8, 0.02), (8, 0.0)):
            scene.sdf.viewport_samples = samples
            scene.sdf.adaptive_threshold = threshold
            sync(session)
            converge(session, view, target, scene)
            acc = session.acc
            marked = acc.mask.read().mean() if acc.masked else None
            images.append((session.samples, session.status, target.read(), marked))
        return images

    (n1, _, one, _), (n8, status, eight, marked), (_, _, everywhere, none) = in_gpu_context(job)
    # Adaptive: after sample 0 (here raised from 1 to 8 on a converged view), only pixels with
    # edges nearby take samples; the rest stay sample 0's, the others are what sampling
    # everywhere gives.
    assert none is None and 0.03 < marked < 0.6
    kept = np.all(eight["color"] == one["color"], axis=-1)
    assert np.all(kept | np.all(eight["color"] == everywhere["color"], axis=-1))
    assert 0.4 < kept.mean() < 0.97
    # The samples add onto one target; after the first they add only colour, so the depth
    # (and the other first-hit data) stays the pixel centre's.
    np.testing.assert_allclose(eight["depth"], one["depth"], atol=1e-6)
    one, eight = one["color"], eight["color"]
    assert (n1, n8) == (1, 8)
    assert "Sample 8/8" in status and " ms" in status
    changed = np.abs(eight - one).max(axis=-1) > 0.02
    assert 0.0 < changed.mean() < 0.25  # edges and fine detail, not the whole image
    assert abs(eight[..., :3].mean() - one[..., :3].mean()) < 0.01


def test_a_new_exposure_recolours_a_converged_view():
    # Colour management runs on the rows that change: a new exposure must redo them all. (The
    # display space shader of pip bpy ignores the exposure headless, so this counts the rows.)
    scene = new_scene(SIMPLE, size=SIZE, **VIEW)
    scene.sdf.viewport_samples = 1
    view = camera_view(scene)

    def job(engine):
        session = viewport.ViewportSession(engine, gpu_runtime.ShaderCache())
        target = display.Offscreen(*SIZE)
        sync(session)
        converge(session, view, target, scene)
        managed, updated = session.acc.managed, []
        update = managed.update
        managed.update = lambda s, color, rows=None: (updated.append(rows), update(s, color, rows))
        viewport.draw_offscreen(session, view, target, scene)
        quiet = list(updated)
        scene.view_settings.exposure = 1.0
        viewport.draw_offscreen(session, view, target, scene)
        return quiet, updated[len(quiet) :], session.acc.size[1]

    try:
        quiet, after, height = in_gpu_context(job)
    finally:
        scene.view_settings.exposure = 0.0
    assert quiet == []  # a still, converged view transforms nothing again
    assert after == [(0, height)]


def test_a_render_border_traces_only_its_rectangle():
    scene = new_scene(SIMPLE, size=SIZE, **VIEW)
    scene.sdf.viewport_samples = 1
    border = (16, 6, 32, 20)

    def job(engine):
        session = viewport.ViewportSession(engine, gpu_runtime.ShaderCache())
        sync(session)
        images = []
        for rect in (None, border):
            target = display.Offscreen(*SIZE)
            converge(session, camera_view(scene, border=rect), target, scene)
            images.append(target.read())
        return images

    whole, part = in_gpu_context(job)
    x, y, w, h = border
    inside = np.zeros(SIZE[::-1], dtype=bool)
    inside[y : y + h, x : x + w] = True
    assert np.all(part["color"][~inside] == 0.0) and np.all(part["depth"][~inside] == 1.0)
    close = np.abs(part["color"][inside] - whole["color"][inside]) <= 2e-3
    assert close.all(axis=-1).mean() >= 0.99


# Editing --------------------------------------------------------------------------------------
def _mover_scene():
    """SIMPLE plus a sphere that an Empty moves through Object Info -> Object Transform."""
    scene = new_scene(SIMPLE, size=SIZE, **VIEW)
    tree = scene.sdf.node_tree
    empty = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(empty)
    moved = tree.nodes.new(node_idname("object_transform"))
    ball, union = tree.nodes.new(node_idname("sphere")), tree.nodes.new(node_idname("union"))
    info = tree.nodes.new(node_idname("object_info"))
    info.object = empty
    ball.inputs["radius"].default_value = 0.4
    output = tree.nodes["Scene Output"]
    tree.links.new(output.inputs[0].links[0].from_socket, union.inputs["a"])
    tree.links.new(info.outputs["matrix"], moved.inputs["matrix"])
    tree.links.new(ball.outputs["shape"], moved.inputs["shape"])
    tree.links.new(moved.outputs["shape"], union.inputs["b"])
    tree.links.new(union.outputs["shape"], output.inputs[0])
    return scene, empty, ball


def _edited(scene, view, edits):
    """A viewport session converged on the scene, then after each edit in turn. -> (compiles
    before the edits, compiles after them, the images: the first and one an edit)."""

    def job(engine):
        cache = gpu_runtime.ShaderCache()
        session = viewport.ViewportSession(engine, cache)
        target = display.Offscreen(*SIZE)
        sync(session)
        converge(session, view, target, scene)
        compiles, images = cache.compiles, [target.read()["color"]]
        for edit in edits:
            edit()
            sync(session)
            converge(session, view, target, scene)
            images.append(target.read()["color"])
        return compiles, cache.compiles, images

    return in_gpu_context(job)


def test_value_edits_only_update_the_parameter_block():
    scene, empty, ball = _mover_scene()
    empty.location = (-1.5, -1.0, 0.2)
    empty.keyframe_insert("location", frame=1)
    empty.location = (1.5, -1.0, 0.2)
    empty.keyframe_insert("location", frame=11)
    scene.sdf.viewport_samples = 1
    view = camera_view(scene)
    edits = [
        lambda: setattr(ball.inputs["radius"], "default_value", 0.6),  # a slider
        lambda: scene.frame_set(6),  # a keyframe moves the Empty
        lambda: setattr(empty, "location", (0.0, -2.0, 0.8)),  # moving the Empty by hand
        lambda: setattr(scene.objects["Sun"].data, "energy", 1.0),  # a light
    ]

    scene.frame_set(1)
    before, after, images = _edited(scene, view, edits)
    assert before == 1 and after == 1, "value edits compile nothing"
    for previous, current in zip(images, images[1:], strict=False):
        assert np.abs(current - previous).max() > 0.05, "every edit reached the GPU"


def test_a_moving_view_of_a_lod_tree_uploads_its_values_but_keeps_its_data(monkeypatch):
    """The LOD operator reads the view's origin, so its tree packs new values every frame;
    the data rows (here a Join's acceleration grid) do not move with the view and stay on the
    GPU, while the block still follows the view."""
    places = [(0.5 * (i % 8) - 2.0, 0.0, 0.5 * (i // 8) - 1.0) for i in range(32)]
    bodies = [node("transform", node("sphere", radius=0.2), location=at) for at in places]
    sponge = node("transform", node("menger", iterations=4), location=(0.0, 1.5, 0.0))
    scene = new_scene(node("union", node("join", *bodies), node("lod", sponge)), size=SIZE, **VIEW)
    scene.sdf.viewport_samples = 1
    uploads = []
    upload = gpu_runtime.upload_params
    monkeypatch.setattr(gpu_runtime, "upload_params", lambda *a: uploads.append(1) or upload(*a))

    def job(engine):
        session = viewport.ViewportSession(engine, gpu_runtime.ShaderCache())
        target = display.Offscreen(*SIZE)
        sync(session)
        images = []
        for x in (0.6, 0.9):  # the camera moves: LOD's origin with it
            scene.camera.location.x = x
            converge(session, camera_view(scene), target, scene)
            images.append(target.read()["color"])
        return images

    first, second = in_gpu_context(job)
    assert len(uploads) == 1, "the data texture is uploaded once"
    assert np.abs(first - second).max() > 0.05  # (the new view reached the GPU)


def test_a_topology_edit_compiles_once_while_the_last_shader_draws():
    scene = new_scene(SIMPLE, size=SIZE, **VIEW)
    view = camera_view(scene)
    tree = scene.sdf.node_tree

    def job(engine):
        cache = gpu_runtime.ShaderCache()
        session = viewport.ViewportSession(engine, cache)
        target = display.Offscreen(*SIZE)
        sync(session)
        viewport.draw_offscreen(session, view, target, scene)
        old_key, compiles = session.drawn_key, cache.compiles
        onion = tree.nodes.new(node_idname("onion"))  # insert before the output
        output = tree.nodes["Scene Output"]
        tree.links.new(output.inputs[0].links[0].from_socket, onion.inputs["shape"])
        tree.links.new(onion.outputs["shape"], output.inputs[0])
        sync(session)
        viewport.draw_offscreen(session, view, target, scene)
        waiting = (session.drawn_key, cache.compiles, session.status)
        viewport.draw_offscreen(session, view, target, scene)
        drawn = (session.drawn_key, cache.compiles)
        onion.inputs["thickness"].default_value = 0.2  # a value of the new topology
        sync(session)
        viewport.draw_offscreen(session, view, target, scene)
        return old_key, compiles, waiting, drawn, cache.compiles

    old_key, compiles, waiting, drawn, final_compiles = in_gpu_context(job)
    assert compiles == 1
    assert waiting[:2] == (old_key, 1) and "Compiling shader" in waiting[2]
    assert drawn[0] != old_key and drawn[1] == 2, "exactly one compile for the new topology"
    assert final_compiles == 2


def test_an_invalid_edit_keeps_the_last_good_shader_and_names_the_node():
    scene = new_scene(node("difference", node("box"), node("sphere", radius=0.7)), **VIEW)
    scene.sdf.viewport_samples = 1
    view = camera_view(scene)
    tree = scene.sdf.node_tree
    difference = _tree_node(tree, "difference")

    def job(engine):
        session = viewport.ViewportSession(engine, gpu_runtime.ShaderCache())
        target = display.Offscreen(*SIZE)
        sync(session)
        converge(session, view, target, scene)
        good = (session.drawn_key, target.read()["color"])
        cutter = difference.inputs["cutter"].links[0].from_socket
        tree.links.remove(difference.inputs["cutter"].links[0])
        sync(session)
        more = viewport.draw_offscreen(session, view, target, scene)
        on_node = ERRORS.get((tree.name, difference.name))
        broken = (session.drawn_key, target.read()["color"], session.status, more, on_node)
        tree.links.new(cutter, difference.inputs["cutter"])
        sync(session)
        viewport.draw_offscreen(session, view, target, scene)
        return good, broken, session.status, session.shaders.compiles

    (good_key, good), broken, fixed_status, compiles = in_gpu_context(job)
    key, image, status, more, on_node = broken
    message = f'node "{difference.name}": input "Cutter" is not connected'
    assert message in status and status.startswith("Error:")
    assert on_node == 'input "Cutter" is not connected'
    assert key == good_key and np.array_equal(image, good), "the last good image stays"
    assert not more, "an error alone needs no redraws"
    assert "Error" not in fixed_status and compiles == 1


def test_a_shader_that_fails_to_compile_is_an_error_text_not_a_crash(monkeypatch):
    scene = new_scene(node("sphere"), size=SIZE, **VIEW)
    view = camera_view(scene)
    tree = scene.sdf.node_tree
    generate = viewport.codegen.generate

    def broken(root, **options):
        program = generate(root, **options)
        return type(program)(program.key, program.functions, "syntax error;", program.n_slots)

    def job(engine):
        session = viewport.ViewportSession(engine, gpu_runtime.ShaderCache())
        target = display.Offscreen(*SIZE)
        sync(session)
        viewport.draw_offscreen(session, view, target, scene)
        good = session.drawn_key
        monkeypatch.setattr(viewport.codegen, "generate", broken)
        box = tree.nodes.new(node_idname("box"))
        union = tree.nodes.new(node_idname("union"))
        output = tree.nodes["Scene Output"]
        tree.links.new(output.inputs[0].links[0].from_socket, union.inputs["a"])
        tree.links.new(box.outputs["shape"], union.inputs["b"])
        tree.links.new(union.outputs["shape"], output.inputs[0])
        sync(session)
        for _ in range(3):
            viewport.draw_offscreen(session, view, target, scene)
        sync(session)  # a value edit of the failed setup: no new try, the error stays
        viewport.draw_offscreen(session, view, target, scene)
        on_nodes = {name for (tree_name, name) in ERRORS if tree_name == tree.name}
        compiles = session.shaders.compiles
        return good, session.drawn_key, session.status, target.read()["color"], on_nodes, compiles

    good, key, status, image, on_nodes, compiles = in_gpu_context(job)
    assert key == good and "failed to compile" in status and compiles == 1
    assert image[..., 3].max() == pytest.approx(1.0), "the sphere still shows"
    assert on_nodes == {"Box", "Union"}, "the nodes new to this shader are the suspects"


def test_a_scene_without_a_tree_says_so():
    scene = new_scene(None, size=SIZE, **VIEW)
    view = camera_view(scene)

    def job(engine):
        session = viewport.ViewportSession(engine, gpu_runtime.ShaderCache())
        target = display.Offscreen(*SIZE)
        sync(session)
        return viewport.draw_offscreen(session, view, target, scene), session.status

    more, status = in_gpu_context(job)
    assert not more and "no Spheretracer node tree is chosen" in status


def test_the_engine_forwards_view_update_and_view_draw(monkeypatch):
    """RenderEngine.view_update/view_draw create the session once and forward to it."""
    from types import MethodType

    from spheretracer.sdf_engine.blender.render_engine import SDFRenderEngine

    new_scene(SIMPLE, size=SIZE, **VIEW)
    calls = []

    def fake_sync(self, depsgraph):
        calls.append("sync")
        self.synced = True

    monkeypatch.setattr(viewport.ViewportSession, "sync", fake_sync)
    monkeypatch.setattr(
        viewport.ViewportSession, "draw", lambda self, view, scene=None: calls.append(view) or 1
    )
    monkeypatch.setattr(
        "spheretracer.sdf_engine.blender.view.view_from_context",
        lambda context, scene, pixel_size: "view",
    )
    engine = SimpleNamespace(session=None, tag_redraw=lambda: calls.append("redraw"))
    context = SimpleNamespace()  # no window manager: no node editors to redraw
    engine.get_preview_pixel_size = lambda scene: 1
    engine._viewport = MethodType(SDFRenderEngine._viewport, engine)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    SDFRenderEngine.view_update(engine, context, depsgraph)
    session = engine.session
    SDFRenderEngine.view_draw(engine, context, depsgraph)
    assert isinstance(session, viewport.ViewportSession) and engine.session is session
    assert calls == ["sync", "view", "redraw"]


def test_one_more_body_of_a_group_compiles_nothing():
    from spheretracer.sdf_engine import joins

    bodies = [
        node(
            "transform",
            node("sphere", radius=0.2),
            location=(0.5 * (i % 6) - 1.2, 0, 0.4 * (i // 6)),
        )
        for i in range(joins.MIN_GROUP)
    ]
    scene = new_scene(ir.Node("join", {"mode": 0}, tuple(bodies)), size=SIZE, **VIEW)
    scene.sdf.viewport_samples = 1
    view = camera_view(scene)
    tree = scene.sdf.node_tree
    (join,) = [n for n in tree.nodes if getattr(n, "sdf_op", "") == "join"]

    def add_body():
        ball, moved = (
            tree.nodes.new(node_idname("sphere")),
            tree.nodes.new(node_idname("transform")),
        )
        ball.inputs["radius"].default_value = 0.5
        moved.inputs["location"].default_value = (0.0, -1.0, -0.6)
        tree.links.new(ball.outputs["shape"], moved.inputs["shape"])
        tree.links.new(moved.outputs["shape"], join.inputs["shapes"])

    def job(engine):
        cache = gpu_runtime.ShaderCache()
        session = viewport.ViewportSession(engine, cache)
        target = display.Offscreen(*SIZE)
        sync(session)
        converge(session, view, target, scene)
        before = (cache.compiles, target.read()["color"])
        add_body()
        sync(session)
        converge(session, view, target, scene)
        return before, (cache.compiles, target.read()["color"])

    (compiles, image), (compiles_after, image_after) = in_gpu_context(job)
    assert compiles == 1 and compiles_after == 1, "the same program serves one body more"
    assert np.abs(image_after - image).max() > 0.05, "the new body is drawn"


def test_a_value_edit_in_the_shader_editor_compiles_nothing_and_a_relink_compiles_once():
    """A Blender material on the scene's body: its Principled colour, a Math node's value and a
    Checker's scale are values; linking another output in the Shader Editor is structure."""
    scene = new_scene(node("material", SIMPLE), size=SIZE, **VIEW)
    material = bpy.data.materials.new("Look")
    if bpy.app.version < (5, 0):
        material.use_nodes = True
    t = material.node_tree
    bsdf = next(n for n in t.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
    checker, rough = t.nodes.new("ShaderNodeTexChecker"), t.nodes.new("ShaderNodeMath")
    t.links.new(checker.outputs["Color"], bsdf.inputs["Base Color"])
    t.links.new(rough.outputs[0], bsdf.inputs["Roughness"])
    _tree_node(scene.sdf.node_tree, "material").blender_material = material
    scene.sdf.viewport_samples = 1
    view = camera_view(scene)
    values = [
        lambda: setattr(checker.inputs["Color1"], "default_value", (0.1, 0.9, 0.2, 1.0)),
        lambda: setattr(checker.inputs["Scale"], "default_value", 11.0),
        lambda: setattr(rough.inputs[0], "default_value", 0.05),
    ]

    def job(engine):
        cache = gpu_runtime.ShaderCache()
        session = viewport.ViewportSession(engine, cache)
        target = display.Offscreen(*SIZE)
        sync(session)
        converge(session, view, target, scene)
        images = [target.read()["color"]]
        for edit in values:
            edit()
            sync(session)
            converge(session, view, target, scene)
            images.append(target.read()["color"])
        after_values = cache.compiles
        t.links.new(checker.outputs["Fac"], bsdf.inputs["Metallic"])  # a relink
        sync(session)
        converge(session, view, target, scene)
        return after_values, cache.compiles, images

    after_values, after_relink, images = in_gpu_context(job)
    assert after_values == 1, "value edits in the Shader Editor compile nothing"
    assert after_relink == 2, "a relink compiles once"
    for previous, current in zip(images, images[1:], strict=False):
        assert np.abs(current - previous).max() > 0.05, "every edit reached the GPU"


def _image(name, colour):
    image = bpy.data.images.new(name, 4, 4)
    image.pixels.foreach_set(np.tile(np.array([*colour, 1.0], np.float32), 16))
    return image


def test_an_image_swap_and_a_shader_editor_edit_compile_nothing():
    """A Blender material with an Image Texture on the scene's body: another image, an image
    painted in place and a slider of the Shader Editor each reach the viewport without a
    compile."""
    from spheretracer.node_tree import images

    scene = new_scene(node("material", node("sphere", radius=0.9)), size=SIZE, **VIEW)
    scene.sdf.viewport_samples = 1
    material = bpy.data.materials.new("Textured")
    if bpy.app.version < (5, 0):
        material.use_nodes = True
    bsdf = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
    texture = material.node_tree.nodes.new("ShaderNodeTexImage")
    texture.image = _image("Red", (0.8, 0.1, 0.1))
    material.node_tree.links.new(texture.outputs["Color"], bsdf.inputs["Base Color"])
    next(
        n for n in scene.sdf.node_tree.nodes if n.bl_idname == "SDFNodeMaterial"
    ).blender_material = material
    blue = _image("Blue", (0.1, 0.1, 0.8))

    def paint():  # (what a paint stroke leaves: new pixels, and Blender's update of the image)
        blue.pixels.foreach_set(np.tile(np.array([0.1, 0.8, 0.1, 1.0], np.float32), 16))
        images.forget(blue.name_full)

    edits = [
        lambda: setattr(texture, "image", blue),
        paint,
        lambda: setattr(bsdf.inputs["Roughness"], "default_value", 0.05),
    ]

    before, after, shown = _edited(scene, camera_view(scene), edits)
    assert before == 1 and after == 1, "image and value edits compile nothing"
    centre = [image[SIZE[1] // 2, SIZE[0] // 2, :3] for image in shown]
    assert centre[0][0] > 2 * centre[0][2], "red first"
    assert centre[1][2] > 2 * centre[1][0], "then blue"
    assert centre[2][1] > 2 * centre[2][2], "then painted green"
    assert np.abs(shown[3] - shown[2]).max() > 0.02, "the slider reached the GPU too"
