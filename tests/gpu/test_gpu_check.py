"""A machine without a usable GPU gets one clear line, not an aborted process; and the EGL
probe runs only where Blender makes its context through EGL (Linux with OpenGL)."""

import os
import subprocess
import sys
import textwrap

import pytest
from spheretracer.sdf_engine.blender.gpu_check import missing_gpu, needs_egl_probe, selected_backend
from support import ROOT


def test_this_machine_has_a_usable_gpu_path():
    assert missing_gpu() is None  # llvmpipe at least: CI renders everything through it


def test_a_missing_egl_library_is_named_in_one_line():
    message = missing_gpu("libEGL-does-not-exist.so.1")
    assert "libEGL-does-not-exist.so.1" in message and "\n" not in message


def _run_without_egl(code: str, tmp_path) -> subprocess.CompletedProcess:
    """Runs `code` in a fresh Python whose EGL library is missing, with its own user folder."""
    env = dict(
        os.environ,
        SPHERETRACER_EGL="libEGL-does-not-exist.so.1",
        BLENDER_USER_RESOURCES=str(tmp_path),
    )
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=180
    )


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
    done = _run_without_egl(code, tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "RAISED" in done.stdout and "libEGL-does-not-exist.so.1" in done.stdout


@pytest.mark.parametrize(
    "platform, backend, probed",
    [
        ("linux", "OPENGL", True),
        ("freebsd14", "OPENGL", True),  # (X11 and EGL as on Linux)
        ("linux", "VULKAN", False),
        ("win32", "OPENGL", False),  # WGL
        ("win32", "VULKAN", False),
        ("darwin", "METAL", False),
        ("darwin", "OPENGL", False),  # (a macOS preference left from Blender 3)
    ],
)
def test_only_linux_with_opengl_probes_egl(platform, backend, probed):
    assert needs_egl_probe(platform, backend) is probed


def test_the_command_lines_gpu_backend_overrides_the_preference():
    assert selected_backend(["blender", "-b", "f.blend", "-f", "1"], "OPENGL") == "OPENGL"
    assert selected_backend(["blender", "--gpu-backend", "vulkan", "-b"], "OPENGL") == "VULKAN"
    assert selected_backend(["blender", "-b", "--gpu-backend"], "VULKAN") == "VULKAN"


def _render_as(platform: str, argv_extra: list[str], tmp_path) -> subprocess.CompletedProcess:
    """A headless render of a sphere in a fresh process that believes it runs on `platform`
    (sys.platform while the add-on registers) with a libEGL that does not exist, so any EGL
    probe would refuse it; the render itself runs on this machine's real context."""
    code = textwrap.dedent(f"""
        import os, sys
        sys.path.insert(0, {str(ROOT / "tools")!r})
        sys.path.insert(0, {str(ROOT / "tests")!r})
        from addon_loader import load_addon
        import bpy
        real, sys.platform = sys.platform, {platform!r}
        sys.argv += {argv_extra!r}
        load_addon().register()
        sys.platform = real
        from spheretracer.sdf_engine.ir import node
        from support import new_scene, render_passes
        from pathlib import Path
        scene = new_scene(node("sphere", radius=1.0), size=(16, 16))
        image = render_passes(scene, Path({str(tmp_path / "out.exr")!r}))["Combined"]
        print("CENTRE", float(image[8, 8, :3].mean()), "ALPHA", float(image[8, 8, 3]))
        sys.stdout.flush()
        os._exit(0)
    """)
    return _run_without_egl(code, tmp_path)


@pytest.mark.parametrize(
    "platform, argv_extra",
    [("win32", []), ("darwin", []), ("linux", ["--gpu-backend", "vulkan"])],
    ids=["windows", "macos", "linux-vulkan"],
)
def test_a_headless_render_off_egl_skips_the_probe_and_renders(platform, argv_extra, tmp_path):
    done = _render_as(platform, argv_extra, tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "no usable GPU" not in done.stdout + done.stderr
    words = done.stdout.split()
    centre, alpha = float(words[words.index("CENTRE") + 1]), float(words[words.index("ALPHA") + 1])
    assert alpha == 1.0 and centre > 0.05  # the sphere, lit: not a refused or black frame
