"""The render engine's id (its bl_idname, stored in every file that renders with it), in a
module of its own: the engine, its panels, the bake and the demo scene read it, and the engine
imports the bake back (a bake in background mode borrows its GPU context). Imports nothing."""

ENGINE_ID = "SPHERETRACER"
