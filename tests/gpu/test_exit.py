"""A bpy process that rendered, drew the viewport or baked ends cleanly: the add-on frees its
GPU objects before bpy tears the GPU backend down (gpu_runtime.release_gpu_objects), so no
"Not freed memory blocks" report and no crash at exit (test_viewport.py alone ended with a
segmentation fault, exit 139, after all its tests had passed)."""

import os
import subprocess
import sys
import textwrap

import bpy
import pytest
from support import ROOT


def _run(args, tmp_path, timeout=300):
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path))
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, env=env, timeout=timeout
    )


@pytest.mark.skipif(
    bpy.app.version < (5, 0, 0),
    reason="bpy 4.5 hangs in its own exit after any GPU render, the add-on's or not (measured: "
    "the code before this change too; tests/conftest.py leaves 4.5 sessions by os._exit)",
)
def test_a_process_that_rendered_and_baked_exits_with_everything_freed(tmp_path):
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(ROOT / "tools")!r})
        sys.path.insert(0, {str(ROOT / "tests")!r})
        import gpu_backend
        gpu_backend.prepare_session()  # (make test-vulkan: on Vulkan too)
        from addon_loader import load_addon
        load_addon().register()
        import bpy
        from pathlib import Path
        from spheretracer.sdf_engine.ir import node
        from support import new_scene, render_passes
        scene = new_scene(node("sphere"), size=(16, 16))
        render_passes(scene, Path({str(tmp_path / "out.exr")!r}))
        bpy.ops.spheretracer.bake_mesh(voxel_size=0.1)
        print("RENDERED AND BAKED", len(bpy.data.meshes))
    """)  # (no os._exit: the process ends as any pipeline's does)
    done = _run(["-c", code], tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "RENDERED AND BAKED 1" in done.stdout
    assert "Not freed memory blocks" not in done.stderr, done.stderr[-3000:]


def test_the_viewport_tests_alone_exit_with_status_zero(tmp_path):
    done = _run(
        ["-m", "pytest", str(ROOT / "tests/gpu/test_viewport.py"), "-q", "-p", "no:cacheprovider"],
        tmp_path,
        timeout=900,
    )
    assert done.returncode == 0, (done.returncode, done.stdout[-2000:], done.stderr[-2000:])
    assert " passed" in done.stdout


def test_every_process_cache_of_gpu_objects_is_released(tmp_path):
    from spheretracer.sdf_engine.blender import display, final, gpu_runtime
    from spheretracer.sdf_engine.ir import node
    from support import new_scene, render_passes

    caches = [final.SHADERS, display._DISPLAY_SHADERS, gpu_runtime._MASK_RESOURCES]
    assert all(any(c is kept for kept in gpu_runtime._PROCESS_CACHES) for c in caches)
    scene = new_scene(node("sphere"), size=(8, 8))
    scene.sdf.samples = 4  # (the adaptive pass: its mask program is kept too)
    render_passes(scene, tmp_path / "cached.exr")
    assert final.SHADERS.cached(next(iter(final.SHADERS._shaders))) is not None
    gpu_runtime.release_gpu_objects()
    assert not final.SHADERS._shaders and not gpu_runtime._MASK_RESOURCES
