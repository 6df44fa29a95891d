"""Acceleration against plain sphere tracing (Hart 1996), through a real render: the same
scene with Render Properties > Performance > Acceleration on and off sees the same bodies and
nearly the same picture. Detail below the pixel footprint differs by design (hits at half a
pixel's footprint fill sub-pixel holes), so this sponge has none that small. Folding the
values into the shader (final renders) changes nothing but the speed."""

import numpy as np
from spheretracer.sdf_engine.ir import node
from support import new_scene, render_passes


def _scene():
    sponge = node("transform", node("menger", iterations=3), location=(0.0, 0.0, 1.0))
    sponge = node("material", sponge, base_color=(0.9, 0.6, 0.3))  # its own material index
    columns = node(
        "repeat",
        node("transform", node("capsule"), location=(0.0, 0.0, 0.7)),
        spacing=(2.5, 2.5, 0.0),
    )
    return node("union", node("union", node("plane"), sponge), node("material", columns))


def test_accelerated_and_plain_tracing_see_the_same_scene(tmp_path):
    scene = new_scene(
        _scene(),
        size=(192, 108),
        camera_location=(0.0, -6.0, 2.5),
        camera_rotation=(1.45, 0.0, 0.0),
    )
    scene.view_layers[0].use_pass_z = True
    scene.view_layers[0].use_pass_material_index = True
    images = {}
    for on in (True, False):
        scene.sdf.accelerate = on
        images[on] = render_passes(scene, tmp_path / f"accelerate_{on}.exr")
    fast, plain = images[True], images[False]
    hit_fast, hit_plain = fast["Depth"][..., 0] < 1e9, plain["Depth"][..., 0] < 1e9
    assert 0.2 < hit_plain.mean() < 0.95
    assert (hit_fast == hit_plain).mean() >= 0.98  # edges may flip at the pixel footprint
    # The material pass skips far bodies too: the floor beside the sponge stays the floor.
    # Edge pixels may hit the body behind at the footprint: measured 0.989 (0.969 when hits
    # came at half the footprint), the same with the material pass's skipping taken out.
    index_fast, index_plain = fast["Material Index"][..., 0], plain["Material Index"][..., 0]
    assert len(np.unique(index_plain[hit_plain])) == 3
    assert (index_fast == index_plain)[hit_fast & hit_plain].mean() >= 0.95
    colour = np.clip(fast["Combined"][..., :3], 0, 1) - np.clip(plain["Combined"][..., :3], 0, 1)
    assert plain["Combined"][..., :3].std() > 0.02  # a picture, not a flat colour
    # A footprint is wide at 192 pixels: edges and far columns thicken by up to a quarter of a
    # pixel. Measured mean difference 0.018 (0.035 when hits came at half the footprint).
    assert np.mean(np.abs(colour)) < 0.05
    both = hit_fast & hit_plain
    depth = fast["Depth"][..., 0][both] / plain["Depth"][..., 0][both]
    # hits within a quarter of a pixel's footprint: 0.25 x 0.72 / 192 = 0.94e-3 of the
    # distance, more at grazing angles (measured median 0.67e-3)
    assert np.median(np.abs(depth - 1)) < 2e-3


def test_folded_constants_render_the_same_picture(tmp_path):
    scene = new_scene(
        _scene(), size=(96, 54), camera_location=(0.0, -6.0, 2.5), camera_rotation=(1.45, 0.0, 0.0)
    )
    images = {}
    for fold in (True, False):
        scene.sdf.fold_constants = fold
        images[fold] = render_passes(scene, tmp_path / f"fold_{fold}.exr")["Combined"]
    assert images[False][..., :3].std() > 0.02
    # the compiler may reorder folded arithmetic: float32 rounding, no more
    close = np.abs(images[True] - images[False]).max(axis=-1) < 1e-3
    assert close.mean() >= 0.995
