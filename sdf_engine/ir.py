"""The scene IR: an immutable tree (a DAG when subtrees are shared) of op applications.

Topology (which ops, how they are linked, and their menu choices) decides the generated GLSL;
values only fill the parameter block. `topology_key()` is what the shader cache is keyed by.
Pure Python.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import weakref
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from . import registry
from .registry import Kind

IR_VERSION = 1


@dataclass(frozen=True, eq=False)
class Node:
    """One op application. `params` hold user values (already coerced to the op's types).
    Errors name nodes through node_tree.to_ir.TreeError, so the IR carries no names at all."""

    op: str
    params: Mapping[str, Any] = field(default_factory=dict)
    inputs: tuple["Node", ...] = ()

    def __post_init__(self) -> None:
        definition = registry.get(self.op)
        if definition.kind is Kind.INPUT:
            raise ValueError(f"{definition.label} is a value input, not a shape")
        if definition.variadic:
            if not self.inputs:
                raise ValueError(f"{definition.label} has nothing linked into it")
        elif len(self.inputs) != len(definition.inputs):
            raise ValueError(
                f"{definition.label} takes {len(definition.inputs)} shape inputs, "
                f"got {len(self.inputs)}"
            )
        full = definition.defaults()
        full.update(self.params)
        unknown = set(full) - {p.name for p in definition.params}
        if unknown:
            raise ValueError(f"{definition.label} has no parameter {sorted(unknown)[0]!r}")
        object.__setattr__(
            self, "params", {p.name: p.coerce(full[p.name]) for p in definition.params}
        )
        object.__setattr__(self, "op", definition.id)  # resolves aliases to the current id
        # why kept: every pass asks each node for it, some thirty times a node (measured: a
        # quarter of packing 1,024 houses of 16 windows was these registry lookups)
        object.__setattr__(self, "_definition", definition)

    @property
    def definition(self) -> registry.Op:
        return self._definition

    # A Material with a Blender material calls that material's compiled graph with the graph's
    # values instead of its op's function with its own values; codegen, packing and the numpy
    # evaluator ask the node, not the op.
    @property
    def surface(self) -> Any:
        """The shader graph (shading.Graph) of a Material node's Blender material, or None."""
        name = self._definition.surface_param
        return self.params[name] if name is not None else None

    def arguments(self) -> tuple[registry.GpuArg, ...]:
        graph = self.surface
        if graph is None:
            return self._definition.arguments()
        return tuple(registry.GpuArg(name, glsl) for name, glsl in graph.arguments())

    def packed(self, ctx: registry.FrameContext | None = None) -> dict[str, Any]:
        graph = self.surface
        return graph.values() if graph is not None else self._definition.packed(self.params, ctx)

    @property
    def glsl_name(self) -> str:
        graph = self.surface
        return graph.glsl_name if graph is not None else self._definition.glsl_name


def value_key(n: Node) -> tuple | None:
    """The node's op and values, so that packing computes a value once for the many nodes
    that share it (a house's windows); None where a value is no plain number, vector or name
    (points, a mesh's grid: a cache must not keep megabytes alive by them)."""
    values = tuple(n.params.values())
    if all(_is_plain(v) for v in values):
        return (n.op, *values)
    return None


def _is_plain(v: Any) -> bool:
    if v is None:  # (a Material without a Blender material)
        return True
    if isinstance(v, tuple):
        return all(isinstance(x, int | float) for x in v)
    return isinstance(v, int | float | str)


def node(op_id: str, *inputs: Node, **params: Any) -> Node:
    """Shorthand for building trees in code: node("union", node("sphere"), node("box"))."""
    return Node(op_id, params, tuple(inputs))


# Walk orders by root, without the root (last in the order): a value that held its own key
# would keep it alive. Nodes are immutable, and the viewport packs the same tree every frame.
_ORDERS: weakref.WeakKeyDictionary[Node, tuple[Node, ...]] = weakref.WeakKeyDictionary()


def walk(root: Node) -> Iterator[Node]:
    """Each distinct node once, children before parents, in a stable order. Codegen, packing and
    the evaluator all use this order, so slot numbers agree between them."""
    below = _ORDERS.get(root)
    if below is None:
        below = _ORDERS[root] = tuple(_walk(root))[:-1]
    return itertools.chain(below, (root,))


def _walk(root: Node) -> Iterator[Node]:
    seen: set[int] = set()
    stack: list[tuple[Node, bool]] = [(root, False)]
    while stack:
        n, expanded = stack.pop()
        if id(n) in seen:
            continue
        if expanded:
            seen.add(id(n))
            yield n
            continue
        stack.append((n, True))
        for child in reversed(n.inputs):
            if id(child) not in seen:
                stack.append((child, False))


def topology(root: Node) -> list[tuple]:
    """The shape of the graph without values: (op id, child indices, menu choices) per node in
    walk order. A menu (a Param with items, as a Material's pattern) is structure, as a node
    type is: Blender's own shader editors recompile when one changes, and the program then
    keeps only the chosen branch (codegen.menu_constants)."""
    index = {id(n): i for i, n in enumerate(walk(root))}
    return [
        (n.op, tuple(index[id(c)] for c in n.inputs), menus(n), *_surface_key(n))
        for n in walk(root)
    ]


def _surface_key(n: Node) -> tuple[str, ...]:
    """A Blender material's graph is structure too (its nodes, menus and links: relinking in
    the Shader Editor compiles, a value edit does not). Nothing for every other node, so their
    keys stay as they were."""
    graph = n.surface
    return () if graph is None else (graph.key,)


def menus(n: Node) -> tuple[int, ...]:
    """The node's menu choices, in parameter order."""
    return tuple(int(n.params[p.name]) for p in n.definition.params if p.items)


def topology_key(root: Node) -> str:
    key = _KEYS.get(root)
    if key is None:
        key = _KEYS[root] = hashlib.sha1(json.dumps(topology(root)).encode()).hexdigest()[:16]
    return key


def lipschitz(root: Node) -> float:
    """Bound on the gradient of the whole field: per-op factors multiplied down the tree (a
    combinator is as steep as its steepest child). The tracer divides each step by it."""
    found = _LIPSCHITZ.get(root)
    if found is not None:
        return found
    bound: dict[int, float] = {}
    for n in walk(root):
        child = max((bound[id(c)] for c in n.inputs), default=1.0)
        bound[id(n)] = n.definition.lipschitz_of(n.params) * child
    _LIPSCHITZ[root] = bound[id(root)]
    return bound[id(root)]


# Both by root, as the walk orders: a frame asks them of one tree several times (conversion and
# the frame's step both take the bound, motion blur compares keys), each a pass over every
# node (measured: 10 ms and 15 ms on 1,024 bodies, 28 ms and 27 ms on 1,024 houses).
_KEYS: weakref.WeakKeyDictionary[Node, str] = weakref.WeakKeyDictionary()
_LIPSCHITZ: weakref.WeakKeyDictionary[Node, float] = weakref.WeakKeyDictionary()


def materials(root: Node) -> list[Node]:
    """The Material nodes, in walk order; material index i + 1 is the i-th (0 is the default)."""
    return [n for n in walk(root) if n.definition.kind is Kind.MATERIAL]


def to_dict(root: Node) -> dict[str, Any]:
    """A JSON-able form (for failure reports and fixtures): nodes in walk order, by index."""
    nodes = list(walk(root))
    index = {id(n): i for i, n in enumerate(nodes)}
    return {
        "ir_version": IR_VERSION,
        "root": index[id(root)],
        "nodes": [
            {"op": n.op, "params": _plain(n), "inputs": [index[id(c)] for c in n.inputs]}
            for n in nodes
        ],
    }


def _plain(n: Node) -> dict[str, Any]:
    """A node's params as JSON-able values (points as nested lists, Param.coerce reads them)."""
    out = dict(n.params)
    for p in n.definition.params:
        if p.type is registry.POINTS:
            points = out[p.name]
            colors = None if points.colors is None else points.colors.tolist()
            out[p.name] = {"matrices": points.matrices.tolist(), "colors": colors}
        elif p.type is registry.GRID:
            from .grids import to_dict

            out[p.name] = to_dict(out[p.name])
        elif p.type is registry.SURFACE and out[p.name] is not None:
            out[p.name] = out[p.name].to_dict()
    return out


def from_dict(data: Mapping[str, Any]) -> Node:
    built: list[Node] = []
    for entry in data["nodes"]:
        built.append(Node(entry["op"], entry["params"], tuple(built[i] for i in entry["inputs"])))
    return built[data["root"]]
