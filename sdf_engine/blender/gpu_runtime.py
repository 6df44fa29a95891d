"""GPU side: compiles assembled shaders (cached by topology), uploads the two uniform blocks,
draws the tracer into float targets (tiles for final renders, strips and previews for the
viewport) and reads them back as numpy arrays. Touches `gpu` only inside a GPU context
(RenderEngine.render with bl_use_gpu_context, or view_draw)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from .. import shader
from ..codegen import Program

TARGETS = shader.OUTPUTS  # the fragment outputs, in slot order


class ShaderError(Exception):
    pass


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


class CompiledShader:
    def __init__(self, program: Program):
        import gpu
        from gpu_extras.batch import batch_for_shader

        src = shader.assemble(program, local_params=_software())
        info = gpu.types.GPUShaderCreateInfo()
        info.typedef_source(src.typedefs)
        info.uniform_buf(0, "SdfFrame", "F")
        info.uniform_buf(1, "SdfParams", "P")
        info.push_constant('VEC2', "tile_offset")
        info.vertex_in(0, 'VEC2', "pos")
        for slot, name in enumerate(TARGETS):
            info.fragment_out(slot, 'VEC4', f"out_{name}")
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
        self.limit = limit
        self.compiles = 0

    def cached(self, key: str) -> CompiledShader | None:
        return self._shaders.get(key)

    def get(self, program: Program) -> CompiledShader:
        compiled = self._shaders.pop(program.key, None)
        if compiled is None:
            compiled = CompiledShader(program)
            self.compiles += 1
        self._shaders[program.key] = compiled
        while len(self._shaders) > self.limit:
            self._shaders.pop(next(iter(self._shaders)))
        return compiled

    def clear(self) -> None:
        self._shaders.clear()


def _uniform_buffer(block: np.ndarray, n_vec4: int):
    import gpu

    data = np.zeros((n_vec4, 4), dtype=np.float32)
    data[: len(block)] = block
    return gpu.types.GPUUniformBuf(gpu.types.Buffer('FLOAT', data.size, data.ravel().tolist()))


def _read(texture, width: int, height: int) -> np.ndarray:
    buffer = texture.read()
    buffer.dimensions = width * height * 4  # why: numpy misreads the 3-D Buffer
    return np.array(buffer, dtype=np.float32).reshape(height, width, 4)


class Targets:
    """RGBA32F textures for some of the tracer's outputs (`names`, a subset of TARGETS) at one
    size, and a framebuffer with each in its output's slot. Outputs after the last one named
    are dropped; those before it go to a one-byte texture (why: a framebuffer packs its slots,
    so a gap would move the next output)."""

    def __init__(self, width: int, height: int, names: tuple[str, ...] = TARGETS):
        import gpu

        self.width, self.height = width, height
        self.textures = {n: gpu.types.GPUTexture((width, height), format='RGBA32F') for n in names}
        last = max(TARGETS.index(n) for n in names)
        slots = [
            self.textures[n] if n in names else gpu.types.GPUTexture((width, height), format='R8')
            for n in TARGETS[: last + 1]
        ]
        self.framebuffer = gpu.types.GPUFrameBuffer(color_slots=slots)

    def read(self, name: str) -> np.ndarray:
        return _read(self.textures[name], self.width, self.height)


def draw_tracer(compiled: CompiledShader, frame_ubo, param_ubo, offset=(0.0, 0.0)) -> None:
    """One draw of the tracer over the bound framebuffer (or its scissor rectangle); `offset` is
    the framebuffer's origin in the film, in pixels. Blend and depth state are the caller's."""
    compiled.shader.bind()
    compiled.shader.uniform_block("F", frame_ubo)
    compiled.shader.uniform_block("P", param_ubo)
    compiled.shader.uniform_float("tile_offset", (float(offset[0]), float(offset[1])))
    compiled.batch.draw(compiled.shader)


def draw_tiles(
    compiled: CompiledShader,
    frame_block: np.ndarray,
    params: np.ndarray,
    width: int,
    height: int,
    tile_size: int,
    on_tile: Callable[[Tile, dict[str, np.ndarray]], bool],
) -> None:
    """Draws the frame tile by tile; `on_tile(tile, {target: (h, w, 4) array})` returns False to
    stop (cancellation takes effect between tiles)."""
    import gpu

    frame_ubo = _uniform_buffer(frame_block, len(frame_block))
    param_ubo = _uniform_buffer(params, compiled.n_param_slots)
    targets: dict[tuple[int, int], Targets] = {}
    for tile in tiles(width, height, tile_size):
        size = (tile.width, tile.height)
        if size not in targets:
            targets[size] = Targets(*size)
        target = targets[size]
        with target.framebuffer.bind():
            gpu.state.blend_set('NONE')
            gpu.state.depth_test_set('NONE')
            draw_tracer(compiled, frame_ubo, param_ubo, (tile.x, tile.y))
        if not on_tile(tile, {name: target.read(name) for name in TARGETS}):
            return
