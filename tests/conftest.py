"""Shared test set-up: the repository imported as the package `spheretracer` (as Blender
loads an extension), and Blender's user resources pointed at a temporary folder before bpy is
imported, so no test reads or writes the real user configuration."""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(TESTS))

os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="spheretracer-user-")

import gpu_backend  # noqa: E402
from addon_loader import load_addon  # noqa: E402

# SPHERETRACER_GPU_BACKEND=vulkan (make test-vulkan): the session's GPU on Vulkan, chosen
# before anything creates a GPU context (the pip module has no switch: tools/gpu_backend.py;
# tests/gpu/test_vulkan.py checks that renders ran on it)
gpu_backend.prepare_session()

load_addon()


import pytest  # noqa: E402


@pytest.fixture(scope="session")
def addon():
    """The add-on registered into the pip bpy module, once for the whole session."""
    pytest.importorskip("bpy", reason="needs the pip bpy module (make test installs it)")
    import spheretracer

    spheretracer.register()
    yield spheretracer
    spheretracer.unregister()


def pytest_sessionfinish(session, exitstatus):
    session.config.sdf_exitstatus = int(exitstatus)


def pytest_unconfigure(config):
    # why: bpy 4.5 can hang in its exit-time cleanup after GPU rendering (seen with the 4.5 LTS
    # suite); once pytest has reported everything, leave without that cleanup
    bpy = sys.modules.get("bpy")
    if bpy is not None and bpy.app.version < (5, 0, 0):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(getattr(config, "sdf_exitstatus", 0))
