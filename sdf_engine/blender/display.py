"""Drawing the traced image into the viewport: the resolve and present shaders, display
colour management (_Managed) and an offscreen framebuffer. Imports gpu_runtime and shader; never
viewport.py (which drives these)."""

from __future__ import annotations

import numpy as np

from .. import shader
from . import gpu_runtime

_RESOLVE = """
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    int n = int(state.x) + (p.y < int(state.y) ? 1 : 0);
    if (state.z > 0.5 && texelFetch(mask, p, 0).x < 0.5) {
        n = min(n, 1);  // adaptive: a pixel the mask leaves out keeps sample 0 alone
    }
    if (n == 0) {  // not traced at full resolution yet: the preview, scaled up (as blocks)
        vec2 uv = gl_FragCoord.xy / vec2(textureSize(accum, 0));
        ivec2 size = textureSize(preview_aux, 0);
        ivec2 texel = min(ivec2(uv * vec2(size)), size - 1);
        out_color = texelFetch(preview, texel, 0);
        out_depth = vec4(texelFetch(preview_aux, texel, 0).x);
    } else {
        out_color = texelFetch(accum, p, 0) / float(n);
        out_depth = vec4(texelFetch(full_aux, p, 0).x);
    }
}
"""

# The display colour (already colour-managed, scaled up from a preview) and the depth in one
# pass: on llvmpipe each full-viewport pass costs about 6 ms at 1280x720, whatever its shader.
# Both from the same texel (a preview shows its pixels as blocks): overlays then sort against
# what is shown, and bilinear filtering of the colour cost 7 ms a frame (measured).
# Planar view depth -> depth buffer through the projection's z and w rows (camera.window_depth).
_PRESENT = """
void main() {
    vec2 uv = (gl_FragCoord.xy - rect.xy) / rect.zw;
    ivec2 size = textureSize(depth_tex, 0);
    ivec2 texel = clamp(ivec2(uv * vec2(size)), ivec2(0), size - 1);
    float z = -texelFetch(depth_tex, texel, 0).x;
    float ndc = (projection_z.x * z + projection_z.y) / (projection_z.z * z + projection_z.w);
    gl_FragDepth = clamp(ndc * 0.5 + 0.5, 0.0, 1.0);
    out_color = texelFetch(color_tex, texel, 0);
}
"""

# why: fixed shaders, compiled once per process
_DISPLAY_SHADERS: dict[str, object] = gpu_runtime.process_cache({})


def _display_shader(name: str):
    import gpu

    if name not in _DISPLAY_SHADERS:
        info = gpu.types.GPUShaderCreateInfo()
        info.vertex_in(0, 'VEC2', "pos")
        if name == "resolve":
            info.push_constant('VEC4', "state")  # full passes done, rows of the next one, masked
            samplers = ("accum", "full_aux", "preview", "preview_aux", "mask")
            for slot, sampler in enumerate(samplers):
                info.sampler(slot, 'FLOAT_2D', sampler)
            info.fragment_out(0, 'VEC4', "out_color")
            info.fragment_out(1, 'VEC4', "out_depth")
        else:
            info.push_constant('VEC4', "rect")  # the traced rectangle, framebuffer pixels
            info.push_constant('VEC4', "projection_z")  # p22, p23, p32, p33
            info.sampler(0, 'FLOAT_2D', "depth_tex")
            info.sampler(1, 'FLOAT_2D', "color_tex")
            info.depth_write('ANY')
            info.fragment_out(0, 'VEC4', "out_color")
        info.vertex_source(shader.VERTEX)
        info.fragment_source(_RESOLVE if name == "resolve" else _PRESENT)
        _DISPLAY_SHADERS[name] = gpu.shader.create_from_info(info)
    return _DISPLAY_SHADERS[name]


def _display_key(scene) -> tuple | None:
    """What Blender's display space shader reads of the scene (curve mapping: only whether)."""
    if scene is None:
        return None
    view, display = scene.view_settings, scene.display_settings
    return (
        display.display_device,
        view.view_transform,
        view.look,
        view.exposure,
        view.gamma,
        view.use_curve_mapping,
    )


class _Managed:
    """Display-referred colour at one size: Blender's display space shader (its view transform
    and look) applied to the rows that changed, so a frame transforms only those; `key` is the
    colour management it was made with."""

    def __init__(self, size: tuple[int, int]):
        import gpu

        self.key = None
        self.size = size
        self.texture = gpu.types.GPUTexture(size, format='RGBA16F')
        self.framebuffer = gpu.types.GPUFrameBuffer(color_slots=(self.texture,))

    # why: viewport.ViewportSession, named and not imported (viewport.py imports this module)
    def update(self, session: ViewportSession, color, rows: tuple[int, int] | None = None):
        import gpu
        from mathutils import Matrix

        width, height = self.size
        lo, hi = rows or (0, height)
        image = gpu.shader.from_builtin('IMAGE')
        full = ((-1, -1), (1, -1), (-1, 1), (1, 1))
        uv = ((0, 0), (1, 0), (0, 1), (1, 1))
        batch = session._batch(image, "managed", {"pos": full, "texCoord": uv})
        with self.framebuffer.bind(), gpu.matrix.push_pop(), gpu.matrix.push_pop_projection():
            gpu.matrix.load_identity()
            gpu.matrix.load_projection_matrix(Matrix.Identity(4))
            gpu.state.blend_set('NONE')
            gpu.state.scissor_test_set(True)
            gpu.state.scissor_set(0, lo, width, hi - lo)
            managed = session.engine is not None and session._bpy_scene is not None
            if managed:  # binds Blender's image shader for scene-linear colour
                session.engine.bind_display_space_shader(session._bpy_scene)
            else:
                image.bind()
            image.uniform_sampler("image", color)
            batch.draw(image)
            if managed:
                session.engine.unbind_display_space_shader()
            gpu.state.scissor_set(0, 0, width, height)
            gpu.state.scissor_test_set(False)


def _finish(framebuffer) -> None:
    """Waits for the GPU: reading a pixel back ends the queued draws, so times are real."""
    framebuffer.read_color(0, 0, 1, 1, 4, 0, 'FLOAT')


class Offscreen:
    """A stand-in for the viewport's framebuffer, as Blender's: RGBA16F colour and a depth
    buffer. For tests and the benchmark, which have no window."""

    def __init__(self, width: int, height: int):
        import gpu

        self.size = (width, height)
        self.color = gpu.types.GPUTexture((width, height), format='RGBA16F')
        self.depth = gpu.types.GPUTexture((width, height), format='DEPTH_COMPONENT32F')
        self.framebuffer = gpu.types.GPUFrameBuffer(depth_slot=self.depth, color_slots=self.color)

    def read(self) -> dict[str, np.ndarray]:
        w, h = self.size
        depth = self.depth.read()
        depth.dimensions = w * h
        return {
            "color": gpu_runtime._read(self.color, w, h),
            "depth": np.array(depth, dtype=np.float32).reshape(h, w),
        }
