"""IR -> GLSL. Pure and deterministic: the same topology gives the same source, whatever the
values, because every value is read from the parameter block `P.v[slot]`.

The generated part is two functions over the same tree (the seed's "two algebras"):
`float sdf_map(vec3 p)` for the distance and `int sdf_material_id(vec3 p)` for the material at
a surface point, plus `SdfMaterial sdf_material(int id)` reading the material table.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from . import ir
from .registry import FrameContext, GpuArg, Kind, Op

SLOTS_ATTR = "P.v"  # the parameter block: a std140 uniform block of vec4s, named P


@dataclass(frozen=True)
class Program:
    """What the GPU runtime needs for one topology."""

    key: str  # topology hash: the shader cache key
    functions: str  # the op library functions this tree uses, each once, in a stable order
    scene: str  # sdf_map, sdf_material_id, sdf_material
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


def pack_params(root: ir.Node, ctx: FrameContext | None = None) -> np.ndarray:
    """(n_slots, 4) float32: the parameter block for this tree's values in this frame."""
    rows: list[np.ndarray] = []
    for n, args in slot_layout(root):
        packed = n.definition.packed(n.params, ctx)
        for arg, _ in args:
            row = np.zeros(4, dtype=np.float32)
            value = np.atleast_1d(np.asarray(packed[arg.name], dtype=np.float64))
            row[: value.size] = value
            rows.append(row)
    return np.array(rows, dtype=np.float32).reshape(-1, 4)


def _read(arg: GpuArg, slot: int) -> str:
    base = f"{SLOTS_ATTR}[{slot}]"
    return {
        "float": f"{base}.x",
        "int": f"int({base}.x)",
        "bool": f"({base}.x != 0.0)",
        "vec3": f"{base}.xyz",
        "vec4": base,
    }[arg.glsl]


class _Emitter:
    """Straight-line SSA code for one function. A value is keyed by (node, point variable): a
    shared subtree under the same point is computed once."""

    def __init__(self, root: ir.Node, with_material: bool):
        self.lines: list[str] = []
        self.counter = 0
        self.with_material = with_material
        self.args = {
            id(n): ", ".join(_read(a, s) for a, s in args) for n, args in slot_layout(root)
        }
        self.material_index = {id(m): i + 1 for i, m in enumerate(ir.materials(root))}
        self.memo: dict[tuple[int, str], tuple[str, str]] = {}

    def fresh(self, prefix: str) -> str:
        self.counter += 1
        return f"{prefix}{self.counter}"

    def emit(self, n: ir.Node, p: str) -> tuple[str, str]:
        """-> (distance variable, material expression) of node n evaluated at point p."""
        key = (id(n), p)
        if key not in self.memo:
            self.memo[key] = self._emit(n, n.definition, p)
        return self.memo[key]

    def _call(self, name: str, *first: str, node: ir.Node) -> str:
        extra = self.args[id(node)]
        return f"{name}({', '.join(first + ((extra,) if extra else ()))})"

    def _emit(self, n: ir.Node, op: Op, p: str) -> tuple[str, str]:
        d = self.fresh("d")
        if op.kind is Kind.PRIMITIVE:
            self.lines.append(f"float {d} = {self._call(op.glsl_name, p, node=n)};")
            return d, "-1"
        if op.kind is Kind.DOMAIN:
            if op.copies > 1:
                child, mat = self._emit_copies(n, op, p)
            else:
                q = self.fresh("p")
                self.lines.append(f"vec3 {q} = {self._call(op.glsl_name, p, node=n)};")
                child, mat = self.emit(n.inputs[0], q)
            if op.post_glsl_name:
                self.lines.append(f"float {d} = {self._call(op.post_glsl_name, child, node=n)};")
                return d, mat
            return child, mat
        if op.kind is Kind.MATERIAL:
            child, mat = self.emit(n.inputs[0], p)
            if not self.with_material or mat.isdigit():  # an inner material already decided
                return child, mat
            if mat == "-1":  # nothing below has a material: decided at compile time
                return child, str(self.material_index[id(n)])
            m = self.fresh("m")
            self.lines.append(f"int {m} = {mat} < 0 ? {self.material_index[id(n)]} : {mat};")
            return child, m
        # Kind.COMBINE
        children = [self.emit(c, p) for c in n.inputs]
        dists = [c[0] for c in children]
        point = (p,) if op.point_arg else ()
        self.lines.append(f"float {d} = {self._call(op.glsl_name, *dists, *point, node=n)};")
        if not self.with_material or len(children) == 1 or children[0][1] == children[1][1]:
            return d, children[0][1]
        m = self.fresh("m")
        pick = self._call(op.glsl_name + "Pick", *dists, node=n)
        self.lines.append(f"int {m} = {pick} ? {children[1][1]} : {children[0][1]};")
        return d, m

    def _emit_copies(self, n: ir.Node, op: Op, p: str) -> tuple[str, str]:
        """The union of `op.copies` evaluations of the child, in a loop over the copy index.
        Values computed inside the loop body are scoped to it, so the memo is restored after."""
        d, m, copy, q = self.fresh("d"), self.fresh("m"), self.fresh("copy"), self.fresh("p")
        outer_lines, outer_memo = self.lines, dict(self.memo)
        self.lines = [f"vec3 {q} = {self._call(op.glsl_name, p, copy, node=n)};"]
        child, mat = self.emit(n.inputs[0], q)
        body, self.lines, self.memo = self.lines, outer_lines, outer_memo
        dynamic = self.with_material and not (mat.isdigit() or mat == "-1")
        if dynamic:
            body.append(f"if ({child} < {d}) {{ {d} = {child}; {m} = {mat}; }}")
        else:
            body.append(f"{d} = min({d}, {child});")
        self.lines.append(f"float {d} = 1e30;")
        if dynamic:
            self.lines.append(f"int {m} = -1;")
        self.lines.append(f"for (int {copy} = 0; {copy} < {op.copies}; {copy}++) {{")
        self.lines.extend("    " + line for line in body)
        self.lines.append("}")
        return d, (m if dynamic else mat)


def _function(root: ir.Node, with_material: bool) -> str:
    e = _Emitter(root, with_material)
    d, m = e.emit(root, "p")
    body = "\n".join("    " + line for line in e.lines)
    if with_material:
        return f"int sdf_material_id(vec3 p) {{\n{body}\n    return max({m}, 0);\n}}\n"
    return f"float sdf_map(vec3 p) {{\n{body}\n    return {d};\n}}\n"


def _material_table(root: ir.Node) -> str:
    cases = []
    layout = {id(n): args for n, args in slot_layout(root)}
    for i, m in enumerate(ir.materials(root)):
        args = ", ".join(_read(a, s) for a, s in layout[id(m)])
        cases.append(f"    if (id == {i + 1}) return {m.definition.glsl_name}({args});")
    default = "    return SdfMaterial(vec3(0.8), 0.0, 0.5, 0.0);"
    return "SdfMaterial sdf_material(int id) {\n" + "\n".join(cases + [default]) + "\n}\n"


def generate(root: ir.Node) -> Program:
    used: dict[str, Op] = {}
    for n in ir.walk(root):
        used.setdefault(n.op, n.definition)
    functions = "\n".join(used[k].glsl.strip() + "\n" for k in sorted(used))
    scene = _function(root, False) + "\n" + _function(root, True) + "\n" + _material_table(root)
    n_slots = sum(len(args) for _, args in slot_layout(root))
    return Program(ir.topology_key(root), functions, scene, n_slots)
