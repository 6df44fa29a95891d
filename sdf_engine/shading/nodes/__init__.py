"""One module a Blender shader node; each registers itself with types.shader_node."""
