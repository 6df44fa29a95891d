"""OpenVDB's Python module, found where this Blender keeps it, and BakeError, which a bake
(bake.py) or a mesh's distance grid (grids.py) reports without it. A module of its own, as
both need it and bake.py imports the evaluator, which imports codegen, which reads grids.py
(through registry and ir). Imports nothing of the package."""

from __future__ import annotations


class BakeError(ValueError):
    """The bake cannot run: a message for the operator's report."""


def openvdb_module():
    """OpenVDB's Python module: `openvdb` in Blender 4.4 and later (after bpy exposes its
    bundled modules), `pyopenvdb` before. -> the module, or a BakeError saying what is missing."""
    try:
        import bpy

        bpy.utils.expose_bundled_modules()  # why: pip bpy 4.5/5.0 keep openvdb off sys.path
    except (ImportError, AttributeError):
        pass
    for name in ("openvdb", "pyopenvdb"):
        try:
            return __import__(name)
        except ImportError:
            continue
    raise BakeError("this Blender has no OpenVDB Python module (openvdb or pyopenvdb)")
