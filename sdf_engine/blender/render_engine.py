"""The RenderEngine: a thin adapter that forwards to the final-render session and to the
viewport session (like Cycles' CyclesRender); heavy modules are imported when a render or a
viewport starts, not at register time."""

import atexit
import sys
import traceback

import bpy

from .ids import ENGINE_ID


class SDFRenderEngine(bpy.types.RenderEngine):
    bl_idname = ENGINE_ID
    bl_label = "Spheretracer"
    bl_use_gpu_context = True  # why: the gpu module works in background mode only inside this
    bl_use_preview = False
    # why: the Shader Editor then shows Blender's own shader nodes for this engine, the
    # materials a Material node's Blender Material compiles (node_tree/shader_tree.py)
    bl_use_shading_nodes_custom = False
    bl_use_postprocess = True
    bl_use_spherical_stereo = True  # why: panoramic stereo eyes offset each ray (camera.glsl)

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)  # why: required since Blender 4.4
        self.session = None

    def render(self, depsgraph):
        from .bake import take_gpu_job
        from .final import FinalRender
        from .gpu_check import context_problem

        problem = context_problem()
        if problem is not None:
            _refuse(self, problem)
            return
        job = take_gpu_job()
        if job is not None:  # a bake in background mode borrows this GPU context (bake.py)
            job()
            return
        self.session = FinalRender(self)
        try:
            self.session.render(depsgraph)
        except Exception as error:  # why: an uncaught error would leave a silent black frame
            traceback.print_exc()
            self.session.fail(f"internal error, please report it: {type(error).__name__}: {error}")

    def _viewport(self):
        from .viewport import ViewportSession

        if not isinstance(self.session, ViewportSession):
            self.session = ViewportSession(self)
        return self.session

    def view_update(self, context, depsgraph):
        from .viewport import redraw_node_editors

        try:
            session = self._viewport()
            error = session.error
            session.sync(depsgraph)
            if session.error != error:  # node editors show errors on the nodes
                redraw_node_editors(context)
        except Exception as error:  # why: an error here must not take the viewport down
            traceback.print_exc()
            self.update_stats("", f"Spheretracer: internal error: {error}")

    def view_draw(self, context, depsgraph):
        from .view import view_from_context
        from .viewport import redraw_node_editors

        try:
            session = self._viewport()
            if not session.synced:  # Blender calls view_update first; this is the fallback
                session.sync(depsgraph)
            scene = depsgraph.scene
            view = view_from_context(context, scene, self.get_preview_pixel_size(scene))
            error = session.error
            if session.draw(view, scene):
                self.tag_redraw()
            if session.error != error:  # a shader that failed to compile
                redraw_node_editors(context)
        except Exception as error:  # why: as in view_update; the text says what happened
            traceback.print_exc()
            self.update_stats("", f"Spheretracer: internal error: {error}")

    def update_render_passes(self, scene=None, renderlayer=None):
        from .passes import list_passes

        for spec in list_passes(renderlayer):
            self.register_pass(
                scene, renderlayer, spec.name, spec.channels, spec.chan_id, spec.type
            )


def _refuse(engine, problem: str) -> None:
    """A render that cannot start: one line in the log (a farm's), the report and the image."""
    message = f"Spheretracer: {problem}"
    print(message)
    engine.report({'ERROR'}, message)
    engine.error_set(message)


def _without_gpu(problem: str) -> type:
    """The engine as registered where headless EGL cannot work: Blender would abort the process
    creating the GPU context, so this one asks for none and reports the problem instead."""

    def render(self, depsgraph):
        _refuse(self, problem)

    return type(
        "SDFRenderEngine", (SDFRenderEngine,), {"bl_use_gpu_context": False, "render": render}
    )


_REGISTERED: list[type] = []


def _release_gpu_objects() -> None:
    """gpu_runtime.release_gpu_objects, where a render or the viewport loaded it."""
    runtime = sys.modules.get(f"{__package__}.gpu_runtime")
    if runtime is not None:
        runtime.release_gpu_objects()


def register() -> None:
    from .gpu_check import headless_problem, selected_backend

    # Only headless sessions create their context through EGL; a UI session has its window's.
    backend = selected_backend(preference=bpy.context.preferences.system.gpu_backend)
    problem = headless_problem(sys.platform, backend) if bpy.app.background else None
    _REGISTERED[:] = [_without_gpu(problem) if problem else SDFRenderEngine]
    bpy.utils.register_class(_REGISTERED[0])
    # why here: registered after `import bpy`, so it runs before bpy's own exit handler
    # (atexit calls the last registered first), while the GPU backend still exists
    atexit.register(_release_gpu_objects)


def unregister() -> None:
    atexit.unregister(_release_gpu_objects)
    _release_gpu_objects()
    bpy.utils.unregister_class(_REGISTERED.pop())
