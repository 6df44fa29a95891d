"""Spheretracer: a Blender render engine that sphere-traces scenes of signed distance functions
built in a node editor. register()/unregister() only; nothing here touches the GPU."""


def register():
    from . import node_tree
    from .sdf_engine import blender

    node_tree.register()
    blender.register()


def unregister():
    from . import node_tree
    from .sdf_engine import blender

    blender.unregister()
    node_tree.unregister()
