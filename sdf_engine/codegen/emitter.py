"""Codegen's GLSL emission: straight-line SSA code for one function over a tree (_Emitter):
the distance, and in the material pass the surface as weighted Material leaves, the box tests
of bounds.py, copy loops, and the Joins' two nearest members; and the arguments' GLSL reads
(block slot, data row or literal). groups.py and program.py build their functions with it.
Every walk runs without recursion (trampoline.py): a tree may be 10,000 deep. Imports bounds,
ir, joins, registry and trampoline; nothing else of codegen (it gets every slot from its
caller)."""

from __future__ import annotations

import numpy as np

from .. import bounds, ir, joins, trampoline
from ..registry import GpuArg, Kind, Op

DEFAULT_SURFACE = ("static", 0, "p")  # bodies under no Material node
# In a group's body: the surface of the Join's context, which the caller fills in (id -1).
INHERITED_SURFACE = ("static", -1, "q")
MAX_NESTING = 24  # nested box tests in one function: deeper, a subtree is evaluated plainly


def _literal(x: float) -> str:
    """A GLSL float literal that reads back as exactly this float32."""
    text = repr(float(np.float32(x)))
    return text if any(c in text for c in ".e") else text + ".0"


def _read(arg: GpuArg, source: str, literal: np.ndarray | None = None) -> str:
    """A GPU argument from its vec4 `source` (a block slot or a data row), or as a literal."""
    if literal is not None:
        v = literal
        return {
            "float": lambda: _literal(v[0]),
            "int": lambda: str(int(v[0])),
            "bool": lambda: "true" if v[0] != 0.0 else "false",
            "vec3": lambda: f"vec3({', '.join(_literal(x) for x in v[:3])})",
            "vec4": lambda: f"vec4({', '.join(_literal(x) for x in v)})",
        }[arg.glsl]()
    return {
        "float": f"{source}.x",
        "int": f"int({source}.x)",
        "bool": f"({source}.x != 0.0)",
        "vec3": f"{source}.xyz",
        "vec4": source,
    }[arg.glsl]


def _menu_literal(n: ir.Node, arg: GpuArg) -> np.ndarray | None:
    """A menu choice is topology (ir.menus): always a literal."""
    if any(p.items and p.name == arg.name for p in n.definition.params):
        return np.array([n.params[arg.name], 0.0, 0.0, 0.0], dtype=np.float32)
    return None


class _Emitter:
    """Straight-line SSA code for one function. A value is keyed by (node, point variable,
    material context): a shared subtree under the same point and material is computed once.

    With materials, each value also carries its surface: a leaf, either ("static", k, q), the
    k-th Material node (0: the default, -1: inherited from the caller) evaluated at point
    variable q, or ("dynamic", var), an SdfSurface variable (a group's instance, the nearest
    copy of a repetition); or ("mix", terms), where children with different surfaces meet:
    (leaf, weight, dominant) triples of GLSL expressions, the surface being the leaves'
    weighted sum plus the default material with the rest of the weight, and its index that of
    the dominant leaf. The Material nodes are evaluated once, at the end (materialize()).

    Why weights, not SdfSurface values mixed on the way: a surface carried through the box
    tests' branches and the Joins' picks is thirteen values the compiler merges at every
    branch, and every Material was an inlined call. The demo's viewport program compiled and
    first drew in 1.9-2.2 s so, 1.1-1.2 s now (llvmpipe, 80x45, Mesa's cache off).

    `args[id(node)]` is the node's GPU arguments as GLSL expressions, and `material_ids[k]`
    the k-th Material node's index as one: for the scene function literals and block slots,
    for a group's body reads of the instance's row. `material_rows[k]` is the index of the
    k-th Material's first value as GLSL, read at run time by `material_read` (SDF_PV for
    block slots, sdf_data for a row); `fallback` the index where no leaf dominates."""

    def __init__(
        self,
        with_material: bool,
        args: dict[int, list[str]],
        materials: list[ir.Node],
        material_ids: list[str],
        plan: joins.Plan | None = None,
        bound_slot: dict[int, int] | None = None,
        group_slot: dict[int, int] | None = None,
        material_rows: list[str] | None = None,
        material_read: str = "SDF_PV",
        fallback: int = 0,
    ):
        self.lines: list[str] = []
        self.material_rows = material_rows or []
        self.material_read = material_read
        self.fallback = fallback
        self.counter = 0
        self.with_material = with_material
        self.argument_text = args
        self.material_index = {id(m): i + 1 for i, m in enumerate(materials)}
        self.material_nodes = {i + 1: m for i, m in enumerate(materials)}
        self.material_ids = material_ids
        self.memo: dict[tuple, tuple[str, tuple]] = {}
        self.plan = plan
        # Subtrees that skip themselves far from their box (bounds.py), by id -> first slot.
        self.bound_slot = bound_slot or {}
        self.group_slot = group_slot or {}  # Group index -> its first header slot
        self.depth = 0  # nested box tests and copy loops around the current line

    def fresh(self, prefix: str) -> str:
        self.counter += 1
        return f"{prefix}{self.counter}"

    def emit(self, n: ir.Node, p: str, material: tuple) -> tuple[str, tuple]:
        """-> (distance variable, surface) of node n evaluated at point p."""
        return trampoline.run(self._visit, n, p, material)

    def _visit(self, n: ir.Node, p: str, material: tuple):
        key = (id(n), p, material if self.with_material else None)
        if key not in self.memo:
            if id(n) in self.bound_slot and self.depth < MAX_NESTING:
                self.memo[key] = yield from self._emit_bounded(n, p, material)
            else:
                self.memo[key] = yield from self._emit(n, n.definition, p, material)
        return self.memo[key]

    def _scoped(self, body):
        """Runs the generator `body` with its lines and memo entries kept apart: -> (its result,
        its lines). Values computed inside a branch or loop are scoped to it."""
        outer_lines, outer_memo = self.lines, dict(self.memo)
        self.lines = []
        self.depth += 1
        result = yield from body
        self.depth -= 1
        inner, self.lines, self.memo = self.lines, outer_lines, outer_memo
        return result, inner

    def _emit_bounded(self, n: ir.Node, p: str, material: tuple):
        """Far from the subtree's box its bound stands in for it; near, it is evaluated. Values
        computed inside the branch are scoped to it, as in a copy loop."""
        slot = self.bound_slot[id(n)]
        d, b = self.fresh("d"), self.fresh("b")
        lo, hi, scale = (f"SDF_P({slot + i})" for i in range(bounds.SLOTS))
        self.lines.append(f"float {b} = sdf_bound({p}, {lo}, {hi});")
        self.lines.append(f"float {d} = {b};")
        copied: list[str] = []

        def body():
            child, surface = yield from self._emit(n, n.definition, p, material)
            self.lines.append(f"{d} = {child};")
            if self.with_material and surface != material:
                # The branch's terms are copied out; where it is skipped they weigh 0 (its
                # weight in the combination above is 0 too: the bound exceeds the blends'
                # margins), so the default takes the rest.
                surface = ("mix", tuple(self._copy_out(t, p, copied) for t in self._terms(surface)))
            return surface

        surface, inner = yield from self._scoped(body())
        self.lines.extend(copied)
        self.lines.append(f"if (!sdf_far({b}, {hi}, {scale})) {{")
        self.lines.extend("    " + line for line in inner)
        self.lines.append("}")
        return d, surface

    def _copy_out(self, term: tuple, p: str, declared: list[str]) -> tuple:
        """A term computed inside a branch, as variables declared before it (in `declared`)
        and assigned in it: weight 0 where the branch is skipped."""
        leaf, weight, dominant = term
        w, o = self.fresh("w"), self.fresh("o")
        declared += [f"float {w} = 0.0;", f"bool {o} = false;"]
        self.lines += [f"{w} = {weight};", f"{o} = {dominant};"]
        if leaf[0] == "dynamic":
            s = self.fresh("s")
            declared.append(f"SdfSurface {s} = {self.materialize(DEFAULT_SURFACE)};")
            self.lines.append(f"{s} = {leaf[1]};")
            leaf = ("dynamic", s)
        elif leaf[2] != p:  # a point computed inside the branch
            q = self.fresh("p")
            declared.append(f"vec3 {q} = {p};")
            self.lines.append(f"{q} = {leaf[2]};")
            leaf = ("static", leaf[1], q)
        return leaf, w, o

    def args(self, node: ir.Node) -> str:
        return ", ".join(self.argument_text[id(node)])

    def _call(self, name: str, *first: str, node: ir.Node) -> str:
        extra = self.args(node)
        return f"{name}({', '.join(first + ((extra,) if extra else ()))})"

    # Surfaces as weighted leaves ------------------------------------------------------------
    def _value(self, glsl_type: str, expression: str) -> str:
        """`expression` as a variable, unless it is a literal or a variable already."""
        if expression.replace(".", "").replace("_", "").isalnum():
            return expression
        v = self.fresh("w" if glsl_type == "float" else "o")
        self.lines.append(f"{glsl_type} {v} = {expression};")
        return v

    @staticmethod
    def _terms(surface: tuple) -> tuple:
        """(leaf, weight, dominant) triples; the default and the inherited surface are the rest
        of the weight, so they are no leaf."""
        if surface[0] == "mix":
            return surface[1]
        if surface[0] == "static" and surface[1] <= 0:
            return ()
        return ((surface, "1.0", "true"),)

    def _scaled(self, terms: tuple, factor: str, dominant: str) -> list:
        out = []
        for leaf, w, o in terms:
            w = factor if w == "1.0" else f"{w} * {factor}"
            o = dominant if o == "true" else f"{o} && {dominant}"
            out.append((leaf, self._value("float", w), self._value("bool", o)))
        return out

    def _sum(self, *parts: list) -> tuple:
        """The terms of surfaces that share out the weight (and the dominance) between them,
        a leaf in several of them once."""
        merged: dict[tuple, tuple[str, str]] = {}
        for terms in parts:
            for leaf, w, o in terms:
                if leaf in merged:
                    w0, o0 = merged[leaf]
                    w, o = self._value("float", f"{w0} + {w}"), self._value("bool", f"{o0} || {o}")
                merged[leaf] = (w, o)
        return tuple((leaf, w, o) for leaf, (w, o) in merged.items())

    def _mix(self, a: tuple, b: tuple, weight: str) -> tuple:
        """Surface a blended with b at b's weight `weight`; the index is b's where its weight
        exceeds one half (evaluate._mix's rule)."""
        t = self._value("float", weight)
        high = self._value("bool", f"{t} > 0.5")
        u = self._value("float", f"1.0 - {t}")
        return (
            "mix",
            self._sum(
                self._scaled(self._terms(a), u, f"!{high}"), self._scaled(self._terms(b), t, high)
            ),
        )

    def _reads_values(self, k: int) -> bool:
        """Whether the k-th Material reads values at run time (else they are all literals)."""
        texts = self.argument_text[id(self.material_nodes[k])]
        return any("SDF_P(" in a or "sdf_group" in a for a in texts)  # (a group's rows)

    def _material_call(self, k: int, q: str) -> str:
        node = self.material_nodes[k]
        return self._call(node.glsl_name, "p", q, node=node)

    def materialize(self, surface: tuple, inherited: str | None = None) -> str:
        """An SdfSurface expression for the surface (its lines emitted first): the leaves'
        Materials summed by weight, those that read their values through one call in a loop
        where several meet. The rest of the weight is the default material's, or, with
        `inherited` (a group's body), the caller's: that variable gets it, and the leaves' sum
        is scaled to a whole."""
        terms = self._terms(surface)
        if not terms:
            k = surface[1] if surface[0] == "static" else self.fallback
            if inherited:
                self.lines.append(f"{inherited} = 1.0;")
            return f"SdfSurface(sdf_default_material(), {k})"
        if len(terms) == 1 and terms[0][1] == "1.0":
            if inherited:
                self.lines.append(f"{inherited} = 0.0;")
            leaf = terms[0][0]
            if leaf[0] == "dynamic":
                return leaf[1]
            _, k, q = leaf
            return f"SdfSurface({self._material_call(k, q)}, {self.material_ids[k - 1]})"
        m, index, total = self.fresh("m"), self.fresh("id"), self.fresh("w")
        self.lines.append(f"float {total} = {' + '.join(w for _, w, _ in terms)};")
        rest = "0.0" if inherited else f"max(1.0 - {total}, 0.0)"
        self.lines.append(f"SdfMaterial {m} = sdf_scaled_material(sdf_default_material(), {rest});")
        statics = [(leaf, w) for leaf, w, _ in terms if leaf[0] == "static"]
        # Materials whose values are all folded (a final render's) are calls of literals,
        # which the compiler folds (measured: S2's frame 5% slower through the loop); those
        # that read their values share one call in a loop.
        reads = {k: self._reads_values(k) for (_, k, _), _ in statics}
        # (a Blender material's graph is a function of its own: it joins no loop)
        read = [
            x for x in statics if reads[x[0][1]] and self.material_nodes[x[0][1]].surface is None
        ]
        direct = statics if len(read) <= 1 else [x for x in statics if x not in read]
        # Bodies that share a Blender material's structure share one call of its function in
        # a loop, their values read from their rows even where a final render could fold them:
        # a call each is a copy each of the graph's textures in the program (the textured demo
        # compiled in 14.5 s, 7 copies of a Voronoi and a Noise).
        shared: dict[str, list] = {}
        for x in direct:
            node = self.material_nodes[x[0][1]]
            if node.surface is not None and self.material_rows[x[0][1] - 1] != "-1":
                shared.setdefault(node.glsl_name, []).append(x)
        looped = [group for group in shared.values() if len(group) > 1]
        direct = [x for x in direct if not any(x in group for group in looped)]
        for (_, k, q), w in direct:
            add = f"{m} = sdf_add_material({m}, {self._material_call(k, q)}, {w});"
            node = self.material_nodes[k]
            plain = not reads[k] and node.surface is None and node.params.get("pattern") == 0
            # (a plain folded Material is constants: adding it costs less than a branch)
            self.lines.append(add if plain else f"if ({w} > 0.0) {{ {add} }}")
        if len(read) > 1:
            self._material_loop(m, read)
        for group in looped:
            self._material_loop(m, group)
        for leaf, w, _ in terms:
            if leaf[0] == "dynamic":
                self.lines.append(
                    f"if ({w} > 0.0) {{ {m} = sdf_add_material({m}, {leaf[1]}.material, {w}); }}"
                )
        if inherited:
            self.lines.append(f"{inherited} = max(1.0 - {total}, 0.0);")
            self.lines.append(f"{m} = sdf_scaled_material({m}, 1.0 / max({total}, 1e-30));")
        chosen = str(self.fallback)
        for leaf, _, o in reversed(terms):
            own = f"{leaf[1]}.id" if leaf[0] == "dynamic" else self.material_ids[leaf[1] - 1]
            chosen = f"({o} ? {own} : {chosen})"
        self.lines.append(f"int {index} = {chosen};")
        return f"SdfSurface({m}, {index})"

    def _material_loop(self, m: str, statics: list) -> None:
        """The static leaves' Materials through one call in a loop, which reads each one's
        values from its row at run time. Why select chains, not arrays indexed by the loop:
        on llvmpipe such arrays took the demo's compile and first draw from 1.2 to 8.4 s."""
        i, row, point, weight = (self.fresh(x) for x in ("i", "row", "q", "w"))
        nodes = [self.material_nodes[k] for (_, k, _), _ in statics]

        def pick(values: list[str]) -> str:
            if all(v == values[0] for v in values):
                return values[0]
            chosen = values[-1]
            for j in range(len(values) - 2, -1, -1):
                chosen = f"{i} == {j} ? {values[j]} : ({chosen})"
            return chosen

        args = []
        for j, arg in enumerate(nodes[0].arguments()):
            menu = [_menu_literal(node, arg) for node in nodes]
            if menu[0] is None:
                args.append(_read(arg, f"{self.material_read}({row} + {j})"))
            else:  # the leaves' own choices: literals
                args.append(pick([_read(arg, "", v) for v in menu]))
        call = f"{nodes[0].glsl_name}(p, {point}, {', '.join(args)})"
        self.lines += [
            f"for (int {i} = 0; {i} < {len(statics)}; {i}++) {{",
            f"    float {weight} = {pick([w for _, w in statics])};",
            f"    if ({weight} > 0.0) {{",
            f"        int {row} = {pick([self.material_rows[k - 1] for (_, k, _), _ in statics])};",
            f"        vec3 {point} = {pick([q for (_, _, q), _ in statics])};",
            f"        {m} = sdf_add_material({m}, {call}, {weight});",
            "    }",
            "}",
        ]

    def _emit(self, n: ir.Node, op: Op, p: str, material: tuple):
        d = self.fresh("d")
        if op.kind is Kind.PRIMITIVE:
            self.lines.append(f"float {d} = {self._call(op.glsl_name, p, node=n)};")
            return d, material
        if op.kind is Kind.DOMAIN:
            if op.copies > 1:
                child, surface = yield from self._emit_copies(n, op, p, material)
            else:
                q = self.fresh("p")
                self.lines.append(f"vec3 {q} = {self._call(op.glsl_name, p, node=n)};")
                child, surface = yield (n.inputs[0], q, material)
            if op.post_glsl_name:
                self.lines.append(f"float {d} = {self._call(op.post_glsl_name, child, node=n)};")
                return d, surface
            return child, surface
        if op.kind is Kind.MATERIAL:
            return (yield (n.inputs[0], p, ("static", self.material_index[id(n)], p)))
        # Kind.COMBINE
        if self.plan is not None and id(n) in self.plan.members:  # a Join, Instance on Points
            return (yield from self._emit_join(n, op, p, material))
        children = []
        for c in n.inputs:
            children.append((yield (c, p, material)))
        dists = [c[0] for c in children]
        point = (p,) if op.point_arg else ()
        self.lines.append(f"float {d} = {self._call(op.glsl_name, *dists, *point, node=n)};")
        if not self.with_material or len(children) == 1 or children[0][1] == children[1][1]:
            return d, children[0][1]
        weight = self._call(op.glsl_name + "Weight", *dists, node=n)
        return d, self._mix(children[0][1], children[1][1], weight)

    def _emit_join(self, n: ir.Node, op: Op, p: str, material: tuple):
        """The two nearest of the Join's members (ops/combine/join.py): inline inputs one by
        one, groups through their grid search (they return their own two nearest). With
        materials, which member (and instance) they are, and only theirs are evaluated."""
        members = self.plan.members[id(n)]
        smooth = n.params["mode"] == 1  # the Join's and Instance on Points' menu
        m = self.fresh("m")
        self.lines.append(f"vec2 {m} = vec2(1e30);")
        first, second = self.fresh("a"), self.fresh("b")
        if self.with_material:
            self.lines.append(f"ivec2 {first} = ivec2(-1);")
            self.lines.append(f"ivec2 {second} = ivec2(-1);")
        surfaces: dict[int, tuple] = {}
        for j, member in enumerate(members):
            if isinstance(member, joins.Group):
                w, g = self.fresh("w"), self.fresh("g")
                self.lines.append(f"ivec2 {w};")
                self.lines.append(f"vec2 {g} = sdf_group{member.index}({p}, {w});")
                pushes = [(f"{g}.x", f"ivec2({j}, {w}.x)")]
                if smooth:
                    pushes.append((f"{g}.y", f"ivec2({j}, {w}.y)"))
            else:
                dj, surfaces[j] = yield (member, p, material)
                pushes = [(dj, f"ivec2({j}, 0)")]
            for value, who in pushes:
                if self.with_material:
                    keep = f" else if ({value} < {m}.y) {{ {second} = {who}; }}" if smooth else ""
                    self.lines.append(
                        f"if ({value} < {m}.x) {{ {second} = {first}; {first} = {who}; }}{keep}"
                    )
                self.lines.append(f"{m} = opJoinPush({m}, {value});")
        d = self.fresh("d")
        self.lines.append(f"float {d} = {self._call(op.glsl_name, m, node=n)};")
        if not self.with_material:
            return d, material
        one = set(surfaces.values())
        if len(one) == 1 and len(surfaces) == len(members):
            return d, one.pop()  # every member has the same surface: nothing to choose
        # The picks (the nearest, and for a blend the second) and their shares of the weight.
        whos = [first, second] if smooth else [first]
        if smooth:
            t = self._value("float", self._call(op.glsl_name + "Weight", m, node=n))
            high = self._value("bool", f"{t} > 0.5")
            shares, dominant = [self._value("float", f"1.0 - {t}"), t], [f"!{high}", high]
        else:
            shares, dominant = ["1.0"], ["true"]

        def share_of(conditions: list[str]) -> tuple[str, str]:
            """The weight and dominance of what the picks meeting `conditions` chose."""
            pairs = list(zip(conditions, shares, dominant, strict=True))
            w = " + ".join(f"({c} ? {x} : 0.0)" for c, x, _ in pairs)
            o = " || ".join(f"({c} && {x})" if x != "true" else c for c, _, x in pairs)
            return self._value("float", w), self._value("bool", o)

        parts = []
        for j, surface in surfaces.items():  # inline members
            parts.append(
                self._scaled(self._terms(surface), *share_of([f"{w}.x == {j}" for w in whos]))
            )
        groups = [(j, g) for j, g in enumerate(members) if isinstance(g, joins.Group)]
        fallen = [f"{w}.x < 0" for w in whos]  # picks of nothing: the context's surface
        if groups:
            # Each pick of a group's instance: its surface, evaluated once in a loop over the
            # picks (its body is inlined once), the context's where the instance has none.
            q, who, g, own = self.fresh("q"), self.fresh("who"), self.fresh("s"), self.fresh("o")
            share, context, tint = self.fresh("w"), self.fresh("s"), self.fresh("c")
            default = self.materialize(DEFAULT_SURFACE)
            # (element by element: Metal takes no array constructors, glsl/prelude.glsl)
            self.lines.append(f"SdfSurface {g}[2];")
            self.lines.append(f"{g}[0] = {default};")
            self.lines.append(f"{g}[1] = {default};")
            self.lines.append(f"bool {own}[2];")
            self.lines.append(f"{own}[0] = false;")
            self.lines.append(f"{own}[1] = false;")
            body = [
                f"ivec2 {who} = {q} == 0 ? {first} : {second};",
                f"float {share} = 0.0;  // the context's share",
            ]
            tinted = any(joins.colored(member) for _, member in groups)
            if tinted:  # the points' colours tint the context's share too
                body.append(f"vec3 {tint} = vec3(1.0);")
            branch = "if"
            for j, member in groups:
                h = self.group_slot[member.index]  # values row: h0.w, stride: h3.x
                body.append(f"{branch} ({who}.x == {j} && {who}.y >= 0) {{")
                body.append(f"    int row = int(SDF_P({h}).w) + {who}.y * int(SDF_P({h + 3}).x);")
                body.append(
                    f"    {g}[{q}] = sdf_group{member.index}_surface(p, {p}, row, {share});"
                )
                body.append(f"    {own}[{q}] = true;")
                if joins.colored(member):
                    at = joins.template_layout(member)[1]
                    colour = f"sdf_group{member.index}_value(row + {at}).xyz"
                    body.append(f"    {tint} = {colour};")
                body.append("}")
                branch = "else if"
            # why after the picks' branches: the context's Material is then inlined once,
            # not once per group
            body.append(f"if ({share} > 0.0) {{")
            body.append(f"    SdfSurface {context} = {self.materialize(material)};")
            body.append(f"    {g}[{q}].material = sdf_add_material(sdf_scaled_material(")
            body.append(f"        {g}[{q}].material, 1.0 - {share}), {context}.material, {share});")
            body.append(f"    {g}[{q}].id = {g}[{q}].id < 0 ? {context}.id : {g}[{q}].id;")
            body.append("}")
            if tinted:
                body.append(f"{g}[{q}].material.base_color *= {tint};")
            self.lines.append(f"for (int {q} = 0; {q} < {len(whos)}; {q}++) {{")
            self.lines.extend("    " + line for line in body)
            self.lines.append("}")
            for i, pick in enumerate(whos):
                w = self._value("float", f"{own}[{i}] ? {shares[i]} : 0.0")
                o = self._value("bool", f"{own}[{i}] && {dominant[i]}")
                parts.append([(("dynamic", f"{g}[{i}]"), w, o)])
                in_group = " || ".join(f"{pick}.x == {j}" for j, _ in groups)
                fallen[i] += f" || (({in_group}) && !{own}[{i}])"  # no instance there
        if self._terms(material):
            parts.append(self._scaled(self._terms(material), *share_of(fallen)))
        return d, ("mix", self._sum(*parts))

    def _emit_copies(self, n: ir.Node, op: Op, p: str, material: tuple):
        """The union of `op.copies` evaluations of the child, in a loop over the copy index.
        Values computed inside the loop body are scoped to it, so the memo is restored after,
        and a surface that depends on the loop is copied out where the copy is nearer."""
        d, s, copy, q = self.fresh("d"), self.fresh("s"), self.fresh("copy"), self.fresh("p")

        def body():
            self.lines.append(f"vec3 {q} = {self._call(op.glsl_name, p, copy, node=n)};")
            child, surface = yield (n.inputs[0], q, material)
            inner = surface != material and self.with_material
            if inner:  # the nearest copy's surface, evaluated where it is nearer
                outer, self.lines = self.lines, []
                value = self.materialize(surface)
                lines, self.lines = self.lines, outer
                self.lines.append(f"if ({child} < {d}) {{")
                self.lines += [
                    "    " + line for line in lines + [f"{d} = {child};", f"{s} = {value};"]
                ]
                self.lines.append("}")
            else:
                self.lines.append(f"{d} = min({d}, {child});")
            return inner

        inner, lines = yield from self._scoped(body())
        self.lines.append(f"float {d} = 1e30;")
        if inner:
            self.lines.append(f"SdfSurface {s} = {self.materialize(material)};")
        count = str(op.copies)
        if op.copies_arg:  # the copies this node needs, at most op.copies
            names = [a.name for a in op.arguments()]
            count = f"min({self.argument_text[id(n)][names.index(op.copies_arg)]}, {op.copies})"
        self.lines.append(f"for (int {copy} = 0; {copy} < {count}; {copy}++) {{")
        self.lines.extend("    " + line for line in lines)
        self.lines.append("}")
        return d, (("dynamic", s) if inner else material)


def _function(
    signature: str,
    e: _Emitter,
    root: ir.Node,
    material: tuple,
    point: str = "p",
    inherited: str | None = None,
) -> str:
    d, surface = e.emit(root, point, material)
    value = e.materialize(surface, inherited) if e.with_material else d
    body = "\n".join("    " + line for line in e.lines)
    return f"{signature} {{\n{body}\n    return {value};\n}}\n"
