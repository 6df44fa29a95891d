"""Devices with the portable limits: four colour targets a draw (Vulkan's guarantee, and 512
bits a pixel on Apple GPUs). The outputs then go out in pages of draws, with the same images."""

import numpy as np
import pytest
from spheretracer.sdf_engine import shader
from spheretracer.sdf_engine.blender import final, gpu_runtime
from spheretracer.sdf_engine.blender.passes import PASSES, owner_and_name
from spheretracer.sdf_engine.ir import node
from support import new_scene, render_passes


def _every_pass(scene):
    layer = scene.view_layers[0]
    for spec in PASSES:
        if spec.flag is not None:
            owner, name = owner_and_name(layer, spec.flag)
            setattr(owner, name, True)


def _scene(integrator):
    glowing = node(
        "material",
        node("transform", node("box", half_size=(0.4, 0.4, 0.4)), location=(0.6, 0, 0)),
        base_color=(0.1, 0.2, 0.9),
        emission=(1.0, 0.5, 0.2),
        emission_strength=2.0,
    )
    red = node("material", node("sphere", radius=0.7), base_color=(0.9, 0.1, 0.1))
    scene = new_scene(node("union", red, glowing), size=(48, 32))
    scene.sdf.integrator = integrator
    scene.sdf.samples = 4
    scene.sdf.use_denoising = integrator == 'PATH'  # (reads the albedo page too)
    _every_pass(scene)
    return scene


def test_outputs_are_drawn_in_pages_of_four_targets():
    assert shader.output_pages(True) == (shader.OUTPUTS[:4], shader.OUTPUTS[4:])
    assert all(len(page) <= shader.PAGE_SIZE for page in shader.output_pages(True))
    assert shader.output_pages(False) == (shader.OUTPUTS,)


@pytest.mark.parametrize("integrator", ['DIRECT', 'PATH'])
def test_every_pass_on_a_four_target_device_equals_one_draw_to_the_bit(
    integrator, tmp_path, monkeypatch
):
    whole = render_passes(_scene(integrator), tmp_path / "whole.exr")
    assert gpu_runtime.device_limits().color_targets >= len(shader.OUTPUTS)  # (llvmpipe: 8)
    # a device of four targets, with a cache of its own: its programs are the paged ones
    four = gpu_runtime.DeviceLimits(color_targets=4)
    monkeypatch.setattr(gpu_runtime, "device_limits", lambda: four)
    monkeypatch.setattr(final, "SHADERS", gpu_runtime.ShaderCache())
    paged = render_passes(_scene(integrator), tmp_path / "paged.exr")
    assert all(compiled.paged for compiled in final.SHADERS._shaders.values())
    assert set(paged) == set(whole) and "Emission" in whole and "Denoising Albedo" in whole
    for name in whole:
        assert np.array_equal(paged[name], whole[name]), name
    assert whole["Emission"].max() > 0.5 and whole["Combined"][..., 3].max() == 1.0
