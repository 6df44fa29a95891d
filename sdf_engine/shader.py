"""Assembles the full fragment shader from the generated scene and the static stages in
`glsl/`. Pure: returns text, and the block declarations the GPU runtime binds. The same source
serves final renders and (later) the viewport and the standalone benchmark runner."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path

from . import frame
from .codegen import Program

GLSL_DIR = Path(__file__).parent / "glsl"
# order matters: each uses the ones before
STAGES = ("random", "camera", "march", "bsdf", "light", "probe", "main")
# Fragment outputs, in slot order (see glsl/main.glsl): colour; normal and AO; depth, steps,
# material index and hit; position and shadow; emission (and the counting build's evaluations);
# the first hit's albedo (the denoiser's guide).
OUTPUTS = ("color", "normal", "aux", "position", "emission", "albedo")
# The colour targets one draw binds at most where a device's limits are the portable ones:
# Vulkan guarantees 4 attachments and Apple GPUs blend 512 bits a pixel (4 RGBA32F). There the
# outputs are drawn in pages of this many (SDF_OUTPUT_PAGES: the push constant sdf_output_page
# picks which outputs go to slots 0 to 3), a second draw only where a pass needs a later one.
PAGE_SIZE = 4


def output_pages(paged: bool) -> tuple[tuple[str, ...], ...]:
    """The outputs each draw writes, in its slot order: all in one, or PAGE_SIZE at a time."""
    if not paged:
        return (OUTPUTS,)
    return tuple(OUTPUTS[i : i + PAGE_SIZE] for i in range(0, len(OUTPUTS), PAGE_SIZE))


# The resources every tracer program declares, as gpu.types.GPUShaderCreateInfo takes them
# (gpu_runtime.CompiledShader) and as the cross-backend check declares them for each backend
# (tools/shader_check.py): uniform blocks (binding, struct, name), push constants (type, name),
# samplers (binding, name).
# fmt: off
UNIFORM_BLOCKS = ((0, "SdfFrame", "F"),    # the frame: camera, lights, settings (frame.py)
                  (1, "SdfParams", "P"),   # node values (codegen.pack_params)
                  (2, "SdfParams", "Q"))   # motion blur: the values at the shutter's close
PUSH_CONSTANTS = (("VEC2", "tile_offset"),)
PAGED_PUSH_CONSTANTS = (("INT", "sdf_output_page"),)
SAMPLERS = ((0, "sdf_mask"),      # the adaptive pass's (adaptive.py)
            (1, "sdf_data_tex"),  # groups, grids, a large block (joins.py)
            (2, "sdf_points"),    # the probe's points (probe.glsl, bake.py)
            (3, "sdf_image_table"),   # the image pool's slots (shading/images.py)
            (4, "sdf_image_bytes"),   # its 8-bit texels
            (5, "sdf_image_floats"))  # and its float ones
# fmt: on

# Blender's METAL_CONSTRUCTOR_n macros (glsl/prelude.glsl's Metal rules): its prelude defines
# _1 to _4 on every backend (empty stubs on OpenGL and Vulkan; 5.0 adds _5 to _7, which we
# leave unused for 4.5); compilers outside Blender (the standalone runner) know none of them.
STUBS = "".join(
    f"#ifndef METAL_CONSTRUCTOR_{n}\n#define METAL_CONSTRUCTOR_{n}(name"
    + "".join(f", t{i}, m{i}" for i in range(1, n + 1))
    + ")\n#endif\n"
    for n in range(1, 5)
)


@cache
def _stage(name: str) -> str:
    return (GLSL_DIR / f"{name}.glsl").read_text(encoding="utf-8")


@dataclass(frozen=True)
class ShaderSource:
    typedefs: str  # struct definitions of the two uniform blocks
    fragment: str  # body without #version or resource declarations
    vertex: str
    n_param_slots: int
    paged: bool = False  # the outputs go out in pages (output_pages)


VERTEX = """
void main() {
    gl_Position = vec4(pos, 0.0, 1.0);
}
"""


def is_software(renderer: str) -> bool:
    """A CPU rasterizer (GL_RENDERER): there the tracer copies the parameter block first."""
    return any(name in renderer.lower() for name in ("llvmpipe", "softpipe", "swrast"))


def _copy_params(slots: int) -> str:
    """sdf_copy_params(): the block into its private copy (SDF_LOCAL_PARAMS), an element a
    statement. why: Metal assigns no array whole, and a loop's variable index made llvmpipe
    keep the whole copy in memory instead of registers (S1 and S2 drew 1.5x slower)."""
    copies = "".join(f"    sdf_p[{i}] = P.v[{i}];\n" for i in range(slots))
    return (
        "#if defined(SDF_LOCAL_PARAMS) && !defined(SDF_PARAMS_IN_DATA)\n"
        f"void sdf_copy_params() {{\n{copies}}}\n#endif\n"
    )


def assemble(
    program: Program, count_evals: bool = False, local_params: bool = False, paged: bool = False
) -> ShaderSource:
    """`count_evals`: the benchmark's counting build, which writes the number of field
    evaluations of each pixel to the emission target's alpha. `local_params`: copy the
    parameter block into a private array first (for CPU rasterizers, is_software()).
    `paged`: the outputs in pages of PAGE_SIZE targets (output_pages)."""
    return assemble_scene(
        program.source,
        program.n_slots,
        count_evals,
        local_params,
        program.params_in_data,
        program.motion,
        paged,
    )


def assemble_scene(
    scene: str,
    n_slots: int,
    count_evals: bool = False,
    local_params: bool = False,
    params_in_data: bool = False,
    motion: bool = False,
    paged: bool = False,
) -> ShaderSource:
    """The full program around scene code that defines sdf_map, sdf_surface and SDF_SCENE_BOX
    (generated, or written by hand for the benchmark). `params_in_data`: the block is too
    large for a uniform buffer and is read from the data texture (codegen.MAX_UNIFORM_SLOTS);
    the uniform block then has one unused slot. `motion`: motion blur, the values mixed
    between block P (the shutter's open) and block Q (its close) at each sample's time (with
    `params_in_data`, Q's rows follow P's in the texture: codegen.pack_motion)."""
    slots = 1 if params_in_data else max(n_slots, 1)  # why: GLSL has no zero-length arrays
    typedefs = frame.glsl_struct() + f"struct SdfParams {{\n    vec4 v[{slots}];\n}};\n"
    defines = f"#define SDF_N_SLOTS {slots}\n#define SDF_BLOCK_ROWS {n_slots}\n"
    defines += "#define SDF_COUNT_EVALS\n" if count_evals else ""
    defines += "#define SDF_LOCAL_PARAMS\n" if local_params else ""
    defines += "#define SDF_PARAMS_IN_DATA\n" if params_in_data else ""
    defines += "#define SDF_MOTION\n" if motion else ""
    defines += "#define SDF_OUTPUT_PAGES\n" if paged else ""
    parts = [defines + STUBS + _stage("prelude"), _copy_params(slots), _stage("noise"), scene] + [
        _stage(s) for s in STAGES
    ]
    return ShaderSource(typedefs, "\n".join(parts), VERTEX, slots, paged)
