"""The interactive viewport (Rendered shading), like Cycles' viewport session: `sync()` takes the
scene from a depsgraph (view_update), `draw()` draws it from explicit view and projection
matrices into the bound framebuffer (view_draw, or an offscreen target in tests and benchmarks).

Changes of the view or of values draw a preview at reduced resolution and step count, sized
from measured frame times to hold the target frame rate; when nothing changes, each draw
refines within the same time budget: full resolution strip by strip, then one anti-aliasing
sample per pass, summed in a float target; after the first, a pass traces only the pixels that
sample 0's mask marks (adaptive.py). Values only repack the parameter block; a new
topology compiles once (through the shader cache final renders share), while the last good
shader keeps drawing, and errors become viewport text instead of a blank view.

What the view looks at is view.py's (View); drawing the image into it, display.py's."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ...node_tree import images
from ...node_tree.nodes import ERRORS, SDFNodeOutput
from ...node_tree.to_ir import TreeError, convert
from .. import codegen, ir
from ..camera import Film, camera_from_matrices, crop_plane, view_plane
from ..frame import Frame, Settings, frame_context, pack
from ..shading.images import POOL
from . import extract, final, gpu_runtime
from .display import Offscreen, _display_key, _display_shader, _finish, _Managed
from .properties import settings_of
from .view import View, panorama_region_plane

PREVIEW_STEP_FRACTION = 1.0 / 8.0  # previews march an eighth of the steps (shadow rays too) ...
PREVIEW_MIN_STEPS = 32  # ... but never fewer than this
MAX_PREVIEW_SCALE = 64.0  # coarsest preview: 1/64 of the resolution on each axis
# Refining frames may take this many frame budgets: a still view needs no frame rate, and each
# frame's fixed cost (resolve, display) then weighs less; the latency stays near 0.1 s at 30 fps.
REFINE_BUDGETS = 3.0
MIN_STRIP_ROWS = 8  # a full-resolution strip has at least this many rows (but the last)


@dataclass(frozen=True, eq=False)
class _Scene:
    """What sync() read: the tree, lights, world and settings (values only, no bpy)."""

    root: ir.Node
    key: str
    tree_name: str
    node_ops: tuple  # (node name, op id or node type) of the tree's top level
    settings: Settings
    lights: tuple
    world: tuple
    zenith: tuple | None
    step_scale: float  # 1 / the field's Lipschitz bound
    samples: int  # viewport samples to converge to
    fps: float  # target frame rate
    signature: tuple  # equal signatures draw the same image


@dataclass
class _Shader:
    compiled: gpu_runtime.CompiledShader
    key: str


class _RateControl:
    """Sets the preview's resolution divisor by feedback on measured times: the trace gets what
    the frame budget leaves after the rest of the frame (a running average), and the divisor
    moves by the square root of the trace's time over that share. Feedback, not a cost model,
    because a small image costs more per pixel (fixed costs; fewer tiles than CPU threads)."""

    HEADROOM = 0.8  # of the budget: the host clears and draws overlays in the same frame
    MIN_SHARE = 0.15  # of the budget for the trace, however much the rest of the frame takes
    GAIN = 0.7  # of a full correction per frame near the target: damps frame-to-frame noise

    def __init__(self):
        self.scale = 32.0  # until measured: too coarse costs a blurry frame, too fine a slow one
        self.overhead: float | None = None  # seconds per frame outside the trace

    def measured(self, trace: float, frame: float, budget: float) -> None:
        overhead = max(frame - trace, 0.0)
        self.overhead = overhead if self.overhead is None else 0.5 * (self.overhead + overhead)
        share = max(self.HEADROOM * budget - self.overhead, self.MIN_SHARE * budget)
        ratio = min(max(trace / share, 1.0 / 16.0), 16.0)
        gain = self.GAIN if 0.5 < ratio < 2.0 else 1.0  # far off (the first frames): all of it
        self.scale = min(max(self.scale * ratio ** (0.5 * gain), 1.0), MAX_PREVIEW_SCALE)

    @property
    def quantized(self) -> float:
        """The scale in steps of 2^(1/8), so target sizes repeat (their textures are kept)."""
        return 2.0 ** (round(8.0 * math.log2(self.scale)) / 8.0)


# Every tracer draw of the viewport adds onto a cleared target (ADDITIVE_PREMULT), previews
# and progressive samples alike: llvmpipe compiles a shader variant per blend state and target
# layout, and for this program that took 1.7 s at the first sample after the first (measured).
TRACE_BLEND = 'ADDITIVE_PREMULT'


class _Accumulation:
    """Full-resolution progressive samples: the colour sum and sample 0's first hit (later
    samples add only colour, see glsl/main.glsl), filled strip by strip from the bottom;
    `samples` full passes done and `rows` of the next one."""

    def __init__(self, size: tuple[int, int]):
        import gpu

        self.size = size
        self.targets = gpu_runtime.Targets(*size, names=("color", "aux"))
        self.display = gpu.types.GPUTexture(size, format='RGBA16F')
        self.display_depth = gpu.types.GPUTexture(size, format='R32F')
        self.display_fb = gpu.types.GPUFrameBuffer(color_slots=(self.display, self.display_depth))
        self.managed = _Managed(size)  # the display colour, rows colour-managed as they change
        self.mask = gpu_runtime.Mask(*size)  # after sample 0: the pixels that take the rest
        self.row_cost = np.zeros(size[1])  # seconds per row in the last pass that traced it
        self.last_rows = max(MIN_STRIP_ROWS, size[1] // 64)  # of the last strip
        self.reset()

    def reset(self) -> None:
        # why no clear here: the first strip clears (clearing full-size targets at every
        # preview frame is slow)
        self.samples = 0
        self.rows = 0
        self.dirty: tuple[int, int] | None = None  # rows where the display lags the sum
        self.masked = False  # whether `mask` is sample 0's (then later samples trace only there)
        self.ubos = None  # ((sample index, masked), frame block, parameter block)

    def touch(self, lo: int, hi: int) -> None:
        self.dirty = (
            (lo, hi) if self.dirty is None else (min(lo, self.dirty[0]), max(hi, self.dirty[1]))
        )

    @property
    def started_display(self) -> bool:
        return self.samples > 0 or self.rows > 0


class ViewportSession:
    def __init__(self, engine=None, shaders: gpu_runtime.ShaderCache | None = None):
        self.engine = engine  # the RenderEngine: display shader, stats text (None: no text)
        self.synced = False
        self.shaders = final.SHADERS if shaders is None else shaders
        self.scene: _Scene | None = None  # the last valid scene
        self.shown: _Shader | None = None  # the shader that draws (the last good one)
        self.pending: _Scene | None = None  # a new topology, compiled at the next draw
        self.compile_now = False
        self.failed = None  # (key, tree, node names, message) of the last shader that failed
        self.error: str | None = None
        self.version = 0  # counts changes of the image
        self.rate = _RateControl()
        self.acc: _Accumulation | None = None
        self.preview = None  # Targets of the last preview
        self._managed_preview: _Managed | None = None  # its display colour
        # by size, a few kept: the rate control moves between neighbouring sizes
        self._previews: dict[tuple[int, int], tuple[gpu_runtime.Targets, _Managed]] = {}
        self._batches: dict = {}
        self._drawn = None  # (view, version) of the accumulation
        self._camera = None  # (view, its Camera)
        self._uploaded = None  # (packed values, block slots, their gpu_runtime.Params)
        self._bpy_scene = None  # for the display space shader
        self._first_draw = False  # this frame's time is not typical: no rate measurement
        self._sync_s = 0.0  # spent in sync() since the last frame
        # Read by the status text, the tests and the benchmark:
        self.frame_s = 0.0
        self.drawn_key: str | None = None  # topology of the last frame drawn
        self.scale = 1.0  # resolution divisor of the last preview
        self.status = ""

    # Scene -----------------------------------------------------------------------------------
    def sync(self, depsgraph) -> None:
        """Reads the scene (view_update). A value change only replaces the parameter values; a
        topology change is compiled by the next draw; an error keeps what draws now."""
        started = time.perf_counter()
        try:
            self._sync(depsgraph)
        finally:  # why: the frame that shows an edit pays for it, so the rate control counts it
            self.synced = True
            self._sync_s += time.perf_counter() - started

    def _sync(self, depsgraph) -> None:
        import bpy

        scene = depsgraph.scene
        for update in getattr(depsgraph, "updates", ()):
            if isinstance(update.id, bpy.types.Image):  # painted, reloaded: read it again
                images.forget(update.id.name_full)
        warnings: list[str] = []
        try:
            conversion = convert(scene.sdf.node_tree, extract.scene_context_of(depsgraph))
            lights = extract.lights_of(depsgraph, warnings)
            world = extract.world_color_of(scene, warnings)
        except (TreeError, extract.SceneError) as error:
            self.error = str(error)
            return
        root = conversion.root
        settings = replace(settings_of(scene, root), samples=1)
        # (the integrator is compiled in: switching it is a new program, as a topology is)
        key = ir.topology_key(root) + ("-path" if settings.integrator == 'PATH' else "")
        key += "-coverage" if settings.coverage_traced else ""
        zenith = extract.zenith_color_of(scene)
        tree = scene.sdf.node_tree
        data = _Scene(
            root,
            key,
            tree.name,
            tuple((n.name, getattr(n, "sdf_op", None) or n.bl_idname) for n in tree.nodes),
            settings,
            lights,
            world,
            zenith,
            1.0 / ir.lipschitz(root),
            scene.sdf.viewport_samples,
            scene.sdf.viewport_fps,
            # (the image pool's version: an image painted in place keeps its slot)
            (key, ir.to_dict(root)["nodes"], settings, lights, world, zenith, POOL.version),
        )
        if self.shown is not None and key == self.shown.key:  # values only
            self.pending = None
            self.error = None
            if self.scene is None or data.signature != self.scene.signature:
                self.version += 1
            self.scene = data
        elif self.failed is not None and key == self.failed[0]:
            self.pending = None
            self._report_compile_error(*self.failed)  # again: convert() cleared the nodes
        else:  # a new topology: compiled by the next draw, or the one after while one draws
            self.pending = data
            self.error = None
            self.compile_now = self.shown is None or self.shaders.cached(key) is not None

    def _update_shader(self) -> None:
        """Compiles a pending topology, one frame late while another shader draws: that frame
        shows the last good image and "Compiling" while the (blocking) compile follows."""
        if self.pending is None:
            return
        if not self.compile_now:
            self.compile_now = True
            return
        data, self.pending = self.pending, None
        try:
            s = data.settings
            compiled = self.shaders.get(
                codegen.generate(
                    data.root,
                    path_tracing=s.integrator == 'PATH',
                    coverage=s.coverage_traced,
                    uniform_slots=gpu_runtime.device_limits().uniform_slots,
                )
            )
        except gpu_runtime.ShaderError as error:
            # The driver's log went to the console. Suspects: the nodes whose ops this shader
            # is the first to use, else the Scene Output node.
            known = {n.op for n in ir.walk(self.scene.root)} if self.scene is not None else set()
            new = {n.op for n in ir.walk(data.root)} - known
            names = [name for name, op in data.node_ops if op in new]
            names = names or [name for name, op in data.node_ops if op == SDFNodeOutput.bl_idname]
            self.failed = (data.key, data.tree_name, tuple(names), str(error))
            self._report_compile_error(*self.failed)
            return
        self.shown = _Shader(compiled, data.key)
        self.scene = data
        self.error = None
        self.version += 1
        self._first_draw = True  # why: its time includes the driver's own compile

    def _report_compile_error(self, key, tree_name, names, message) -> None:
        self.error = f"internal error, please report it: {message}"
        for name in names:
            ERRORS[(tree_name, name)] = "the shader failed to compile with this node (see console)"

    # Frames ----------------------------------------------------------------------------------
    def _camera_of(self, view: View):
        if self._camera is None or self._camera[0] != view:
            size = (view.width, view.height)
            if view.panorama is not None:
                cam, frame = view.panorama
                plane = panorama_region_plane(cam, frame, size)
            else:
                cam = camera_from_matrices(view.view_matrix, view.projection)
                plane = view_plane(cam, Film(*size))
                if view.lens is not None and cam.type == 'PERSP':
                    radius, focus, blades, rotation, ratio = view.lens
                    cam = replace(
                        cam,
                        aperture_radius=radius,
                        focus_distance=focus,
                        aperture_blades=blades,
                        aperture_rotation=rotation,
                        aperture_ratio=ratio,
                    )
            self._camera = (view, replace(cam, plane=crop_plane(plane, size, view.rect)))
        return self._camera[1]

    def _blocks(self, view: View, size, settings: Settings, sample: int, masked=False):
        """The frame and parameter blocks, uploaded, for a target of `size` pixels."""
        data = self.scene
        cam, film = self._camera_of(view), Film(*size)
        frame = Frame(
            cam,
            film,
            settings,
            data.lights,
            data.world,
            data.zenith,
            step_scale=data.step_scale,
            sample_index=sample,
            masked=masked,
        )
        block = pack(frame)
        params = codegen.pack_params(data.root, frame_context(cam, film, settings))
        slots = self.shown.compiled.n_param_slots
        # why: a tree that reads no frame context packs the very same (read-only) array every
        # frame (codegen.packing._PACKED); 100,000 instances are 24 MB to upload
        kept = self._uploaded
        if kept is None or kept[0] is not params or kept[1] != slots or params.flags.writeable:
            if self._same_data(kept, params, slots):
                # why: a tree that reads the view (LOD: its origin) packs new values every
                # frame, but its data rows (grids, instance tables) rarely move with them
                block_ubo = gpu_runtime._uniform_buffer(params, slots)
                uploaded = gpu_runtime.Params(block_ubo, kept[2].data, kept[2].end)
            else:
                uploaded = gpu_runtime.upload_params(params, slots)
            kept = self._uploaded = (params, slots, uploaded)
        return gpu_runtime._uniform_buffer(block, len(block)), kept[2]

    def _same_data(self, kept, params: np.ndarray, slots: int) -> bool:
        """Whether the uploaded data texture still holds `params`' rows: those after the
        block, which the shader reads from it (all of them where the block is in the data)."""
        if kept is None or kept[0] is params or kept[1] != slots or kept[0].shape != params.shape:
            return False  # (the same array may have changed in place: nothing to compare)
        first = 0 if self.shown.compiled.params_in_data else slots
        return np.array_equal(kept[0][first:], params[first:])

    def _draw_preview(self, view: View) -> float:
        """Traces the whole view at the rate controller's scale; -> the trace's seconds."""
        import gpu

        self.scale = self.rate.quantized
        size = view.target_size(self.scale)
        if size not in self._previews:
            if len(self._previews) >= 4:
                self._previews.pop(next(iter(self._previews)))
            targets = gpu_runtime.Targets(*size, names=("color", "aux"))
            self._previews[size] = (targets, _Managed(size))
        self.preview, self._managed_preview = self._previews[size]
        s = self.scene.settings
        settings = replace(
            s,
            max_steps=max(PREVIEW_MIN_STEPS, round(s.max_steps * PREVIEW_STEP_FRACTION)),
            epsilon=s.epsilon * self.scale,  # why: the hit threshold keeps its size in pixels
        )
        frame_ubo, param_ubo = self._blocks(view, size, settings, 0)
        started = time.perf_counter()
        with self.preview.framebuffer.bind():
            self.preview.framebuffer.clear(color=(0.0, 0.0, 0.0, 0.0))
            gpu.state.blend_set(TRACE_BLEND)
            gpu_runtime.draw_tracer(self.shown.compiled, frame_ubo, param_ubo)
            gpu.state.blend_set('NONE')
            _finish(self.preview.framebuffer)
        return time.perf_counter() - started

    def _refine(self, view: View, deadline: float) -> None:
        """Full-resolution strips of the next sample until the deadline (one at least), sized
        from the measured cost of a full-quality pixel."""
        import gpu

        acc, data = self.acc, self.scene
        width, height = acc.size
        while acc.samples < data.samples:
            threshold = data.settings.adaptive_threshold
            if acc.samples == 1 and acc.rows == 0 and not acc.masked and threshold > 0.0:
                # the sum holds sample 0 alone: its mask (also when Viewport Samples was
                # raised after the view converged at one)
                textures = acc.targets.textures
                acc.mask.draw(textures["color"], textures["aux"], threshold)
                acc.masked = True
            if acc.ubos is None or acc.ubos[0] != (acc.samples, acc.masked):
                blocks = self._blocks(view, acc.size, data.settings, acc.samples, acc.masked)
                acc.ubos = ((acc.samples, acc.masked), *blocks)
            if not acc.started_display:
                acc.touch(0, height)  # the display shows the preview where rows are missing
            rows = self._strip_rows(deadline - time.perf_counter())
            framebuffer = acc.targets.framebuffer
            started = time.perf_counter()
            with framebuffer.bind():
                if acc.samples == 0 and acc.rows == 0:
                    framebuffer.clear(color=(0.0, 0.0, 0.0, 0.0))
                gpu.state.blend_set(TRACE_BLEND)
                gpu.state.scissor_test_set(True)
                gpu.state.scissor_set(0, acc.rows, width, rows)
                mask = acc.mask.texture if acc.masked else None
                gpu_runtime.draw_tracer(self.shown.compiled, acc.ubos[1], acc.ubos[2], mask=mask)
                gpu.state.scissor_set(0, 0, width, height)
                gpu.state.scissor_test_set(False)
                gpu.state.blend_set('NONE')
                _finish(framebuffer)
            acc.row_cost[acc.rows : acc.rows + rows] = (time.perf_counter() - started) / rows
            acc.touch(acc.rows, acc.rows + rows)
            acc.rows += rows
            if acc.rows >= height:
                acc.samples, acc.rows = acc.samples + 1, 0
            if time.perf_counter() >= deadline:
                break

    def _strip_rows(self, left: float) -> int:
        """Rows of the next strip to fill `left` seconds: from the same rows' cost in the last
        pass (the next sample costs the same there), else from the rows just below."""
        acc = self.acc
        height = acc.size[1]
        known = acc.row_cost[acc.rows :]
        if acc.samples > 0:
            rows = int(np.searchsorted(np.cumsum(known), left))
        elif acc.rows > 0:  # why the 2x limit: costs vary by row (sky, detail)
            rows = min(int(left / max(acc.row_cost[acc.rows - 1], 1e-9)), 2 * acc.last_rows)
        else:
            rows = acc.last_rows
        # why a floor: a strip of a few rows costs a draw's fixed overhead for little (most
        # strips were under 8 rows, and the passes took 1.7x the samples' own time)
        rows = max(rows, MIN_STRIP_ROWS)
        acc.last_rows = rows
        return min(rows, height - acc.rows)

    def _batch(self, program, name: str, attributes: dict):
        """Batches of the display quads, kept while the rectangle stays."""
        from gpu_extras.batch import batch_for_shader

        key = (name, tuple(attributes["pos"]))
        if key not in self._batches:
            if len(self._batches) > 8:
                self._batches.clear()
            self._batches[key] = batch_for_shader(program, 'TRI_STRIP', attributes)
        return self._batches[key]

    def _resolve(self) -> None:
        """Display colour and depth of the rows that changed: the sample mean where rows are
        traced at full resolution, else the preview scaled up."""
        import gpu

        acc = self.acc
        if acc.dirty is None:
            return
        lo, hi = acc.dirty
        width, height = acc.size
        resolve = _display_shader("resolve")
        with acc.display_fb.bind():
            gpu.state.blend_set('NONE')
            gpu.state.scissor_test_set(True)
            gpu.state.scissor_set(0, lo, width, hi - lo)
            resolve.bind()
            resolve.uniform_float("state", (acc.samples, acc.rows, float(acc.masked), 0.0))
            resolve.uniform_sampler("accum", acc.targets.textures["color"])
            resolve.uniform_sampler("full_aux", acc.targets.textures["aux"])
            resolve.uniform_sampler("preview", self.preview.textures["color"])
            resolve.uniform_sampler("preview_aux", self.preview.textures["aux"])
            resolve.uniform_sampler("mask", acc.mask.texture)
            full = ((-1, -1), (1, -1), (-1, 1), (1, 1))
            self._batch(resolve, "resolve", {"pos": full}).draw(resolve)
            gpu.state.scissor_set(0, 0, width, height)
            gpu.state.scissor_test_set(False)
        acc.managed.update(self, acc.display, (lo, hi))
        acc.dirty = None

    def _display(self, view: View) -> None:
        """The colour through Blender's display space shader where it changed, then colour and
        depth (for overlays) in one pass over the traced rectangle."""
        import gpu

        acc = self.acc
        if acc is not None and acc.started_display:
            key = _display_key(self._bpy_scene)
            if key != acc.managed.key:  # a new view transform, look or exposure: every row
                acc.managed.key = key
                acc.touch(0, acc.size[1])
            self._resolve()
            color, depth = acc.managed.texture, acc.display_depth
        else:
            self._managed_preview.update(self, self.preview.textures["color"])
            color, depth = self._managed_preview.texture, self.preview.textures["aux"]

        x, y, w, h = view.rect
        x0, y0 = 2.0 * x / view.width - 1.0, 2.0 * y / view.height - 1.0
        x1, y1 = 2.0 * (x + w) / view.width - 1.0, 2.0 * (y + h) / view.height - 1.0
        corners = ((x0, y0), (x1, y0), (x0, y1), (x1, y1))  # a triangle strip
        p = view.projection
        present = _display_shader("present")
        gpu.state.depth_test_set('ALWAYS')  # (draw() restores the host's state)
        gpu.state.depth_mask_set(True)
        gpu.state.blend_set('ALPHA_PREMULT')
        present.bind()
        present.uniform_float("rect", (x, y, w, h))
        # (a panorama's depth is no planar depth: the far plane, so overlays draw over it)
        far = view.panorama is not None
        z_rows = (0.0, 1.0, 0.0, 1.0) if far else (p[2][2], p[2][3], p[3][2], p[3][3])
        present.uniform_float("projection_z", z_rows)
        present.uniform_sampler("depth_tex", depth)
        present.uniform_sampler("color_tex", color)
        self._batch(present, "present", {"pos": corners}).draw(present)

    def draw(self, view: View, scene=None) -> bool:
        """Draws a frame into the bound framebuffer; -> True while there is more to show
        (the caller tags a redraw). `scene` (bpy) selects the display colour management."""
        import gpu

        started = time.perf_counter()
        _finish(gpu.state.active_framebuffer_get())  # why: the host's queued work is no trace
        self._bpy_scene = scene
        self._update_shader()
        if self.shown is None:
            self._set_status("Compiling shader" if self.pending else "Nothing to draw")
            return self.pending is not None
        host = (gpu.state.blend_get(), gpu.state.depth_test_get(), gpu.state.depth_mask_get())
        try:
            return self._frame(view, started)
        finally:  # the host's state as it was: it draws overlays after us
            gpu.state.blend_set(host[0])
            gpu.state.depth_test_set(host[1])
            gpu.state.depth_mask_set(host[2])

    def _frame(self, view: View, started: float) -> bool:
        import gpu

        budget = 1.0 / max(self.scene.fps, 1.0)
        state = (view, self.version)
        previewed = state != self._drawn
        if previewed:  # something changed: a fast preview, and the refinement starts over
            self._drawn = state
            trace = self._draw_preview(view)
            size = view.target_size()
            if self.acc is None or self.acc.size != size:
                self.acc = _Accumulation(size)
                self._first_draw = True  # why: allocating full-size targets is no frame cost
            else:
                self.acc.reset()
        elif self.pending is None:  # (else a compile follows: this frame only shows)
            overhead = self.rate.overhead or 0.0
            self._refine(view, started + REFINE_BUDGETS * budget - overhead)
        self._display(view)
        _finish(gpu.state.active_framebuffer_get())  # why: the frame time includes the display
        self.frame_s = time.perf_counter() - started
        if previewed and not self._first_draw:
            self.rate.measured(trace, self.frame_s + self._sync_s, budget)
        self._first_draw = False
        self._sync_s = 0.0
        self.drawn_key = self.shown.key
        self._set_status()
        return not self.converged or self.pending is not None

    # State -----------------------------------------------------------------------------------
    @property
    def samples(self) -> int:
        return self.acc.samples if self.acc is not None else 0

    @property
    def converged(self) -> bool:
        return self.acc is not None and self.acc.samples >= self.scene.samples

    def _set_status(self, text: str | None = None) -> None:
        if text is None:
            if self.acc is None or not self.acc.started_display:
                text = f"Preview 1/{self.scale:.3g} resolution"
            else:
                text = f"Sample {self.samples}/{self.scene.samples}"
            text += f" | {self.frame_s * 1000.0:.0f} ms"
            if self.pending is not None:
                text = "Compiling shader | " + text
        if self.error:
            text = f"Error: {self.error} | {text}"
        self.status = text
        if self.engine is not None:
            self.engine.update_stats("", text)


def draw_offscreen(session: ViewportSession, view: View, target: Offscreen, scene=None) -> bool:
    """One viewport frame into `target`, cleared first as Blender clears the viewport. Must run
    inside a GPU context (RenderEngine.render of an engine with bl_use_gpu_context)."""
    with target.framebuffer.bind():
        target.framebuffer.clear(color=(0.0, 0.0, 0.0, 0.0), depth=1.0)
        return session.draw(view, scene)


def redraw_node_editors(context) -> None:
    """Node editors show errors on nodes; they redraw when told."""
    window_manager = getattr(context, "window_manager", None)
    for window in window_manager.windows if window_manager is not None else ():
        for area in window.screen.areas:
            if area.type == 'NODE_EDITOR':
                area.tag_redraw()
