"""A Blender material's node tree as the engine compiles it: a `Graph` of shader nodes in
dependency order, its last node the closure at the Material Output's Surface. Its structure
(node types, menus, links) is part of the shader's key; its values (every unlinked input) fill
the parameter block, so editing a value in the Shader Editor compiles nothing. One GLSL
function of the material pass (`glsl()`) and its numpy twin (`evaluate()`). Pure Python + numpy.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import types
from .types import CLOSURE, COLOR, FLOAT, GENERATED, GLSL_TYPE, NORMAL, UV, VECTOR

# Colour to a number as Cycles converts it (linear Rec.709 luminance, Blender's default
# colour management).
LUMINANCE = (0.2126, 0.7152, 0.0722)
DEFAULT_BOX = ((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0))


@dataclass(frozen=True)
class Link:
    node: int  # an earlier node of the graph
    output: int = 0  # its output, by index


@dataclass(frozen=True, eq=False)
class GNode:
    type: str
    menus: tuple[int, ...] = ()
    # Per input: its own value (a number, or three), used where the input is not linked.
    values: tuple[Any, ...] = ()
    links: tuple[Link | None, ...] = ()

    @property
    def definition(self) -> types.NodeType:
        return types.get(self.type)

    @property
    def inputs(self) -> tuple[types.In, ...]:
        return self.definition.inputs_for(self.menus)


@dataclass(frozen=True, eq=False)
class Graph:
    nodes: tuple[GNode, ...]
    # The body's box in the Material node's space: Generated coordinates map it to [0, 1]^3.
    generated: tuple[tuple[float, ...], tuple[float, ...]] = DEFAULT_BOX
    name: str = field(default="", compare=False)  # the Blender material's, for messages

    def __post_init__(self) -> None:
        if not self.nodes:
            raise ValueError("a shader graph needs at least its surface node")
        nodes = []
        for i, n in enumerate(self.nodes):
            t = n.definition
            if len(n.menus) != len(t.menus):
                raise ValueError(f"{t.label} takes {len(t.menus)} menu values, got {len(n.menus)}")
            inputs = t.inputs_for(n.menus)
            links = tuple(n.links) + (None,) * (len(inputs) - len(n.links))
            padded = tuple(n.values) + tuple(i.default for i in inputs[len(n.values) :])
            values = [_value(v, inp) for v, inp in zip(padded, inputs, strict=False)]
            for inp, link in zip(inputs, links, strict=False):
                if link is None:
                    if inp.type == CLOSURE:
                        raise ValueError(f"{t.label}'s input {inp.identifier} needs a shader")
                    continue
                known = 0 <= link.node < len(self.nodes) and link.node != i
                if not known or link.output >= len(self.nodes[link.node].definition.outputs):
                    raise ValueError(f"{t.label}: a link from no other node's output")
                source = self.nodes[link.node].definition.outputs[link.output].type
                if (source == CLOSURE) != (inp.type == CLOSURE):
                    raise ValueError(f"{t.label}'s input {inp.identifier} cannot take a {source}")
            nodes.append(GNode(n.type, tuple(int(m) for m in n.menus), tuple(values), links))
        if not nodes[-1].definition.closure:
            raise ValueError("a shader graph ends with a shader (a BSDF or Emission)")
        object.__setattr__(self, "nodes", _canonical(nodes))
        box = tuple(tuple(float(x) for x in corner) for corner in self.generated)
        object.__setattr__(self, "generated", box)

    # Structure ------------------------------------------------------------------------------
    @property
    def key(self) -> str:
        found = self.__dict__.get("_key")
        if found is None:
            structure = [
                (n.type, n.menus, [None if k is None else (k.node, k.output) for k in n.links])
                for n in self.nodes
            ]
            found = hashlib.sha1(json.dumps(structure).encode()).hexdigest()[:12]
            object.__setattr__(self, "_key", found)
        return found

    @property
    def glsl_name(self) -> str:
        return f"sdfSurface_{self.key}"

    @property
    def uses_generated(self) -> bool:
        return any(
            n.definition.context
            or any(
                i.implicit in (GENERATED, UV) and k is None
                for i, k in zip(n.inputs, n.links, strict=False)
            )
            for n in self.nodes
        )

    @property
    def uses_shading(self) -> bool:
        """Whether the graph reads where it is shaded (the normal, the incoming direction)."""
        return any(
            n.definition.reads_shading(n.menus)
            or any(
                i.implicit == NORMAL and k is None for i, k in zip(n.inputs, n.links, strict=False)
            )
            for n in self.nodes
        )

    def _value_inputs(self):
        """(node index, input index, In) of each input that reads its own value."""
        for i, n in enumerate(self.nodes):
            for j, (inp, link) in enumerate(zip(n.inputs, n.links, strict=False)):
                if link is None and inp.implicit is None:
                    yield i, j, inp

    def arguments(self) -> tuple[tuple[str, str], ...]:
        """(name, GLSL type) of each value the function takes after the points, in order (the
        IR makes them the node's GPU arguments: ir.Node.arguments)."""
        found = self.__dict__.get("_arguments")
        if found is None:
            args = [(f"s{i}_{j}", GLSL_TYPE[inp.type]) for i, j, inp in self._value_inputs()]
            if self.uses_generated:
                args += [("generated_lo", "vec3"), ("generated_hi", "vec3")]
            found = tuple(args)
            object.__setattr__(self, "_arguments", found)
        return found

    def values(self) -> dict[str, Any]:
        out = {f"s{i}_{j}": self.nodes[i].values[j] for i, j, _ in self._value_inputs()}
        if self.uses_generated:
            out["generated_lo"], out["generated_hi"] = self.generated
        return out

    def node_sources(self) -> dict[str, str]:
        """The GLSL the graph's function calls, by name, in the order a program needs it: the
        libraries, then the nodes' functions (a Color Ramp's one per stop count)."""
        out = types.library_sources(
            lib for n in self.nodes for lib in n.definition.libraries_for(n.menus)
        )
        for n in self.nodes:
            out[n.definition.name_for(n.menus)] = n.definition.source_for(n.menus)
        return out

    # GLSL -----------------------------------------------------------------------------------
    def glsl(self) -> str:
        """`SdfMaterial sdfSurface_<key>(vec3 p, vec3 q, values...)`: the material pass calls
        it as it calls a Material node's opMaterial (p world, q the node's own point)."""
        params = "".join(f", {glsl} {name}" for name, glsl in self.arguments())
        lines = [f"SdfMaterial {self.glsl_name}(vec3 p, vec3 q{params}) {{"]
        if self.uses_generated:
            lines.append(
                "    vec3 generated = (q - generated_lo)"
                " / max(generated_hi - generated_lo, vec3(1e-20));"
            )
        for i, n in enumerate(self.nodes):
            t = n.definition
            outs = [f"v{i}_{k}" for k in range(len(t.outputs))]
            lines += [f"    {GLSL_TYPE[o.type]} {v};" for o, v in zip(t.outputs, outs, strict=True)]
            call = [] if t.per_menus else [str(m) for m in n.menus]
            call += ["p", "q", "generated"] if t.context else []
            for j, (inp, link) in enumerate(zip(n.inputs, n.links, strict=False)):
                if link is not None:
                    source = self.nodes[link.node].definition.outputs[link.output].type
                    call.append(_glsl_convert(f"v{link.node}_{link.output}", source, inp.type))
                else:
                    implicit = {
                        GENERATED: "generated",
                        UV: "vec3(generated.xy, 0.0)",
                        NORMAL: "sdf_shading_normal",
                    }
                    call.append(implicit.get(inp.implicit, f"s{i}_{j}"))
            lines.append(f"    {t.name_for(n.menus)}({', '.join(call + outs)});")
        lines += [f"    return v{len(self.nodes) - 1}_0;", "}"]
        return "\n".join(lines)

    # numpy ----------------------------------------------------------------------------------
    def evaluate(
        self,
        p: np.ndarray,
        q: np.ndarray,
        *args: Any,
        shading: tuple | None = None,
        camera: tuple | None = None,
    ) -> dict[str, np.ndarray]:
        """The twin of glsl(): (N, 3) points, the values in arguments() order -> the material's
        fields, as the Material op's numpy twin returns them. `shading`: (normal, incoming,
        backfacing) per point, where the graph uses_shading; `camera`: FrameContext.camera,
        for the nodes that read it."""
        count = len(p)
        if shading is None:  # (seen along +Z, as Cycles bakes a plane)
            up = np.broadcast_to(np.array([0.0, 0.0, 1.0]), (count, 3))
            shading = (up, up, np.zeros(count))
        named = dict(zip((name for name, _ in self.arguments()), args, strict=False))
        generated = None
        if self.uses_generated:
            lo, hi = (
                np.asarray(named[k], dtype=np.float64) for k in ("generated_lo", "generated_hi")
            )
            generated = (q - lo) / np.maximum(hi - lo, 1e-20)
        results: list[tuple] = []
        for i, n in enumerate(self.nodes):
            t = n.definition
            call: list[Any] = list(n.menus) + ([p, q, generated] if t.context else [])
            call += list(shading) if t.shading else []
            call += [camera] if t.camera else []
            for j, (inp, link) in enumerate(zip(n.inputs, n.links, strict=False)):
                if link is not None:
                    source = self.nodes[link.node].definition.outputs[link.output].type
                    value = _np_convert(results[link.node][link.output], source, inp.type)
                elif inp.implicit == GENERATED:
                    value = generated
                elif inp.implicit == UV:
                    value = generated * np.array([1.0, 1.0, 0.0])
                elif inp.implicit == NORMAL:
                    value = shading[0]
                else:
                    value = named[f"s{i}_{j}"]
                call.append(_broadcast(value, inp.type, count))
            out = t.fn(*call)
            results.append(out if isinstance(out, tuple) else (out,))
        return results[-1][0]

    # Files ----------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "generated": [list(c) for c in self.generated],
            "nodes": [
                {
                    "type": n.type,
                    "menus": list(n.menus),
                    "values": [list(v) if isinstance(v, tuple) else v for v in n.values],
                    "links": [None if k is None else [k.node, k.output] for k in n.links],
                }
                for n in self.nodes
            ],
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Graph:
        nodes = tuple(
            GNode(
                d["type"],
                tuple(d["menus"]),
                tuple(tuple(v) if isinstance(v, list) else v for v in d["values"]),
                tuple(None if k is None else Link(*k) for k in d["links"]),
            )
            for d in data["nodes"]
        )
        return cls(nodes, tuple(tuple(c) for c in data["generated"]), data.get("name", ""))


def _canonical(nodes: list[GNode]) -> tuple[GNode, ...]:
    """The nodes that feed the surface, each after its inputs in the order of the inputs (as
    the Shader Editor's tree is read): so a graph's key is the same however it was listed,
    and a node that feeds nothing costs nothing."""
    order: list[int] = []
    seen: set[int] = set()
    done: set[int] = set()
    stack = [(len(nodes) - 1, False)]
    while stack:
        i, expanded = stack.pop()
        if expanded:
            order.append(i)
            done.add(i)
            continue
        if i in seen:
            continue
        seen.add(i)
        stack.append((i, True))
        for link in reversed(nodes[i].links):
            if link is None:
                continue
            if link.node in seen and link.node not in done:  # (seen, not done: on the path)
                raise ValueError("the shader graph has a loop of links")
            if link.node not in seen:
                stack.append((link.node, False))
    new = {old: j for j, old in enumerate(order)}
    return tuple(
        GNode(
            nodes[i].type,
            nodes[i].menus,
            nodes[i].values,
            tuple(None if k is None else Link(new[k.node], k.output) for k in nodes[i].links),
        )
        for i in order
    )


def _value(v: Any, inp: types.In) -> Any:
    """An input's own value as the block holds it: a finite number, or three."""
    if inp.type == CLOSURE:
        return 0.0
    values = np.asarray(inp.default if v is None else v, dtype=np.float64).ravel()
    if not np.all(np.isfinite(values)):
        raise ValueError(f"input {inp.identifier} is {v}, not a finite value")
    if inp.type == FLOAT:
        return (
            float(values[0]) if values.size == 1 else float(_np_convert(values[:3], COLOR, FLOAT))
        )
    if values.size == 1:
        return (float(values[0]),) * 3
    return tuple(float(x) for x in values[:3])


def _glsl_convert(expression: str, source: str, target: str) -> str:
    """Blender's implicit conversion between socket types."""
    if source == target or {source, target} <= {VECTOR, COLOR}:
        return expression
    if target == FLOAT:
        if source == COLOR:
            return f"dot({expression}, vec3({', '.join(map(str, LUMINANCE))}))"
        return f"(({expression}).x + ({expression}).y + ({expression}).z) / 3.0"
    return f"vec3({expression})"


def _np_convert(value: np.ndarray, source: str, target: str) -> np.ndarray:
    if source == target or {source, target} <= {VECTOR, COLOR}:
        return value  # (a closure: the material's fields)
    value = np.asarray(value, dtype=np.float64)
    if target == FLOAT:
        if source == COLOR:
            return value @ np.asarray(LUMINANCE)
        return value.sum(axis=-1) / 3.0
    return np.repeat(value[..., None], 3, axis=-1)


def _broadcast(value: Any, kind: str, count: int) -> Any:
    if kind == CLOSURE:
        return value
    value = np.asarray(value, dtype=np.float64)
    shape = (count,) if kind == FLOAT else (count, 3)
    return np.broadcast_to(value, shape).copy()
