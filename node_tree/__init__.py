"""The Spheretracer node editor: tree type, sockets, nodes generated from the op registry, the
Add menu, and conversion of a tree to the scene IR with errors attached to nodes. Uses bpy."""

from . import menu, nodes, sockets, tree, version_update

_MODULES = (tree, sockets, nodes, menu, version_update)


def register() -> None:
    for module in _MODULES:
        module.register()


def unregister() -> None:
    for module in reversed(_MODULES):
        module.unregister()
