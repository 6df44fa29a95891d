"""The node tree type's id (its bl_idname, stored in every file with a Spheretracer tree), in a
module of its own: the nodes poll for it and the tree's update calls into the nodes, so neither
holds it for the other. Imports nothing."""

TREE_IDNAME = "SDFNodeTree"
