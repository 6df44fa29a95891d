"""Input nodes: values resolved on the CPU when a tree is converted (never GLSL)."""
