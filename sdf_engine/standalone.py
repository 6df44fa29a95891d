"""The generated shader outside Blender: a standalone OpenGL context through moderngl (EGL,
headless), so the benchmark runs the very same program on machines without bpy, a GPU box
included. Declares the two uniform blocks and the outputs the way Blender's
GPUShaderCreateInfo does for gpu_runtime.CompiledShader. Needs `moderngl` (a development
dependency, not the extension's)."""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from . import adaptive, frame, shader
from .codegen import Program, data_texture

DATA_UNIT = 4  # the data texture's unit (the mask program uses 0 to 2)
IMAGE_UNITS = {"sdf_image_table": 5, "sdf_image_bytes": 6, "sdf_image_floats": 7}


def fragment_source(src: shader.ShaderSource) -> str:
    outputs = "".join(
        f"layout(location = {i}) out vec4 sdf_target{i};\n" for i in range(len(shader.OUTPUTS))
    )
    return (
        "#version 330\n"
        + src.typedefs
        + "layout(std140) uniform SdfFrameBlock { SdfFrame F; };\n"
        + "layout(std140) uniform SdfParamsBlock { SdfParams P; };\n"
        + "layout(std140) uniform SdfParamsEndBlock { SdfParams Q; };\n"
        + "uniform vec2 tile_offset;\n"
        + "".join(f"uniform sampler2D {name};\n" for _, name in shader.SAMPLERS)
        + outputs
        + src.fragment
    )


@dataclass
class StandaloneShader:
    program: object  # moderngl.Program
    vao: object
    n_param_slots: int
    compile_ms: float


class Runner:
    """One headless context; compiles programs and draws frames into float targets."""

    def __init__(self, backend: str = "egl"):
        import moderngl

        self.ctx = moderngl.create_context(standalone=True, backend=backend)
        self.renderer = self.ctx.info["GL_RENDERER"]
        self.local_params = shader.is_software(self.renderer)
        self._vbo = self.ctx.buffer(np.array([-1, -1, 3, -1, -1, 3], dtype="f4").tobytes())
        self._mask_vao = None  # the mask program's, compiled at the first adaptive frame
        self._image_textures: tuple[int, dict] | None = None  # (pool version, textures)

    def _images(self) -> dict:
        """The image pool (shading/images.py) as gpu_runtime.image_textures uploads it."""
        from .shading.images import POOL

        if self._image_textures is None or self._image_textures[0] != POOL.version:
            if self._image_textures is not None:
                for texture in self._image_textures[1].values():
                    texture.release()
            table, as_bytes, floats = POOL.arrays()
            made = {}
            for name, values, dtype in (
                ("sdf_image_table", table, "f4"),
                ("sdf_image_bytes", as_bytes, "f1"),
                ("sdf_image_floats", floats, "f4"),
            ):
                data = np.ascontiguousarray(values).tobytes()
                texture = self.ctx.texture(values.shape[1::-1], 4, data, dtype=dtype)
                texture.filter = (self.ctx.NEAREST, self.ctx.NEAREST)
                made[name] = texture
            self._image_textures = (POOL.version, made)
        return self._image_textures[1]

    def compile(self, program: Program, count_evals: bool = False) -> StandaloneShader:
        return self.compile_source(shader.assemble(program, count_evals, self.local_params))

    def compile_source(self, src: shader.ShaderSource) -> StandaloneShader:
        started = time.perf_counter()
        vertex = "#version 330\nin vec2 pos;\n" + src.vertex
        prog = self.ctx.program(vertex_shader=vertex, fragment_shader=fragment_source(src))
        vao = self.ctx.vertex_array(prog, [(self._vbo, "2f", "pos")])
        self.ctx.finish()
        return StandaloneShader(prog, vao, src.n_param_slots, 1e3 * (time.perf_counter() - started))

    def render(
        self,
        compiled: StandaloneShader,
        frame_block: np.ndarray | list[np.ndarray],
        params: np.ndarray,
        width: int,
        height: int,
        outputs: tuple[str, ...] = ("color",),
        params_end: np.ndarray | None = None,
    ) -> tuple[dict[str, np.ndarray], float]:
        """-> ({output: (h, w, 4) float32, rows bottom-up}, milliseconds until the GPU is
        done). All outputs are drawn; `outputs` are the ones read back. `frame_block`: one
        frame.pack, or the blocks of a frame's draws (frame.draws), drawn in turn and added up.
        `params`: all of codegen.pack_params, the block and the data texture's rows;
        `params_end` those at the shutter's close (motion blur)."""
        ctx = self.ctx
        blocks = frame_block if isinstance(frame_block, list) else [frame_block]
        textures = [ctx.texture((width, height), 4, dtype="f4") for _ in shader.OUTPUTS]
        fbo = ctx.framebuffer(color_attachments=textures)
        frame_buf = ctx.buffer(_padded(blocks[0], frame.n_vec4()).tobytes())
        block = params[: compiled.n_param_slots]
        param_buf = ctx.buffer(_padded(block, compiled.n_param_slots).tobytes())
        closing = params_end[: compiled.n_param_slots] if params_end is not None else block
        end_buf = ctx.buffer(_padded(closing, compiled.n_param_slots).tobytes())
        texels = data_texture(params)
        data = ctx.texture(texels.shape[1::-1], 4, texels.tobytes(), dtype="f4")
        data.filter = (ctx.NEAREST, ctx.NEAREST)
        data.use(location=DATA_UNIT)
        prog = compiled.program
        prog["SdfFrameBlock"].binding = 0
        prog["SdfParamsBlock"].binding = 1
        if "SdfParamsEndBlock" in prog:
            prog["SdfParamsEndBlock"].binding = 2
        if "tile_offset" in prog:
            prog["tile_offset"].value = (0.0, 0.0)
        if "sdf_mask" in prog:
            prog["sdf_mask"].value = 0  # texture unit 0: render_frame's mask, when it masks
        if "sdf_data_tex" in prog:
            prog["sdf_data_tex"].value = DATA_UNIT
        for name, texture in self._images().items():
            texture.use(location=IMAGE_UNITS[name])
            if name in prog:
                prog[name].value = IMAGE_UNITS[name]
        frame_buf.bind_to_uniform_block(0)
        param_buf.bind_to_uniform_block(1)
        end_buf.bind_to_uniform_block(2)
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0)  # a masked pass leaves the pixels it discards
        ctx.finish()
        started = time.perf_counter()
        for i, block in enumerate(blocks):
            if i > 0:
                frame_buf.write(_padded(block, frame.n_vec4()).tobytes())
                ctx.enable(ctx.BLEND)
                ctx.blend_func = ctx.ONE, ctx.ONE
            compiled.vao.render(mode=ctx.TRIANGLES, vertices=3)
        ctx.disable(ctx.BLEND)
        ctx.finish()
        ms = 1e3 * (time.perf_counter() - started)
        images = {
            name: np.frombuffer(textures[shader.OUTPUTS.index(name)].read(), dtype="f4")
            .reshape(height, width, 4)
            .copy()
            for name in outputs
        }
        for resource in (*textures, fbo, frame_buf, param_buf, end_buf, data):
            resource.release()
        return images, ms

    def render_frame(
        self,
        compiled: StandaloneShader,
        f: frame.Frame,
        params: np.ndarray,
        outputs: tuple[str, ...] = ("color",),
        params_end: np.ndarray | None = None,
    ) -> tuple[dict[str, np.ndarray], float]:
        """A final render's frame, as gpu_runtime.draw_tiles draws one tile: with adaptive
        sampling (adaptive.passes) a centre sample, the mask, then the samples where it marks;
        -> (images, milliseconds of all passes). `params_end`: as render()'s."""
        pair = adaptive.passes(f)
        width, height = f.film.width, f.film.height
        if pair is None:
            blocks = [frame.pack(d) for d in frame.draws(f)]
            return self.render(compiled, blocks, params, width, height, outputs, params_end)
        first, ms_first = self.render(
            compiled, frame.pack(pair[0]), params, width, height, shader.OUTPUTS, params_end
        )
        started = time.perf_counter()
        mask = self._mask(first, f.settings.adaptive_threshold, width, height)
        ms_mask = 1e3 * (time.perf_counter() - started)
        mask.use(location=0)
        rest, ms_rest = self.render(
            compiled,
            [frame.pack(d) for d in frame.draws(pair[1])],
            params,
            width,
            height,
            shader.OUTPUTS,
            params_end,
        )
        values = np.frombuffer(mask.read(), dtype="f4").reshape(height, width)
        mask.release()
        images = adaptive.combine(first, rest, values)
        return {name: images[name] for name in outputs}, ms_first + ms_mask + ms_rest

    def render_progressive(
        self,
        compiled: StandaloneShader,
        f: frame.Frame,
        params: np.ndarray,
        samples: int,
        params_end: np.ndarray | None = None,
    ) -> tuple[np.ndarray, float]:
        """The colour of a frame as a progressive (path-traced) final render draws it: one
        sample a draw, sample index 0, 1, ..., averaged. -> ((h, w, 4), milliseconds).
        `params_end`: as render()'s."""
        total, ms = None, 0.0
        one = replace(f, settings=replace(f.settings, samples=1))
        for k in range(samples):
            block = frame.pack(replace(one, sample_index=k))
            width, height = f.film.width, f.film.height
            images, took = self.render(
                compiled, block, params, width, height, params_end=params_end
            )
            total = images["color"] if total is None else total + images["color"]
            ms += took
        return total / samples, ms

    def _mask(self, first: dict[str, np.ndarray], threshold: float, width: int, height: int):
        """The mask texture (adaptive.MASK_FRAGMENT) of a first pass's images."""
        ctx = self.ctx
        if self._mask_vao is None:
            fragment = (
                "#version 330\nuniform float threshold;\nuniform sampler2D color_tex;\n"
                "uniform sampler2D aux_tex;\nlayout(location = 0) out vec4 out_mask;\n"
                + adaptive.MASK_FRAGMENT
            )
            vertex = "#version 330\nin vec2 pos;\n" + shader.VERTEX
            program = ctx.program(vertex_shader=vertex, fragment_shader=fragment)
            self._mask_vao = ctx.vertex_array(program, [(self._vbo, "2f", "pos")])
        program = self._mask_vao.program
        sources = []
        for unit, name in ((1, "color"), (2, "aux")):
            texture = ctx.texture((width, height), 4, first[name].tobytes(), dtype="f4")
            texture.filter = (ctx.NEAREST, ctx.NEAREST)
            texture.use(location=unit)
            sources.append(texture)
        program["color_tex"].value, program["aux_tex"].value = 1, 2
        program["threshold"].value = threshold
        mask = ctx.texture((width, height), 1, dtype="f4")
        fbo = ctx.framebuffer(color_attachments=[mask])
        fbo.use()
        self._mask_vao.render(mode=ctx.TRIANGLES, vertices=3)
        ctx.finish()
        for resource in (*sources, fbo):
            resource.release()
        return mask


def _padded(block: np.ndarray, n_vec4: int) -> np.ndarray:
    data = np.zeros((max(n_vec4, 1), 4), dtype=np.float32)
    data[: len(block)] = block
    return data
