"""The core imports without bpy, gpu or mathutils: the boundary is tested, not only written."""

import subprocess
import sys

from support import ROOT

CORE_MODULES = [
    "registry",
    "ir",
    "codegen",
    "evaluate",
    "camera",
    "frame",
    "reference",
    "shader",
    "demo",
]


def test_core_modules_import_with_bpy_gpu_and_mathutils_blocked():
    code = f"""
import sys
for blocked in ("bpy", "gpu", "mathutils", "gpu_extras"):
    sys.modules[blocked] = None  # any import of these now raises ImportError
sys.path.insert(0, {str(ROOT / "tools")!r})
from addon_loader import load_addon
load_addon()
import importlib
for name in {CORE_MODULES!r}:
    importlib.import_module("spheretracer.sdf_engine." + name)
from spheretracer.sdf_engine import registry
assert len(registry.all_ops()) > 0
print("ok")
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ok"
