"""The RenderEngine: a thin adapter that forwards to the final-render session (like Cycles'
CyclesRender); heavy modules are imported when a render starts, not at register time."""

import traceback

import bpy

ENGINE_ID = "SPHERETRACER"


class SDFRenderEngine(bpy.types.RenderEngine):
    bl_idname = ENGINE_ID
    bl_label = "Spheretracer"
    bl_use_gpu_context = True  # why: the gpu module works in background mode only inside this
    bl_use_preview = False
    bl_use_postprocess = True

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)  # why: required since Blender 4.4
        self.session = None

    def render(self, depsgraph):
        from .final import FinalRender

        self.session = FinalRender(self)
        try:
            self.session.render(depsgraph)
        except Exception as error:  # why: an uncaught error would leave a silent black frame
            traceback.print_exc()
            self.session.fail(f"internal error, please report it: {type(error).__name__}: {error}")

    def update_render_passes(self, scene=None, renderlayer=None):
        from .passes import list_passes

        for spec in list_passes(renderlayer):
            self.register_pass(
                scene, renderlayer, spec.name, spec.channels, spec.chan_id, spec.type
            )


def register() -> None:
    bpy.utils.register_class(SDFRenderEngine)


def unregister() -> None:
    bpy.utils.unregister_class(SDFRenderEngine)
