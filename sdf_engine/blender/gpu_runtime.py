"""GPU side: compiles assembled shaders (cached by topology), uploads the two uniform blocks,
draws the tracer into float targets (tiles for final renders, strips and previews for the
viewport) and reads them back as numpy arrays. Touches `gpu` only inside a GPU context
(RenderEngine.render with bl_use_gpu_context, or view_draw)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace

import numpy as np

from .. import adaptive, codegen, shader
from ..codegen import Program, data_texture
from ..frame import Frame, draws, pack
from ..shading import images

TARGETS = shader.OUTPUTS  # the fragment outputs, in slot order


class ShaderError(Exception):
    pass


_PROCESS_CACHES: list = []  # every cache of GPU objects kept for the process (process_cache)


def process_cache(cache):
    """`cache` (a dict, a ShaderCache: anything with clear()), registered to be emptied by
    release_gpu_objects. -> `cache`."""
    _PROCESS_CACHES.append(cache)
    return cache


def release_gpu_objects() -> None:
    """Frees the GPU objects the process keeps (compiled shaders, the mask program, fixed
    textures) while Blender's GPU backend still exists: at unregister and at exit, before
    bpy's own exit handler tears the backend down. Freed after it, a shader crashed the
    process (GLShader's and VKShader's destructors on a destroyed backend: SIGSEGV after a
    test file had passed), and Blender reported the rest as not freed memory blocks."""
    import gc

    for cache in _PROCESS_CACHES:
        cache.clear()
    gc.collect()  # (the objects that held them: viewport sessions, compiled shaders)


@dataclass(frozen=True)
class Tile:
    x: int
    y: int
    width: int
    height: int


def tiles(width: int, height: int, size: int) -> Iterator[Tile]:
    """Row-major tiles from the bottom-left, as Blender's render result counts rows."""
    for y in range(0, height, size):
        for x in range(0, width, size):
            yield Tile(x, y, min(size, width - x), min(size, height - y))


@dataclass(frozen=True)
class DeviceLimits:
    """What one draw of the tracer may bind on this process's GPU."""

    color_targets: int  # colour attachments at once (RGBA32F each)
    uniform_slots: int = codegen.PORTABLE_UNIFORM_SLOTS  # vec4s a uniform block holds


_LIMITS: list[DeviceLimits] = []  # the process's, once known: the backend does not change


def device_limits() -> DeviceLimits:
    """From the backend, since Blender reports neither limit: OpenGL 4.3 guarantees 8 draw
    buffers and says how large a uniform block may be (_gl_uniform_block_bytes); Vulkan
    guarantees 4 colour attachments and 16 KiB blocks, and Metal on Apple GPUs blends at most
    512 bits a pixel, 4 RGBA32F targets (shader.PAGE_SIZE). Inside a GPU context."""
    import gpu

    if not _LIMITS:
        if gpu.platform.backend_type_get() == 'OPENGL':
            slots = _gl_uniform_block_bytes() // 16
            limits = DeviceLimits(8, max(slots, codegen.PORTABLE_UNIFORM_SLOTS))
        else:
            limits = DeviceLimits(shader.PAGE_SIZE)
        _LIMITS.append(limits)
    return _LIMITS[0]


def _gl_uniform_block_bytes() -> int:
    """GL_MAX_UNIFORM_BLOCK_SIZE of the current OpenGL context (65536 on llvmpipe and desktop
    GPUs), asked through the system's OpenGL library (glGetIntegerv is in every one's ABI);
    0 where none answers."""
    import ctypes
    import sys

    names = ("opengl32",) if sys.platform.startswith("win") else ("libOpenGL.so.0", "libGL.so.1")
    for name in names:
        try:
            library = ctypes.WinDLL(name) if name == "opengl32" else ctypes.CDLL(name)
        except (OSError, AttributeError):
            continue
        value = ctypes.c_int(0)
        library.glGetIntegerv(0x8A30, ctypes.byref(value))  # GL_MAX_UNIFORM_BLOCK_SIZE
        if value.value > 0:
            return value.value
    return 0


class CompiledShader:
    def __init__(self, program: Program, paged: bool = False):
        import gpu
        from gpu_extras.batch import batch_for_shader

        src = shader.assemble(program, local_params=_software(), paged=paged)
        info = gpu.types.GPUShaderCreateInfo()
        info.typedef_source(src.typedefs)
        for binding, struct, name in shader.UNIFORM_BLOCKS:
            info.uniform_buf(binding, struct, name)
        for kind, name in shader.PUSH_CONSTANTS + (shader.PAGED_PUSH_CONSTANTS if paged else ()):
            info.push_constant(kind, name)
        for binding, name in shader.SAMPLERS:
            info.sampler(binding, 'FLOAT_2D', name)
        info.vertex_in(0, 'VEC2', "pos")
        self.pages = shader.output_pages(paged)
        for slot in range(len(self.pages[0])):  # (a page's outputs go to slots 0, 1, ...)
            info.fragment_out(slot, 'VEC4', f"sdf_target{slot}")
        info.vertex_source(src.vertex)
        info.fragment_source(src.fragment)
        try:
            self.shader = gpu.shader.create_from_info(info)
        except Exception as error:  # gpu raises a bare Exception; the GLSL log went to stderr
            raise ShaderError(
                f"generated shader {program.key} failed to compile: {error}"
            ) from None
        # One triangle that covers the whole target: no diagonal seam, fewer vertices.
        self.batch = batch_for_shader(self.shader, 'TRIS', {"pos": [(-1, -1), (3, -1), (-1, 3)]})
        self.n_param_slots = src.n_param_slots
        self.params_in_data = program.params_in_data  # (the block is read from the texture)
        self.paged = paged
        self.source = src  # (what was compiled: tools/shader_check.py checks it)


def _software() -> bool:
    import gpu

    return gpu.platform.device_type_get() == 'SOFTWARE' or shader.is_software(
        gpu.platform.renderer_get()
    )


class ShaderCache:
    """Compiled shaders by program key (topology, and folded values for final renders), the
    least recently used dropped beyond `limit`: an animation whose folded values change every
    frame must not keep every frame's program. `compiles` counts real compilations (tests and
    the viewport benchmark use it: a value edit must not add one)."""

    def __init__(self, limit: int = 16):
        self._shaders: dict[str, CompiledShader] = {}  # insertion order = recency
        # The same program under another topology key: a Join's group with one more input
        # (or one fewer) generates the very same code, so adding a body compiles nothing.
        self._by_code: dict[tuple, CompiledShader] = {}
        self.limit = limit
        self.compiles = 0

    def cached(self, key: str) -> CompiledShader | None:
        return self._shaders.get(key)

    def get(self, program: Program) -> CompiledShader:
        paged = device_limits().color_targets < len(TARGETS)
        code = (program.source, program.n_slots, program.params_in_data, program.motion, paged)
        compiled = self._shaders.pop(program.key, None)
        if compiled is None or compiled.paged != paged:  # (a test may change the limits)
            compiled = self._by_code.get(code)
        if compiled is None:
            compiled = CompiledShader(program, paged)
            self.compiles += 1
        self._shaders[program.key] = compiled
        self._by_code[code] = compiled
        while len(self._shaders) > self.limit:
            self._shaders.pop(next(iter(self._shaders)))
        kept = {id(c) for c in self._shaders.values()}
        self._by_code = {k: c for k, c in self._by_code.items() if id(c) in kept}
        return compiled

    def clear(self) -> None:
        self._shaders.clear()
        self._by_code.clear()


def _buffer(values: np.ndarray):
    import gpu

    flat = np.ascontiguousarray(values, dtype=np.float32).ravel()
    try:  # why: a list of a million floats takes seconds; newer bpy reads the array directly
        return gpu.types.Buffer('FLOAT', flat.size, flat)
    except TypeError:
        return gpu.types.Buffer('FLOAT', flat.size, flat.tolist())


def _uniform_buffer(block: np.ndarray, n_vec4: int):
    import gpu

    data = np.zeros((n_vec4, 4), dtype=np.float32)
    data[: len(block)] = block[:n_vec4]
    return gpu.types.GPUUniformBuf(_buffer(data))


@dataclass(frozen=True)
class Params:
    """A tree's values on the GPU: the parameter block and the data texture (codegen)."""

    block: object  # GPUUniformBuf
    data: object  # GPUTexture, RGBA32F
    end: object = None  # motion blur: the block at the shutter's close (GPUUniformBuf)


def upload_params(params: np.ndarray, n_slots: int, end: np.ndarray | None = None) -> Params:
    """All of codegen.pack_params: its first n_slots rows as the block, all as the texture;
    `end`: the values at the shutter's close, for a motion-blurred program."""
    import gpu

    texels = data_texture(params)
    height, width = texels.shape[:2]
    texture = gpu.types.GPUTexture((width, height), format='RGBA32F', data=_buffer(texels))
    closing = _uniform_buffer(end, n_slots) if end is not None else None
    return Params(_uniform_buffer(params, n_slots), texture, closing)


def _read(texture, width: int, height: int) -> np.ndarray:
    buffer = texture.read()
    buffer.dimensions = width * height * 4  # why: numpy misreads the 3-D Buffer
    return np.array(buffer, dtype=np.float32).reshape(height, width, 4)


class Targets:
    """RGBA32F textures for some of the tracer's outputs (`names`, a subset of TARGETS) at one
    size, and a framebuffer for each page of outputs (`pages`: CompiledShader.pages) that holds
    one of them, each texture in its output's slot there. Outputs after a page's last one named
    are dropped; those before it go to a one-byte texture (why: a framebuffer packs its slots,
    so a gap would move the next output). `framebuffers`: (page number, framebuffer) pairs, the
    draws a frame of these outputs takes; `framebuffer` is the first page's (colour's)."""

    def __init__(
        self,
        width: int,
        height: int,
        names: tuple[str, ...] = TARGETS,
        pages: tuple[tuple[str, ...], ...] = (TARGETS,),
    ):
        import gpu

        self.width, self.height = width, height
        self.textures = {n: gpu.types.GPUTexture((width, height), format='RGBA32F') for n in names}
        self.framebuffers = []
        for number, page in enumerate(pages):
            used = [i for i, n in enumerate(page) if n in names]
            if not used:
                continue
            slots = [
                self.textures[n]
                if n in names
                else gpu.types.GPUTexture((width, height), format='R8')
                for n in page[: used[-1] + 1]
            ]
            self.framebuffers.append((number, gpu.types.GPUFrameBuffer(color_slots=slots)))
        self.framebuffer = self.framebuffers[0][1]

    def read(self, name: str) -> np.ndarray:
        return _read(self.textures[name], self.width, self.height)


# the mask program and a 1x1 "no mask", per process
_MASK_RESOURCES: dict[str, object] = process_cache({})


def _no_mask():
    """What the tracer's mask sampler reads outside the adaptive pass (nothing: unmasked)."""
    import gpu

    if "none" not in _MASK_RESOURCES:
        zero = gpu.types.Buffer('FLOAT', 1, [0.0])
        _MASK_RESOURCES["none"] = gpu.types.GPUTexture((1, 1), format='R32F', data=zero)
    return _MASK_RESOURCES["none"]


_IMAGE_TEXTURES: dict[str, object] = process_cache({})


def image_textures() -> tuple:
    """The image pool (shading/images.py) on the GPU: its slot table and its 8-bit and float
    texels, uploaded again only when the pool changed."""
    import gpu

    pool = images.POOL
    if _IMAGE_TEXTURES.get("version") != pool.version:
        _IMAGE_TEXTURES.clear()
        table, as_bytes, floats = pool.arrays()
        as_bytes = as_bytes / np.float32(255.0)  # (bpy uploads from floats only)
        made = []
        for values, kind in ((table, 'RGBA32F'), (as_bytes, 'RGBA8'), (floats, 'RGBA32F')):
            size = (values.shape[1], values.shape[0])
            made.append(gpu.types.GPUTexture(size, format=kind, data=_buffer(values)))
        _IMAGE_TEXTURES["textures"] = tuple(made)
        _IMAGE_TEXTURES["version"] = pool.version
    return _IMAGE_TEXTURES["textures"]


def draw_tracer(
    compiled: CompiledShader,
    frame_ubo,
    params: Params,
    offset=(0.0, 0.0),
    mask=None,
    points=None,
    page: int = 0,
) -> None:
    """One draw of the tracer over the bound framebuffer (or its scissor rectangle); `offset` is
    the framebuffer's origin in the film, in pixels; `mask` the adaptive pass's texture;
    `points` the probe's (PointSampler); `page` the outputs it writes (Targets.framebuffers).
    Blend and depth state are the caller's."""
    compiled.shader.bind()
    if compiled.paged:
        compiled.shader.uniform_int("sdf_output_page", page)
    compiled.shader.uniform_block("F", frame_ubo)
    compiled.shader.uniform_block("P", params.block)
    compiled.shader.uniform_block("Q", params.end if params.end is not None else params.block)
    compiled.shader.uniform_sampler("sdf_data_tex", params.data)
    compiled.shader.uniform_float("tile_offset", (float(offset[0]), float(offset[1])))
    compiled.shader.uniform_sampler("sdf_mask", mask if mask is not None else _no_mask())
    compiled.shader.uniform_sampler("sdf_points", points if points is not None else _no_mask())
    for name, texture in zip(("table", "bytes", "floats"), image_textures(), strict=True):
        compiled.shader.uniform_sampler(f"sdf_image_{name}", texture)
    compiled.batch.draw(compiled.shader)


POINTS_WIDTH = 1024  # texels a row of the probe's point texture


class PointSampler:
    """The field at arbitrary points, drawn by a probe program (codegen.generate(probe=True))
    with the very code that renders: a bake.Sampler. One set of targets as large as a batch
    (bake.BATCH): each call draws and reads back only the rows its points fill, and only the
    targets asked for (the distance and material index; the gradient; the base colour).
    Lives inside one GPU context."""

    SLOTS = {name: TARGETS.index(name) for name in ("color", "normal", "position")}

    def __init__(self, compiled: CompiledShader, frame: Frame, params: np.ndarray):
        from ..bake import BATCH

        self.compiled, self.frame = compiled, frame
        self.params = upload_params(params, compiled.n_param_slots)
        self.rows = -(-BATCH // POINTS_WIDTH)
        names = ("color", "normal", "aux", "position")  # (the first page's: one draw)
        self._targets = Targets(POINTS_WIDTH, self.rows, names, compiled.pages)

    def __call__(self, points: np.ndarray, gradient_step: float = 0.0, surface: bool = False):
        from ..bake import Samples

        count = len(points)
        if count > POINTS_WIDTH * self.rows:
            raise ValueError(f"at most {POINTS_WIDTH * self.rows} points a call (bake.BATCH)")
        rows = max(1, -(-count // POINTS_WIDTH))
        texels = np.zeros((rows * POINTS_WIDTH, 4), dtype=np.float32)
        texels[:count, :3] = points
        self._draw(texels, rows, gradient_step)
        field = self._read("color", rows, count)
        gradient = self._read("normal", rows, count)[:, :3] if gradient_step > 0.0 else None
        color = self._read("position", rows, count)[:, :3] if surface else None
        return Samples(field[:, 0].copy(), field[:, 1].astype(np.int32), color, gradient)

    def _draw(self, texels: np.ndarray, rows: int, gradient_step: float) -> None:
        import gpu

        texture = gpu.types.GPUTexture((POINTS_WIDTH, rows), format='RGBA32F', data=_buffer(texels))
        settings = replace(
            self.frame.settings,
            probe_slices=-1,
            probe_max=(gradient_step, float(gradient_step > 0.0), 0.0),
        )
        film = replace(self.frame.film, width=POINTS_WIDTH, height=rows)
        block = pack(replace(self.frame, settings=settings, film=film))
        with self._targets.framebuffer.bind():
            gpu.state.blend_set('NONE')
            gpu.state.depth_test_set('NONE')
            gpu.state.scissor_test_set(True)
            gpu.state.scissor_set(0, 0, POINTS_WIDTH, rows)
            draw_tracer(
                self.compiled, _uniform_buffer(block, len(block)), self.params, points=texture
            )
            gpu.state.scissor_test_set(False)

    def _read(self, name: str, rows: int, count: int) -> np.ndarray:
        """The first `count` texels of a target's first `rows` rows, as (count, 4)."""
        framebuffer = self._targets.framebuffer
        with framebuffer.bind():
            buffer = framebuffer.read_color(0, 0, POINTS_WIDTH, rows, 4, self.SLOTS[name], 'FLOAT')
        buffer.dimensions = POINTS_WIDTH * rows * 4  # why: numpy misreads the 3-D Buffer
        return np.array(buffer, dtype=np.float32).reshape(-1, 4)[:count]


class Mask:
    """The adaptive pass's mask at one size (adaptive.MASK_FRAGMENT), drawn from a first
    pass's colour and aux textures."""

    def __init__(self, width: int, height: int):
        import gpu

        self.texture = gpu.types.GPUTexture((width, height), format='R32F')
        self.framebuffer = gpu.types.GPUFrameBuffer(color_slots=(self.texture,))
        self.size = (width, height)
        with self.framebuffer.bind():  # nothing marked until drawn
            self.framebuffer.clear(color=(0.0, 0.0, 0.0, 0.0))

    def draw(self, color, aux, threshold: float) -> None:
        import gpu
        from gpu_extras.batch import batch_for_shader

        if "mask" not in _MASK_RESOURCES:
            info = gpu.types.GPUShaderCreateInfo()
            info.vertex_in(0, 'VEC2', "pos")
            info.push_constant('FLOAT', "threshold")
            info.sampler(0, 'FLOAT_2D', "color_tex")
            info.sampler(1, 'FLOAT_2D', "aux_tex")
            info.fragment_out(0, 'VEC4', "out_mask")
            info.vertex_source(shader.VERTEX)
            info.fragment_source(adaptive.MASK_FRAGMENT)
            program = gpu.shader.create_from_info(info)
            batch = batch_for_shader(program, 'TRIS', {"pos": [(-1, -1), (3, -1), (-1, 3)]})
            _MASK_RESOURCES["mask"] = (program, batch)
        program, batch = _MASK_RESOURCES["mask"]
        with self.framebuffer.bind():
            gpu.state.blend_set('NONE')
            program.bind()
            program.uniform_float("threshold", threshold)
            program.uniform_sampler("color_tex", color)
            program.uniform_sampler("aux_tex", aux)
            batch.draw(program)

    def read(self) -> np.ndarray:
        buffer = self.texture.read()
        buffer.dimensions = self.size[0] * self.size[1]
        return np.array(buffer, dtype=np.float32).reshape(self.size[1], self.size[0])


def is_progressive(frame: Frame) -> bool:
    """Whether a final render draws the frame a sample at a time (path tracing: a thousand
    samples in one draw would stall the GPU for minutes, with no progress and no cancel)."""
    return frame.settings.integrator == 'PATH' and frame.settings.probe_slices == 0


def draw_tiles(
    compiled: CompiledShader,
    frame: Frame,
    params: np.ndarray,
    tile_size: int,
    on_tile: Callable[[Tile, dict[str, np.ndarray]], bool],
    outputs: tuple[str, ...] = TARGETS,
    on_sample: Callable[[Tile, int], bool] | None = None,
    params_end: np.ndarray | None = None,
) -> None:
    """Draws the frame tile by tile; `on_tile(tile, {target: (h, w, 4) array})` returns False to
    stop (cancellation takes effect between tiles). Only `outputs` are read back (the
    Combined pass alone needs just the colour). An adaptive frame (adaptive.passes) draws each
    tile twice, with an apron for its mask. A progressive one (is_progressive) draws each tile
    once per sample, summed in its target; `on_sample(tile, samples done)` returns False to
    end the tile there (the time limit, a cancel). `params_end`: the values at the shutter's
    close, for motion blur."""
    import gpu

    param_ubo = upload_params(params, compiled.n_param_slots, params_end)
    if is_progressive(frame):
        _draw_progressive(compiled, frame, param_ubo, tile_size, on_tile, outputs, on_sample)
        return
    width, height = frame.film.width, frame.film.height
    pair = adaptive.passes(frame)
    # each pass's draws (frame.draws: many samples go a range at a time)
    frame_ubos = [
        [_uniform_buffer(block, len(block)) for block in map(pack, draws(f))]
        for f in (pair or (frame,))
    ]
    # What each pass writes to: the outputs read back, and the first pass's colour and aux
    # for its mask (why not all five: the targets at a tile size of 8192 are 5 GB).
    names = {
        "all": outputs,
        "first": tuple(n for n in TARGETS if n in outputs or n in ("color", "aux")),
        "rest": tuple(n for n in outputs if n in adaptive.SAMPLED) or ("color",),
    }
    targets: dict[str, tuple[tuple[int, int], Targets | Mask]] = {}

    def kept(kind: str, size: tuple[int, int]):  # the last size's: tiles repeat sizes by row
        if kind not in targets or targets[kind][0] != size:
            targets.pop(kind, None)  # why first: the old textures go before the new ones come
            made = Mask(*size) if kind == "mask" else Targets(*size, names[kind], compiled.pages)
            targets[kind] = (size, made)
        return targets[kind][1]

    def trace(target: Targets, ubos, offset, mask=None, rect=None) -> None:
        for page, framebuffer in target.framebuffers:
            with framebuffer.bind():
                if mask is not None:  # the pass discards unmarked pixels: they must read 0
                    framebuffer.clear(color=(0.0, 0.0, 0.0, 0.0))
                gpu.state.depth_test_set('NONE')
                if rect is not None:  # (the apron's marked pixels are the next tile's work)
                    gpu.state.scissor_test_set(True)
                    gpu.state.scissor_set(*rect)
                for i, ubo in enumerate(ubos):  # the later draws add onto the first
                    gpu.state.blend_set('ADDITIVE_PREMULT' if i > 0 else 'NONE')
                    draw_tracer(compiled, ubo, param_ubo, offset, mask, page=page)
                gpu.state.blend_set('NONE')
                if rect is not None:
                    gpu.state.scissor_test_set(False)

    for tile in tiles(width, height, tile_size):
        if pair is None:
            target = kept("all", (tile.width, tile.height))
            trace(target, frame_ubos[0], (tile.x, tile.y))
            images = {name: target.read(name) for name in outputs}
        else:
            grown = adaptive.apron(tile.x, tile.y, tile.width, tile.height, (width, height))
            (x, y, w, h), (left, bottom) = grown
            first, rest, mask = kept("first", (w, h)), kept("rest", (w, h)), kept("mask", (w, h))
            trace(first, frame_ubos[0], (x, y))
            threshold = frame.settings.adaptive_threshold
            mask.draw(first.textures["color"], first.textures["aux"], threshold)
            trace(
                rest, frame_ubos[1], (x, y), mask.texture, (left, bottom, tile.width, tile.height)
            )
            whole = adaptive.combine(
                {n: first.read(n) for n in outputs},
                {n: rest.read(n) for n in outputs if n in adaptive.SAMPLED},
                mask.read(),
            )
            rows, columns = slice(bottom, bottom + tile.height), slice(left, left + tile.width)
            images = {name: image[rows, columns] for name, image in whole.items()}
        if not on_tile(tile, images):
            return


def _draw_progressive(compiled, frame, param_ubo, tile_size, on_tile, outputs, on_sample) -> None:
    """draw_tiles for path tracing: sample k of every pixel in draw k (glsl/main.glsl: sample
    0 also writes the passes, later ones add colour only), added onto the tile's target. With
    a Noise Threshold, at each of adaptive.checkpoints() the pixels whose noise is below it
    drop out (a mask the tracer discards them by); each pixel's sum is divided by its own
    count."""
    import gpu

    samples = max(frame.settings.samples, 1)
    threshold = frame.settings.noise_threshold
    checks = set(adaptive.checkpoints(samples)) if threshold > 0.0 else set()
    one = replace(frame, settings=replace(frame.settings, samples=1), masked=False)
    target = None
    for tile in tiles(frame.film.width, frame.film.height, tile_size):
        if target is None or (target.width, target.height) != (tile.width, tile.height):
            target = None  # why first: the old textures go before the new ones come
            target = Targets(tile.width, tile.height, outputs, compiled.pages)
        done = 0
        for _, framebuffer in target.framebuffers:
            with framebuffer.bind():
                framebuffer.clear(color=(0.0, 0.0, 0.0, 0.0))
        count = np.zeros((tile.height, tile.width))
        active = np.ones((tile.height, tile.width), bool)
        then = count_then = mask = None
        # why kept: a block freed while its draw is still queued reads as garbage
        ubos = []
        while done < samples:
            block = pack(replace(one, sample_index=done, masked=mask is not None))
            ubos.append(_uniform_buffer(block, len(block)))
            for page, framebuffer in target.framebuffers:
                with framebuffer.bind():
                    gpu.state.blend_set('ADDITIVE_PREMULT')
                    gpu.state.depth_test_set('NONE')
                    draw_tracer(compiled, ubos[-1], param_ubo, (tile.x, tile.y), mask, page=page)
                    gpu.state.blend_set('NONE')
            done += 1
            count += active
            if done in checks:
                total = target.read("color")
                if then is not None:
                    active &= adaptive.still_noisy(total, count, then, count_then, threshold)
                    mask = _mask_texture(active)
                then, count_then = total, count.copy()
            if on_sample is not None and not on_sample(tile, done):
                break
            if not active.any():
                break
        images = {name: target.read(name) for name in outputs}
        if "color" in images:
            images["color"] /= np.maximum(count, 1)[..., None]
        if not on_tile(tile, images):
            return


def _mask_texture(active: np.ndarray):
    """An R32F texture of 1 where `active`: the pixels a masked draw traces."""
    import gpu

    height, width = active.shape
    return gpu.types.GPUTexture(
        (width, height), format='R32F', data=_buffer(active.astype(np.float32))
    )
