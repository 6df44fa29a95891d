"""Codegen's last step: generate(), one topology's Program. The op functions the tree uses,
each once; the groups' functions (groups.py); then sdf_map and sdf_surface over the prepared
tree (emitter.py), reading the slots layout.py gives. Imports layout.py, emitter.py,
groups.py and bounds, ir, joins, registry; not packing.py (the values are the caller's)."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from .. import bounds, ir, joins
from ..registry import Op
from . import layout
from .emitter import DEFAULT_SURFACE, _Emitter, _function, _read
from .groups import _group_functions
from .layout import PORTABLE_UNIFORM_SLOTS, menu_constants, op_slot_count, prepared, slot_layout


@dataclass(frozen=True)
class Program:
    """What the GPU runtime needs for one topology."""

    key: str  # topology hash (and folded values' hash): the shader cache key
    functions: str  # the op library functions this tree uses, each once, in a stable order
    scene: str  # the groups' functions, sdf_map and sdf_surface
    n_slots: int  # vec4 slots in the parameter block
    # The block exceeds the uniform block's slots: the program reads it from the data texture.
    params_in_data: bool = False
    motion: bool = False  # motion blur: values mixed between two blocks (shader.assemble)

    @property
    def source(self) -> str:
        return self.functions + "\n" + self.scene


def _scene_args(root: ir.Node, literal: dict[int, np.ndarray]) -> dict[int, list[str]]:
    """The GPU arguments of the nodes with block slots, as GLSL (literals where folded)."""
    return {
        id(n): [_read(a, f"SDF_P({slot})", literal.get(slot)) for a, slot in slots]
        for n, slots in slot_layout(root)
    }


def _surface_functions(nodes) -> str:
    """The Blender materials' graphs (shading.graph): the shader node functions they use, once
    each, then one function a graph structure (graphs of one structure share it)."""
    graphs = {}
    for n in nodes:
        graph = n.surface
        if graph is not None:
            graphs.setdefault(graph.glsl_name, graph)
    if not graphs:
        return ""
    sources = {}  # (in order: a library before what calls it)
    for name in sorted(graphs):
        for function, source in graphs[name].node_sources().items():
            sources.setdefault(function, source)
    parts = [source.strip() for source in sources.values()]
    parts += [graphs[k].glsl() for k in sorted(graphs)]
    # (only then do the tracer and the probe hand the material pass the normal)
    if any(g.uses_shading for g in graphs.values()):
        parts.insert(0, "#define SDF_SHADING_CONTEXT")
    return "\n".join(p + "\n" for p in parts)


def generate(
    root: ir.Node,
    constants: dict[int, np.ndarray] | None = None,
    probe: bool = False,
    path_tracing: bool = False,
    motion: bool = False,
    coverage: bool = False,
    uniform_slots: int = PORTABLE_UNIFORM_SLOTS,
) -> Program:
    """`constants`: op slots to write as literals (constant_slots()); None reads every value
    from the parameter block, so that a value edit needs no compile (the viewport). `probe`:
    the debug program that draws field slices (glsl/probe.glsl) instead of a picture; a
    program of its own, since the compiler inlines the field once more for it (measured: 0.7 s
    of the demo's 2.4 s compile on llvmpipe). `path_tracing`: the Path Tracing integrator's
    program; also one of its own, since its sampling code made every compile of the Direct
    one 0.3 s slower on llvmpipe (measured: a sphere's first draw 0.23 -> 0.53 s). `motion`:
    motion blur, which reads every value mixed between two blocks at the sample's time.
    `coverage`: coverage tracing of camera rays (Direct; glsl/main.glsl, sdf_coverage), a
    program of its own since it inlines the field once more. `uniform_slots`: the most the
    device's uniform block holds (at most MAX_UNIFORM_SLOTS); a larger block is read from the
    data texture."""
    flat, plan = prepared(root)
    used: dict[str, Op] = {}
    for n in [*ir.walk(flat), *(g.template for g in plan.groups)]:
        used.setdefault(n.op, n.definition)
    functions = "\n".join(used[k].glsl.strip() + "\n" for k in sorted(used))
    functions += _surface_functions([*ir.walk(flat), *(g.template for g in plan.groups)])
    # The boxes follow the ops' slots and the groups' headers, in bounds.tested() order, the
    # root's last (bounds.pack). The material pass tests them too: at a surface point the
    # other bodies are far.
    literal = {**menu_constants(root), **(constants or {})}
    first = op_slot_count(root)
    headers = {g.index: first + joins.GROUP_SLOTS * g.index for g in plan.groups}
    first += joins.GROUP_SLOTS * len(plan.groups)
    tested = bounds.tested(flat, plan.inside)
    bound_slot = {id(n): first + bounds.SLOTS * i for i, n in enumerate(tested)}
    scene_box = first + bounds.SLOTS * len(tested)
    n_block = scene_box + bounds.SLOTS
    scene_args = _scene_args(root, literal)
    materials = ir.materials(flat)
    first_slot = {id(n): slots[0][1] for n, slots in slot_layout(root) if slots}
    # (a Material inside a Join's group has its values in the instances' rows instead)
    rows = [str(first_slot.get(id(n), -1)) for n in materials]

    def emitter(with_material: bool) -> _Emitter:
        ids = [str(i + 1) for i in range(len(materials))]
        return _Emitter(with_material, scene_args, materials, ids, plan, bound_slot, headers, rows)

    scene = (
        ("#define SDF_PROBE\n" if probe else "")
        + ("#define SDF_PATH_TRACING\n" if path_tracing else "")
        + ("#define SDF_COVERAGE\n" if coverage and not path_tracing else "")
        + f"#define SDF_SCENE_BOX {scene_box}\n"
        + "".join(  # in walk order: a group in another one's input comes first
            _group_functions(g, headers, scene_args, materials, rows, plan) + "\n"
            for g in plan.groups
        )
        + _function("float sdf_map(vec3 p)", emitter(False), flat, DEFAULT_SURFACE)
        + "\n"
        + _function("SdfSurface sdf_surface(vec3 p)", emitter(True), flat, DEFAULT_SURFACE)
    )
    key = ir.topology_key(flat) + ("-probe" if probe else "") + ("-path" if path_tracing else "")
    key += "-motion" if motion else ""
    key += "-coverage" if coverage and not path_tracing else ""
    if constants:
        folded = b"".join(np.int32(i).tobytes() + v.tobytes() for i, v in sorted(constants.items()))
        key += "-" + hashlib.sha1(folded).hexdigest()[:12]
    in_data = n_block > min(uniform_slots, layout.MAX_UNIFORM_SLOTS)
    return Program(key, functions, scene, n_block, in_data, motion)
