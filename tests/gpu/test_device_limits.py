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


def _limits_on(backend, monkeypatch):
    """device_limits() as a device of `backend` would find them (asked in a GPU context)."""
    import gpu
    from support import run_in_gpu_context

    monkeypatch.setattr(gpu_runtime, "_LIMITS", [])
    if backend is not None:
        monkeypatch.setattr(gpu.platform, "backend_type_get", lambda: backend)
    return run_in_gpu_context([gpu_runtime.device_limits])[0]


def test_opengl_asks_the_driver_how_large_a_uniform_block_may_be(monkeypatch):
    limits = _limits_on(None, monkeypatch)
    assert limits.color_targets == 8
    assert limits.uniform_slots == 65536 // 16  # llvmpipe's GL_MAX_UNIFORM_BLOCK_SIZE


@pytest.mark.parametrize("backend", ['VULKAN', 'METAL'])
def test_vulkan_and_metal_keep_to_the_portable_limits(backend, monkeypatch):
    limits = _limits_on(backend, monkeypatch)
    assert limits.color_targets == shader.PAGE_SIZE
    assert limits.uniform_slots * 16 == 16384  # the 16 KiB Vulkan and OpenGL 4.3 guarantee


def test_a_block_beyond_the_devices_uniform_limit_is_read_from_the_data_texture():
    from spheretracer.sdf_engine import codegen

    bodies = [node("transform", node("sphere"), location=(i, 0, 0)) for i in range(12)]
    root = bodies[0]
    for i, body in enumerate(bodies[1:]):  # distinct topologies: inlined, each its own slots
        root = node("union", root, node("round", body) if i % 2 else body)
    size = codegen.block_size(root)
    assert not codegen.generate(root, uniform_slots=size).params_in_data
    assert codegen.generate(root, uniform_slots=size - 1).params_in_data
    portable = codegen.generate(root).params_in_data  # (16 KiB unless told)
    assert portable == (size > codegen.PORTABLE_UNIFORM_SLOTS)
