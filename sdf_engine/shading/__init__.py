"""Blender's shader nodes on SDF bodies. A Blender material's node tree, read by
node_tree/shader_tree.py, becomes a `Graph` (graph.py) that a Material node carries; the
material pass calls the graph's GLSL function where it would call the node's own opMaterial.
One file a node type under nodes/ (its sockets, GLSL and numpy twin, types.py), as the SDF ops
are under ops/."""

from .graph import GNode, Graph, Link
from .types import all_types, for_blender, get

__all__ = ["Graph", "GNode", "Link", "all_types", "for_blender", "get"]
