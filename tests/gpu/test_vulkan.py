"""The Vulkan backend (Mesa's lavapipe on a machine without a GPU; `make test-vulkan`): the
session runs on the backend SPHERETRACER_GPU_BACKEND asks for, and Vulkan draws the images
OpenGL draws, on the demo scene and the speed benchmark's scenes."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import gpu_backend  # (tools/, on the path from conftest)
import numpy as np
import pytest
from support import ROOT, read_exr, run_in_gpu_context, save_failure

SCRIPT = ROOT / "tests" / "gpu" / "backend_renders.py"
# Why 1/255: one step of an 8-bit display value, the least a viewer could see. Why a few
# pixels may exceed it: the two backends compile the same GLSL through different compilers
# (Mesa's GLSL front end; Blender's shaderc to SPIR-V, then lavapipe), whose floats differ in
# the last bits nearly everywhere (most pixels by 1e-7 to 1e-5). Where a shadow or reflection
# ray grazes a fractal's detail, or a camera ray an edge, one ulp decides whether it meets the
# surface: measured (Mesa 22.3.6) at 0 to 28 pixels an image, at most 0.05% of one (7 of
# S3_mandelbulb's 14,400), nearly all with the same primary hit (depth and normal equal) and
# another shadow or reflection, up to 1.0 apart. A difference of the programs (a layout,
# a resource binding, an uninitialised value) changes whole regions, so more than
# OUTLIER_SHARE of the pixels beyond TOLERANCE fails, as does any image whose mean difference
# exceeds MEAN_TOLERANCE.
TOLERANCE = 1.0 / 255.0
OUTLIER_SHARE = 0.001
MEAN_TOLERANCE = 1e-4


def test_the_session_renders_on_the_backend_it_asked_for():
    """A selection that Blender silently ignored (a renamed function, a fallback) would run
    the Vulkan suite on OpenGL: the gpu module says which one the renders use."""
    import gpu

    expected = (gpu_backend.requested() or "opengl").upper()
    assert run_in_gpu_context([gpu.platform.backend_type_get]) == [expected]


def test_an_unknown_backend_or_a_missing_vulkan_driver_is_named(monkeypatch):
    with pytest.raises(gpu_backend.BackendError, match="unknown GPU backend 'metal2'"):
        gpu_backend.select_backend("metal2")
    monkeypatch.setattr(gpu_backend.ctypes.util, "find_library", lambda name: None)
    with pytest.raises(gpu_backend.BackendError, match="libvulkan.so.1 is not installed"):
        gpu_backend.select_backend("vulkan")


def test_the_backend_functions_are_in_the_modules_symbol_table():
    names = (gpu_backend.SET_OVERRIDE, gpu_backend.DETECT, gpu_backend.SELECTION_GET,
             gpu_backend.ACTIVE_GET, gpu_backend.ANCHOR)  # fmt: skip
    values = gpu_backend.symbol_values(gpu_backend.module_path(), names)
    assert len(values) == len(names) and all(values.values())


def test_choosing_another_backend_once_the_gpu_runs_is_refused():
    import gpu

    run_in_gpu_context([gpu.platform.backend_type_get])  # the GPU runs from here on
    other = "opengl" if gpu_backend.requested() == "vulkan" else "vulkan"
    if other == "vulkan" and gpu_backend.lavapipe_problem():
        pytest.skip("no Vulkan driver to ask for")
    with pytest.raises(gpu_backend.BackendError, match="too late"):
        gpu_backend.select_backend(other)


def _render(backend: str, out) -> subprocess.Popen:
    env = dict(os.environ)
    env.pop("SPHERETRACER_GPU_BACKEND", None)  # the child chooses its own
    return subprocess.Popen(
        [sys.executable, str(SCRIPT), backend, str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=ROOT,
    )


def _finish(process: subprocess.Popen, backend: str) -> dict:
    stdout, stderr = process.communicate(timeout=300)
    assert process.returncode == 0, f"{backend} renders failed:\n{stdout[-2000:]}\n{stderr[-3000:]}"
    return json.loads(stdout.strip().splitlines()[-1])


def test_vulkan_renders_the_same_images_as_opengl(tmp_path):
    """The demo (at 50%: 640x360) and the five bench scenes (at 160x90), each rendered in a
    process on OpenGL and in one on Vulkan: the Combined pass within TOLERANCE but for a few
    pixels where one ulp decides a ray's hit (see TOLERANCE)."""
    problem = gpu_backend.lavapipe_problem()
    if problem:
        pytest.skip(f"no Vulkan here ({problem}); make test-vulkan installs Mesa's lavapipe")
    # both at once: compiling is single-threaded, so two processes use the two cores better
    processes = {b: _render(b, tmp_path / b) for b in ("opengl", "vulkan")}
    results = {b: _finish(p, b) for b, p in processes.items()}
    assert results["opengl"]["backend"] == "OPENGL"
    assert results["vulkan"]["backend"] == "VULKAN"
    assert results["opengl"]["seconds"].keys() == results["vulkan"]["seconds"].keys()
    report, failed = {}, {}
    for name in results["opengl"]["seconds"]:
        gl = read_exr(tmp_path / "opengl" / f"{name}.exr")
        vk = read_exr(tmp_path / "vulkan" / f"{name}.exr")
        a, b = gl["Combined"], vk["Combined"]
        assert a.shape == b.shape and np.isfinite(a).all() and np.isfinite(b).all()
        difference = np.abs(a - b)
        beyond = difference.max(axis=-1) > TOLERANCE
        report[name] = {
            "max": round(float(difference.max()), 6),
            "mean": float(difference.mean()),
            "pixels_beyond_1/255": int(beyond.sum()),
            "share_beyond": round(float(beyond.mean()), 5),
        }
        if beyond.mean() > OUTLIER_SHARE or difference.mean() > MEAN_TOLERANCE:
            failed[name] = report[name]  # and the evidence, for a person to look at:
            evidence = {"opengl": a, "vulkan": b, "difference": a - b, "beyond": beyond * 1.0}
            for p in ("Depth", "Normal"):
                evidence.update({f"opengl_{p}": gl[p], f"vulkan_{p}": vk[p]})
            save_failure(f"vulkan_{name}", evidence)
    print("|OpenGL - Vulkan| of Combined:", json.dumps(report, indent=1))
    print("seconds:", json.dumps({b: r["seconds"] for b, r in results.items()}))
    assert not failed, f"Vulkan draws other images than OpenGL (test_failures/vulkan_*): {failed}"
