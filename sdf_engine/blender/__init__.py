"""The Blender adapter of the engine: settings, panels, scene extraction, the GPU runtime and
the RenderEngine. The only part of sdf_engine that imports bpy and gpu (gpu only when drawing)."""

from . import bake, properties, render_engine, ui

_MODULES = (properties, render_engine, ui, bake)


def register() -> None:
    for module in _MODULES:
        module.register()


def unregister() -> None:
    for module in reversed(_MODULES):
        module.unregister()
