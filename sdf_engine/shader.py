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
STAGES = ("camera", "march", "light", "probe", "main")  # order matters: each uses the ones before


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


def assemble(program: Program) -> ShaderSource:
    slots = max(program.n_slots, 1)  # why: GLSL has no zero-length arrays
    typedefs = frame.glsl_struct() + f"struct SdfParams {{\n    vec4 v[{slots}];\n}};\n"
    parts = [_stage("prelude"), _stage("noise"), program.functions, program.scene] + [
        _stage(s) for s in STAGES
    ]
    return ShaderSource(typedefs, "\n".join(parts), VERTEX, slots)
