"""IR -> GLSL. Pure and deterministic: the same topology gives the same source, whatever the
values, because every value is read from the parameter block `SDF_P[slot]`. A final render may
fold constants instead (`constants`): the values that do not change with the frame become
literals, so the compiler unrolls loops and folds arithmetic (measured: twice as fast on
llvmpipe), at the price of a compile whenever one of them changes.

The generated part is two functions over the same tree (the seed's "two algebras"):
`float sdf_map(vec3 p)` for the distance and `SdfSurface sdf_surface(vec3 p)` for the material
at a surface point, blended where smooth operations meet.
"""

from __future__ import annotations

import hashlib
import weakref
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from . import bounds, ir
from .registry import FrameContext, GpuArg, Kind, Op

FLOAT32_MAX = float(np.finfo(np.float32).max)
SLOTS_ATTR = "SDF_P"  # the parameter block's vec4s (glsl/prelude.glsl: the block P or a copy)
DEFAULT_SURFACE = ("static", 0, "p")  # bodies under no Material node


@dataclass(frozen=True)
class Program:
    """What the GPU runtime needs for one topology."""

    key: str  # topology hash (and folded values' hash): the shader cache key
    functions: str  # the op library functions this tree uses, each once, in a stable order
    scene: str  # sdf_map and sdf_surface
    n_slots: int  # vec4 slots in the parameter block

    @property
    def source(self) -> str:
        return self.functions + "\n" + self.scene


def slot_layout(root: ir.Node) -> Iterator[tuple[ir.Node, list[tuple[GpuArg, int]]]]:
    """Per node in walk order, its GPU arguments and their slots. One vec4 per argument: the
    block stays simple to pack and to read, and 4096 slots (64 KiB) is far more than trees use."""
    slot = 0
    for n in ir.walk(root):
        args = []
        for arg in n.definition.arguments():
            args.append((arg, slot))
            slot += 1
        yield n, args


def op_slot_count(root: ir.Node) -> int:
    return sum(len(args) for _, args in slot_layout(root))


def pack_params(root: ir.Node, ctx: FrameContext | None = None) -> np.ndarray:
    """(n_slots, 4) float32: the parameter block for this tree's values in this frame: the ops'
    arguments, then the bounding boxes (bounds.pack)."""
    ctx = ctx or FrameContext()
    rows: list[np.ndarray] = []
    for n, args in slot_layout(root):
        own = None if n.definition.reads_frame else _ROWS.get(n)
        if own is None:
            own = _node_rows(n, args, ctx)
            if not n.definition.reads_frame:
                _ROWS[n] = own
        rows.append(own)
    ops = np.concatenate(rows) if rows else np.zeros((0, 4), dtype=np.float32)
    return np.concatenate([ops, bounds.pack(root, ctx)])


# A node's packed rows where they read no frame context: nodes are immutable, and the viewport
# packs the same tree every frame.
_ROWS: weakref.WeakKeyDictionary[ir.Node, np.ndarray] = weakref.WeakKeyDictionary()


def _node_rows(n: ir.Node, args, ctx: FrameContext) -> np.ndarray:
    packed = n.definition.packed(n.params, ctx)
    rows = np.zeros((len(args), 4), dtype=np.float32)
    for i, (arg, _) in enumerate(args):
        value = np.atleast_1d(np.asarray(packed[arg.name], dtype=np.float64))
        # why: extreme values (a location near the float limit over a tiny scale) would
        # overflow float32 into inf; the largest float keeps the body as far, and finite
        rows[i, : value.size] = np.clip(value, -FLOAT32_MAX, FLOAT32_MAX)
    return rows


def menu_constants(root: ir.Node) -> dict[int, np.ndarray]:
    """The slots of menu choices (ir.menus): literals in every program, the viewport's too,
    since a menu is part of the topology. A Material's pattern: the plain colour then leaves
    out the noise pattern's code (its compile and first draw 15% shorter on the demo, its
    frames 8% faster)."""
    out = {}
    for n, args in slot_layout(root):
        choices = {p.name for p in n.definition.params if p.items}
        for arg, slot in args:
            if arg.name in choices:  # an INT the op does not pack (registry._check)
                out[slot] = np.array([n.params[arg.name], 0.0, 0.0, 0.0], dtype=np.float32)
    return out


def constant_slots(root: ir.Node, ctx: FrameContext) -> dict[int, np.ndarray]:
    """The op slots whose values do not depend on the frame (camera, pixel footprint, LOD
    scale): the same when packed under `ctx` and under a different context. Folding just these
    keeps a moving camera from recompiling."""
    other = FrameContext(
        view_origin=tuple(v + 1.618 for v in ctx.view_origin),
        pixel_angle=ctx.pixel_angle * 1.5 + 1e-3,
        lod_scale=ctx.lod_scale * 0.5 + 0.25,
        view_range=ctx.view_range * 0.5 + 7.0,
    )
    a, b = pack_params(root, ctx), pack_params(root, other)
    return {i: a[i] for i in range(op_slot_count(root)) if np.array_equal(a[i], b[i])}


def _literal(x: float) -> str:
    """A GLSL float literal that reads back as exactly this float32."""
    text = repr(float(np.float32(x)))
    return text if any(c in text for c in ".e") else text + ".0"


def _read(arg: GpuArg, slot: int, constants: dict[int, np.ndarray] | None = None) -> str:
    if constants is not None and slot in constants:
        v = constants[slot]
        return {
            "float": lambda: _literal(v[0]),
            "int": lambda: str(int(v[0])),
            "bool": lambda: "true" if v[0] != 0.0 else "false",
            "vec3": lambda: f"vec3({', '.join(_literal(x) for x in v[:3])})",
            "vec4": lambda: f"vec4({', '.join(_literal(x) for x in v)})",
        }[arg.glsl]()
    base = f"{SLOTS_ATTR}[{slot}]"
    return {
        "float": f"{base}.x",
        "int": f"int({base}.x)",
        "bool": f"({base}.x != 0.0)",
        "vec3": f"{base}.xyz",
        "vec4": base,
    }[arg.glsl]


class _Emitter:
    """Straight-line SSA code for one function. A value is keyed by (node, point variable,
    material context): a shared subtree under the same point and material is computed once.

    With materials, each value also carries its surface: either ("static", k, q), the k-th
    Material node (0: the default) evaluated at point variable q, known at compile time, or
    ("dynamic", var), an SdfSurface variable where children with different surfaces meet."""

    def __init__(
        self,
        root: ir.Node,
        with_material: bool,
        bound_slot: dict[int, int],
        constants: dict[int, np.ndarray] | None,
    ):
        self.lines: list[str] = []
        self.counter = 0
        self.with_material = with_material
        self.layout = {id(n): args for n, args in slot_layout(root)}
        self.material_index = {id(m): i + 1 for i, m in enumerate(ir.materials(root))}
        self.material_nodes = {i + 1: m for i, m in enumerate(ir.materials(root))}
        self.memo: dict[tuple, tuple[str, tuple]] = {}
        # Subtrees that skip themselves far from their box (bounds.py), by id -> first slot.
        self.bound_slot = bound_slot
        self.constants = constants

    def fresh(self, prefix: str) -> str:
        self.counter += 1
        return f"{prefix}{self.counter}"

    def emit(self, n: ir.Node, p: str, material: tuple = DEFAULT_SURFACE) -> tuple[str, tuple]:
        """-> (distance variable, surface) of node n evaluated at point p."""
        key = (id(n), p, material if self.with_material else None)
        if key not in self.memo:
            if id(n) in self.bound_slot:
                self.memo[key] = self._emit_bounded(n, p, material)
            else:
                self.memo[key] = self._emit(n, n.definition, p, material)
        return self.memo[key]

    def _emit_bounded(self, n: ir.Node, p: str, material: tuple) -> tuple[str, tuple]:
        """Far from the subtree's box its bound stands in for it; near, it is evaluated. Values
        computed inside the branch are scoped to it, as in a copy loop."""
        slot = self.bound_slot[id(n)]
        d, b = self.fresh("d"), self.fresh("b")
        lo, hi, scale = (f"{SLOTS_ATTR}[{slot + i}]" for i in range(bounds.SLOTS))
        self.lines.append(f"float {b} = sdf_bound({p}, {lo}, {hi});")
        self.lines.append(f"float {d} = {b};")
        outer_lines, outer_memo = self.lines, dict(self.memo)
        self.lines = []
        child, surface = self._emit(n, n.definition, p, material)
        self.lines.append(f"{d} = {child};")
        if self.with_material and surface != material:
            # The branch's surface is copied out; where it is skipped, its weight in the
            # combination above is 0 (the bound exceeds the blends' margins), so any will do.
            s = self.fresh("s")
            outer_lines.append(f"SdfSurface {s} = SdfSurface(sdf_default_material(), 0);")
            self.lines.append(f"{s} = {self.surface(surface)};")
            surface = ("dynamic", s)
        body, self.lines, self.memo = self.lines, outer_lines, outer_memo
        self.lines.append(f"if (!sdf_far({b}, {hi}, {scale})) {{")
        self.lines.extend("    " + line for line in body)
        self.lines.append("}")
        return d, surface

    def args(self, node: ir.Node) -> str:
        return ", ".join(_read(a, s, self.constants) for a, s in self.layout[id(node)])

    def _call(self, name: str, *first: str, node: ir.Node) -> str:
        extra = self.args(node)
        return f"{name}({', '.join(first + ((extra,) if extra else ()))})"

    def surface(self, surface: tuple) -> str:
        """An SdfSurface expression for a static or dynamic surface."""
        if surface[0] == "dynamic":
            return surface[1]
        _, k, q = surface
        if k == 0:
            return "SdfSurface(sdf_default_material(), 0)"
        node = self.material_nodes[k]
        return f"SdfSurface({self._call(node.definition.glsl_name, 'p', q, node=node)}, {k})"

    def _emit(self, n: ir.Node, op: Op, p: str, material: tuple) -> tuple[str, tuple]:
        d = self.fresh("d")
        if op.kind is Kind.PRIMITIVE:
            self.lines.append(f"float {d} = {self._call(op.glsl_name, p, node=n)};")
            return d, material
        if op.kind is Kind.DOMAIN:
            if op.copies > 1:
                child, surface = self._emit_copies(n, op, p, material)
            else:
                q = self.fresh("p")
                self.lines.append(f"vec3 {q} = {self._call(op.glsl_name, p, node=n)};")
                child, surface = self.emit(n.inputs[0], q, material)
            if op.post_glsl_name:
                self.lines.append(f"float {d} = {self._call(op.post_glsl_name, child, node=n)};")
                return d, surface
            return child, surface
        if op.kind is Kind.MATERIAL:
            return self.emit(n.inputs[0], p, ("static", self.material_index[id(n)], p))
        # Kind.COMBINE
        children = [self.emit(c, p, material) for c in n.inputs]
        dists = [c[0] for c in children]
        point = (p,) if op.point_arg else ()
        self.lines.append(f"float {d} = {self._call(op.glsl_name, *dists, *point, node=n)};")
        if not self.with_material or len(children) == 1 or children[0][1] == children[1][1]:
            return d, children[0][1]
        s = self.fresh("s")
        weight = self._call(op.glsl_name + "Weight", *dists, node=n)
        a, b = self.surface(children[0][1]), self.surface(children[1][1])
        self.lines.append(f"SdfSurface {s} = sdf_mix_surface({a}, {b}, {weight});")
        return d, ("dynamic", s)

    def _emit_copies(self, n: ir.Node, op: Op, p: str, material: tuple) -> tuple[str, tuple]:
        """The union of `op.copies` evaluations of the child, in a loop over the copy index.
        Values computed inside the loop body are scoped to it, so the memo is restored after,
        and a surface that depends on the loop is copied out where the copy is nearer."""
        d, s, copy, q = self.fresh("d"), self.fresh("s"), self.fresh("copy"), self.fresh("p")
        outer_lines, outer_memo = self.lines, dict(self.memo)
        self.lines = [f"vec3 {q} = {self._call(op.glsl_name, p, copy, node=n)};"]
        child, surface = self.emit(n.inputs[0], q, material)
        inner = surface != material and self.with_material
        if inner:
            self.lines.append(
                f"if ({child} < {d}) {{ {d} = {child}; {s} = {self.surface(surface)}; }}"
            )
        else:
            self.lines.append(f"{d} = min({d}, {child});")
        body, self.lines, self.memo = self.lines, outer_lines, outer_memo
        self.lines.append(f"float {d} = 1e30;")
        if inner:
            self.lines.append(f"SdfSurface {s} = {self.surface(material)};")
        count = str(op.copies)
        if op.copies_arg:  # the copies this node needs, at most op.copies
            arg, slot = next((a, s) for a, s in self.layout[id(n)] if a.name == op.copies_arg)
            count = f"min({_read(arg, slot, self.constants)}, {op.copies})"
        self.lines.append(f"for (int {copy} = 0; {copy} < {count}; {copy}++) {{")
        self.lines.extend("    " + line for line in body)
        self.lines.append("}")
        return d, (("dynamic", s) if inner else material)


def _function(
    root: ir.Node,
    with_material: bool,
    bound_slot: dict[int, int],
    constants: dict[int, np.ndarray] | None,
) -> str:
    e = _Emitter(root, with_material, bound_slot, constants)
    d, surface = e.emit(root, "p")
    body = "\n".join("    " + line for line in e.lines)
    if with_material:
        return f"SdfSurface sdf_surface(vec3 p) {{\n{body}\n    return {e.surface(surface)};\n}}\n"
    return f"float sdf_map(vec3 p) {{\n{body}\n    return {d};\n}}\n"


def generate(
    root: ir.Node, constants: dict[int, np.ndarray] | None = None, probe: bool = False
) -> Program:
    """`constants`: op slots to write as literals (constant_slots()); None reads every value
    from the parameter block, so that a value edit needs no compile (the viewport). `probe`:
    the debug program that draws field slices (glsl/probe.glsl) instead of a picture; a
    program of its own, since the compiler inlines the field once more for it (measured: 0.7 s
    of the demo's 2.4 s compile on llvmpipe)."""
    used: dict[str, Op] = {}
    for n in ir.walk(root):
        used.setdefault(n.op, n.definition)
    functions = "\n".join(used[k].glsl.strip() + "\n" for k in sorted(used))
    # The boxes follow the ops' slots, in bounds.tested() order, the root's last (bounds.pack).
    # The material pass tests them too: at a surface point the other bodies are far.
    literal = {**menu_constants(root), **(constants or {})}
    first = op_slot_count(root)
    tested = bounds.tested(root)
    bound_slot = {id(n): first + bounds.SLOTS * i for i, n in enumerate(tested)}
    scene_box = first + bounds.SLOTS * len(tested)
    scene = (
        ("#define SDF_PROBE\n" if probe else "")
        + f"#define SDF_SCENE_BOX {scene_box}\n"
        + _function(root, False, bound_slot, literal)
        + "\n"
        + _function(root, True, bound_slot, literal)
    )
    key = ir.topology_key(root) + ("-probe" if probe else "")
    if constants:
        folded = b"".join(np.int32(i).tobytes() + v.tobytes() for i, v in sorted(constants.items()))
        key += "-" + hashlib.sha1(folded).hexdigest()[:12]
    return Program(key, functions, scene, scene_box + bounds.SLOTS)
