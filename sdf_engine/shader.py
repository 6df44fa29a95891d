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


@cache
def _stage(name: str) -> str:
    return (GLSL_DIR / f"{name}.glsl").read_text(encoding="utf-8")


@dataclass(frozen=True)
class ShaderSource:
    typedefs: str  # struct definitions of the two uniform blocks
    fragment: str  # body without #version or resource declarations
    vertex: str
    n_param_slots: int


VERTEX = """
void main() {
    gl_Position = vec4(pos, 0.0, 1.0);
}
"""


def is_software(renderer: str) -> bool:
    """A CPU rasterizer (GL_RENDERER): there the tracer copies the parameter block first."""
    return any(name in renderer.lower() for name in ("llvmpipe", "softpipe", "swrast"))


def assemble(
    program: Program, count_evals: bool = False, local_params: bool = False
) -> ShaderSource:
    """`count_evals`: the benchmark's counting build, which writes the number of field
    evaluations of each pixel to the emission target's alpha. `local_params`: copy the
    parameter block into a private array first (for CPU rasterizers, is_software())."""
    return assemble_scene(
        program.source,
        program.n_slots,
        count_evals,
        local_params,
        program.params_in_data,
        program.motion,
    )


def assemble_scene(
    scene: str,
    n_slots: int,
    count_evals: bool = False,
    local_params: bool = False,
    params_in_data: bool = False,
    motion: bool = False,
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
    parts = [defines + _stage("prelude"), _stage("noise"), scene] + [_stage(s) for s in STAGES]
    return ShaderSource(typedefs, "\n".join(parts), VERTEX, slots)
