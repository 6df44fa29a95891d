"""Adaptive anti-aliasing (sdf_engine/adaptive.py): after a centre sample, only pixels whose
neighbourhood differs get the other samples. Every pixel of an adaptive render is then either
its 1-sample value or its value with every pixel sampled, bit for bit; edges take the latter;
and the image holds up against a supersampled reference as well as sampling everything does."""

import numpy as np
from spheretracer.sdf_engine import codegen, frame, ir
from spheretracer.sdf_engine.camera import Camera, Film
from spheretracer.sdf_engine.frame import Frame, Light, Settings
from spheretracer.sdf_engine.ir import node
from support import new_scene, render_passes

VIEW = {"camera_location": (0.6, -7.5, 1.5), "camera_rotation": (1.45, 0.0, 0.08)}
SCENE = node(
    "union",
    node("material", node("plane", offset=-0.8), base_color=(0.6, 0.6, 0.6)),
    node(
        "smooth_union",
        node("material", node("sphere", radius=0.8), base_color=(0.8, 0.2, 0.1)),
        node(
            "transform",
            node("box", half_size=(0.5, 0.3, 0.4)),
            location=(0.9, 0.0, 0.5),
            rotation=(0.3, 0.5, 0.2),
        ),
        k=0.3,
    ),
)


def _toned(image):
    return image / (1.0 + np.abs(image))


def _psnr(image, reference):
    return -10.0 * np.log10(np.mean((_toned(image) - _toned(reference)) ** 2))


PASSES = ("use_pass_z", "use_pass_normal", "use_pass_material_index", "use_pass_ambient_occlusion")


def test_adaptive_pixels_are_their_centre_sample_or_fully_sampled(tmp_path):
    scene = new_scene(SCENE, size=(96, 54), **VIEW)
    layer = scene.view_layers[0]
    for flag in PASSES:
        setattr(layer, flag, True)
    layer.sdf.use_pass_shadow = True
    images = {}
    for name, samples, threshold in (
        ("one", 1, 0.02),
        ("all", 4, 0.0),
        ("adaptive", 4, 0.02),
        ("reference", 16, 0.0),
    ):
        scene.sdf.samples, scene.sdf.adaptive_threshold = samples, threshold
        images[name] = render_passes(scene, tmp_path / f"{name}.exr")
    one, full, adaptive, reference = (
        images[k]["Combined"] for k in ("one", "all", "adaptive", "reference")
    )
    as_one = np.all(adaptive == one, axis=-1)
    as_full = np.all(adaptive == full, axis=-1)
    assert np.all(as_one | as_full)  # nothing in between: the same samples, or none
    assert 0.4 < as_one.mean() < 0.95  # the floor and the sky keep their centre sample ...
    edge = np.abs(_toned(full) - _toned(one)).max(axis=-1) > 0.05
    assert edge.sum() > 25 and np.all(as_full[edge])  # ... and every visible edge is sampled
    # against 16 samples everywhere: as good as 4 everywhere, far better than one
    assert _psnr(adaptive, reference) > _psnr(full, reference) - 0.5
    assert _psnr(adaptive, reference) > _psnr(one, reference) + 3.0
    # the averaged passes follow the colour's choice; the first-hit ones are the centre ray's
    marked, unmarked = ~as_one, ~as_full  # (where both colours agree, the pixel can be either)
    for name in ("Ambient Occlusion", "Shadow"):
        got = images["adaptive"][name]
        assert np.array_equal(got[unmarked], images["one"][name][unmarked])
        assert np.array_equal(got[marked], images["all"][name][marked])
    for name in ("Depth", "Normal", "Material Index"):
        assert np.array_equal(images["adaptive"][name], images["one"][name])


def test_the_standalone_runner_draws_the_same_adaptive_frame():
    import pytest

    pytest.importorskip("moderngl")
    from spheretracer.sdf_engine import standalone

    m = ((1.0, 0.0, 0.0, 0.6), (0.0, 0.0, -1.0, -7.5), (0.0, 1.0, 0.0, 1.5), (0.0, 0.0, 0.0, 1.0))
    sun = Light('SUN', (1.0, 1.0, 1.0), 3.0, direction=(0.3, 0.5, -0.8), size=0.1)
    base = Frame(Camera(m), Film(96, 54), Settings(), (sun,), step_scale=1 / ir.lipschitz(SCENE))
    ctx = frame.frame_context(base.camera, base.film, base.settings)
    runner = standalone.Runner()
    compiled = runner.compile(codegen.generate(SCENE))
    params = codegen.pack_params(SCENE, ctx)

    def draw(samples, threshold):
        settings = Settings(samples=samples, adaptive_threshold=threshold)
        return runner.render_frame(
            compiled, Frame(**{**base.__dict__, "settings": settings}), params
        )[0]["color"]

    one, full, adaptive = draw(1, 0.02), draw(4, 0.0), draw(4, 0.02)
    as_one = np.all(adaptive == one, axis=-1)
    as_full = np.all(adaptive == full, axis=-1)
    assert np.all(as_one | as_full)
    assert 0.4 < as_one.mean() < 0.95
    edge = np.abs(_toned(full) - _toned(one)).max(axis=-1) > 0.05
    assert edge.sum() > 25 and np.all(as_full[edge])
