"""A final render (F12, `blender -b -f`, `bpy.ops.render.render()`): scene -> IR and frame
data -> shader -> tiles -> render result passes, with progress, cancellation and errors."""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from ...node_tree.to_ir import TreeError, convert
from .. import codegen, ir
from ..frame import Frame, frame_context
from . import denoise, extract, gpu_runtime
from .passes import list_passes
from .properties import settings_of

DENOISE_GUIDES = ("color", "normal", "albedo")  # the tracer outputs the denoiser reads
# why one per process: compiled shaders outlive a render
SHADERS = gpu_runtime.process_cache(gpu_runtime.ShaderCache())


class FinalRender:
    def __init__(self, engine):
        self.engine = engine
        self.samples_done = None  # path tracing: (fewest samples of a tile, most)

    def fail(self, message: str) -> None:
        # report(ERROR) makes bpy.ops.render.render() raise; error_set shows it over the image
        self.engine.report({'ERROR'}, f"Spheretracer: {message}")
        self.engine.error_set(f"Spheretracer: {message}")

    def render(self, depsgraph) -> None:
        scene = depsgraph.scene_eval
        warnings: list[str] = []
        try:
            film = extract.film_of(scene)
            used: set[str] = set()
            context = extract.scene_context_of(depsgraph, used)
            conversion = convert(extract.tree_of(depsgraph), context)
            lights = extract.lights_of(depsgraph, warnings)
            world = extract.world_color_of(scene, warnings)
        except (TreeError, extract.SceneError) as error:
            self.fail(str(error))
            return
        warnings += conversion.warnings
        undrawn = extract.undrawn_warning(depsgraph, used)
        warnings += [undrawn] if undrawn else []
        for warning in warnings:
            self.engine.report({'WARNING'}, f"Spheretracer: {warning}")
        root = conversion.root
        settings = settings_of(scene, root)
        program = None
        views = self._views(depsgraph.view_layer)
        for index, view in enumerate(views):
            if len(views) > 1 or view:  # (Output Properties > Views: each its own camera)
                self.engine.active_view_set(view)
            try:
                camera = extract.camera_of(depsgraph, self.engine)
            except extract.SceneError as error:
                self.fail(f"view \"{view}\": {error}" if view else str(error))
                return
            frame = Frame(
                camera,
                film,
                settings,
                lights,
                world,
                extract.zenith_color_of(scene),
                step_scale=1.0 / ir.lipschitz(root),
            )
            program = self._render_view(depsgraph, root, frame, (view, index, len(views)), program)
            if program is None or self.engine.test_break():
                return
        cut = self.samples_done is not None and self.samples_done[0] < settings.samples
        if cut and not self.engine.test_break():
            fewest, _ = self.samples_done
            self.engine.report(
                {'INFO'},
                f"Spheretracer: the time limit stopped the render at {fewest} of "
                f"{settings.samples} samples",
            )

    def _views(self, view_layer) -> list[str]:
        """The views the render result holds: Stereo 3D's left and right, Multi-View's own,
        else one unnamed view (Output Properties > Views), as Cycles finds them."""
        result = self.engine.begin_result(0, 0, 1, 1, layer=view_layer.name)
        names = [view.name for view in result.views]
        self.engine.end_result(result, cancel=True)
        return names or [""]

    def _render_view(self, depsgraph, root, frame: Frame, view: tuple, program=None):
        """One view's frame: its parameters (the LOD operator reads the camera), motion and
        shader, traced into the result. -> the program (a later view with no motion and the
        same folded constants reuses it), or None after an error was reported."""
        scene, settings, camera, film = (
            depsgraph.scene_eval,
            frame.settings,
            frame.camera,
            frame.film,
        )
        ctx = frame_context(camera, film, settings)
        motion = None
        if scene.render.use_motion_blur and settings.probe_slices == 0:
            try:
                motion = self._motion(depsgraph, root, film, settings)
            except (TreeError, extract.SceneError) as error:
                self.fail(f"at the shutter's open or close: {error}")
                return None
        constants = codegen.constant_slots(root, ctx) if scene.sdf.fold_constants else None
        if motion is None:
            params, params_end = codegen.pack_params(root, ctx), None
        else:
            camera_open, camera_close, params, params_end = motion
            frame = replace(frame, camera=camera_open, camera_end=camera_close)
            if constants:  # only values that hold still fold
                constants = {
                    i: params[i] for i in constants if np.array_equal(params[i], params_end[i])
                }
        program = codegen.generate(
            root,
            constants,
            probe=settings.probe_slices > 0,
            path_tracing=settings.integrator == 'PATH',
            motion=motion is not None,
            coverage=settings.coverage_traced,
            uniform_slots=gpu_runtime.device_limits().uniform_slots,
        )
        self.engine.update_stats("", "Compiling shader")
        try:
            compiled = SHADERS.get(program)
        except gpu_runtime.ShaderError as error:
            self.fail(f"internal error, please report it: {error}")
            return None
        self._trace(compiled, frame, params, depsgraph.view_layer, scene, params_end, view)
        return program

    def _motion(self, depsgraph, root, film, settings):
        """Render Properties > Motion Blur: the scene at the shutter's open and close, as
        (camera, camera, parameters, parameters), or None where the tree changes its shape
        within the shutter (a warning; no blur). The engine's frame_set re-evaluates the
        depsgraph at each time (animation, drivers, simulations) and puts the frame back."""
        scene = depsgraph.scene_eval
        r = scene.render
        start = {'START': 0.0, 'CENTER': -0.5, 'END': -1.0}.get(r.motion_blur_position, -0.5)
        frame, subframe = scene.frame_current, scene.frame_subframe
        found = []
        try:
            for offset in (start, start + 1.0):
                time = frame + subframe + offset * r.motion_blur_shutter
                whole = math.floor(time)
                self.engine.frame_set(whole, time - whole)
                camera = extract.camera_of(depsgraph, self.engine)
                context = extract.scene_context_of(depsgraph)
                shape = convert(extract.tree_of(depsgraph), context).root
                found.append((camera, shape, frame_context(camera, film, settings)))
        finally:
            self.engine.frame_set(frame, subframe)
        (camera_open, opened, ctx_open), (camera_close, closed, ctx_close) = found
        key = ir.topology_key(root)
        try:
            if ir.topology_key(opened) != key:  # (the program is the frame's)
                raise codegen.MotionError("its nodes or menus differ")
            slots = gpu_runtime.device_limits().uniform_slots
            p_open, p_close = codegen.pack_motion(opened, ctx_open, closed, ctx_close, slots)
        except codegen.MotionError as error:
            self.engine.report(
                {'WARNING'},
                f"Spheretracer: the node tree changes its shape within the shutter ({error}): "
                "rendered without motion blur",
            )
            return None
        return camera_open, camera_close, p_open, p_close

    def _trace(
        self,
        compiled,
        frame: Frame,
        params: np.ndarray,
        view_layer,
        scene,
        params_end=None,
        view: tuple = ("", 0, 1),
    ) -> None:
        """Draws the frame tile by tile into the render result's view `view` = (name, index,
        count), with progress over all views, cancellation and the time limit."""
        film = frame.film
        view_name, index, views = view
        label = f"View {view_name} | " if view_name else ""
        tile_size = scene.sdf.tile_size
        total = len(list(gpu_runtime.tiles(film.width, film.height, tile_size)))
        specs = list(list_passes(view_layer))
        done = 0
        started = time.perf_counter()
        samples = frame.settings.samples
        # path tracing's time limit: each tile's share of it, by its pixels
        limit = scene.sdf.time_limit
        per_pixel = limit / (film.width * film.height) if limit > 0.0 else None
        tile_started = [started]

        def on_sample(tile: gpu_runtime.Tile, count: int) -> bool:
            elapsed = time.perf_counter() - started
            self.engine.update_progress((index + (done + count / samples) / total) / views)
            self.engine.update_stats(
                "",
                f"{label}Sample {count}/{samples} | Tile {done + 1}/{total} | {elapsed:.2f} s",
            )
            spent = time.perf_counter() - tile_started[0]
            going = not self.engine.test_break() and (
                per_pixel is None or spent < per_pixel * tile.width * tile.height
            )
            if not going or count == samples:
                fewest, most = self.samples_done or (count, count)
                self.samples_done = (min(fewest, count), max(most, count))
            return going

        # Denoise: the whole frame's passes are kept, denoised once every tile is in, and
        # written again (a result over a region replaces all of its passes)
        kept: dict[str, np.ndarray] | None = {} if scene.sdf.use_denoising else None

        def write(x, y, width, height, images) -> None:
            result = self.engine.begin_result(
                x, y, width, height, layer=view_layer.name, view=view_name
            )
            layer = result.layers[0]
            for spec in specs:
                rect = layer.passes.find_by_name(spec.name, view_name)
                if rect is not None:
                    values = images[spec.target][..., list(spec.components)]
                    rect.rect.foreach_set(np.ascontiguousarray(values, dtype=np.float32).ravel())
            self.engine.end_result(result)

        def on_tile(tile: gpu_runtime.Tile, images: dict[str, np.ndarray]) -> bool:
            nonlocal done
            tile_started[0] = time.perf_counter()
            write(tile.x, tile.y, tile.width, tile.height, images)
            if kept is not None:
                for name, image in images.items():
                    whole = kept.setdefault(
                        name, np.zeros((film.height, film.width, 4), np.float32)
                    )
                    whole[tile.y : tile.y + tile.height, tile.x : tile.x + tile.width] = image
            done += 1
            self.engine.update_progress((index + done / total) / views)
            elapsed = time.perf_counter() - started
            self.engine.update_stats("", f"{label}Tile {done}/{total} | {elapsed:.2f} s")
            return not self.engine.test_break()

        needed = {spec.target for spec in specs} | (
            set(DENOISE_GUIDES) if kept is not None else set()
        )
        outputs = tuple(name for name in gpu_runtime.TARGETS if name in needed)
        gpu_runtime.draw_tiles(
            compiled, frame, params, tile_size, on_tile, outputs, on_sample, params_end
        )
        if kept is not None and done == total:
            self.engine.update_stats("", "Denoising")
            try:
                count = self.samples_done[0] if self.samples_done else samples
                kept["color"] = denoise.denoise(
                    kept["color"],
                    kept["normal"][..., :3],
                    kept["albedo"][..., :3],
                    count,
                    scene,
                    view_layer,
                )
            except denoise.DenoiseError as error:
                self.engine.report({'WARNING'}, f"Spheretracer: not denoised: {error}")
                return
            write(0, 0, film.width, film.height, kept)
