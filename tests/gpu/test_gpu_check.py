"""A machine without a usable GPU gets one clear line, not an aborted process."""

import os
import subprocess
import sys
import textwrap

from spheretracer.sdf_engine.blender.gpu_check import missing_gpu
from support import ROOT


def test_this_machine_has_a_usable_gpu_path():
    assert missing_gpu() is None  # llvmpipe at least: CI renders everything through it


def test_a_missing_egl_library_is_named_in_one_line():
    message = missing_gpu("libEGL-does-not-exist.so.1")
    assert "libEGL-does-not-exist.so.1" in message and "\n" not in message


def test_without_egl_a_render_fails_with_that_line_instead_of_aborting(tmp_path):
    code = textwrap.dedent(f"""
        import os, sys
        sys.path.insert(0, {str(ROOT / "tools")!r})
        from addon_loader import load_addon
        load_addon().register()
        import bpy
        scene = bpy.context.scene
        scene.render.engine = "SPHERETRACER"
        scene.camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
        scene.collection.objects.link(scene.camera)
        try:
            bpy.ops.render.render()
            print("NO ERROR")
        except RuntimeError as error:
            print("RAISED", error)
        sys.stdout.flush()
        os._exit(0)
    """)
    env = dict(
        os.environ,
        SPHERETRACER_EGL="libEGL-does-not-exist.so.1",
        BLENDER_USER_RESOURCES=str(tmp_path),
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "RAISED" in done.stdout and "libEGL-does-not-exist.so.1" in done.stdout
