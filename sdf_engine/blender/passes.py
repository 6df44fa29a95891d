"""The render passes: one table saying which view-layer switch enables each pass and where
its values come from in the tracer's outputs (see glsl/main.glsl)."""

from __future__ import annotations

from dataclasses import dataclass, replace


@dataclass(frozen=True)
class PassSpec:
    name: str  # Blender's pass name (5.0's; `PASSES` holds the running Blender's)
    chan_id: str  # channel letters
    type: str  # 'COLOR', 'VECTOR', 'VALUE'
    flag: str | None  # ViewLayer property that enables it; None: always on
    target: str  # which tracer output holds it
    components: tuple[int, ...]  # which components of that output
    label: str = ""  # how the pass switch reads in the View Layer panel

    @property
    def channels(self) -> int:
        return len(self.components)


# fmt: off
PASSES = (
    PassSpec("Combined", "RGBA", 'COLOR', None, "color", (0, 1, 2, 3), "Combined"),
    PassSpec("Depth", "Z", 'VALUE', "use_pass_z", "aux", (0,), "Depth"),
    PassSpec("Normal", "XYZ", 'VECTOR', "use_pass_normal", "normal", (0, 1, 2), "Normal"),
    PassSpec("Material Index", "X", 'VALUE', "use_pass_material_index", "aux", (2,),
             "Material Index"),
    PassSpec("Position", "XYZ", 'VECTOR', "use_pass_position", "position", (0, 1, 2), "Position"),
    PassSpec("Ambient Occlusion", "RGB", 'COLOR', "use_pass_ambient_occlusion", "normal",
             (3, 3, 3), "AO"),
    PassSpec("Emission", "RGB", 'COLOR', "use_pass_emit", "emission", (0, 1, 2), "Emission"),
    PassSpec("Shadow", "X", 'VALUE', "sdf.use_pass_shadow", "position", (3,), "Shadow"),
    PassSpec("Steps", "X", 'VALUE', "sdf.use_pass_steps", "aux", (1,), "Steps (debug)"),
    # Cycles' names, which the compositor's Denoise node takes as its guides
    PassSpec("Denoising Normal", "XYZ", 'VECTOR', "sdf.use_pass_denoising", "normal", (0, 1, 2),
             "Denoising Data"),
    PassSpec("Denoising Albedo", "RGB", 'COLOR', "sdf.use_pass_denoising", "albedo", (0, 1, 2),
             "Denoising Data"),
)
# fmt: on

# Blender 5.0 renamed three of its passes; 4.5's compositor and files know the old names
LEGACY_NAMES = {"Material Index": "IndexMA", "Ambient Occlusion": "AO", "Emission": "Emit"}


def _named_for(version: tuple[int, ...]) -> tuple[PassSpec, ...]:
    if version >= (5, 0, 0):
        return PASSES
    return tuple(replace(spec, name=LEGACY_NAMES.get(spec.name, spec.name)) for spec in PASSES)


try:
    import bpy

    PASSES = _named_for(bpy.app.version)
except ImportError:  # (the core's tests, without Blender)
    pass


def owner_and_name(view_layer, flag: str):
    """The struct and property of a pass switch: 'sdf.x' lives in the engine's view layer
    settings, the rest are Blender's own ViewLayer properties."""
    if flag.startswith("sdf."):
        return view_layer.sdf, flag[4:]
    return view_layer, flag


def list_passes(view_layer):
    """The passes this view layer asks for."""
    for spec in PASSES:
        if spec.flag is None or getattr(*owner_and_name(view_layer, spec.flag)):
            yield spec
