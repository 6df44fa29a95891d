"""Node tree -> scene IR. Every problem becomes a `TreeError` naming the node that caused it,
so the render report and the node itself can say what to fix. Input nodes, node groups,
reroutes and muted nodes are resolved here; the IR holds only shapes and plain values."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..sdf_engine import bounds, ir, registry, trampoline
from ..sdf_engine.registry import (
    BOOL,
    COLOR,
    FLOAT,
    GRID,
    INT,
    MATRIX,
    POINTS,
    SURFACE,
    VEC3,
    FrameContext,
    Kind,
    SceneContext,
)
from ..sdf_engine.shading.graph import DEFAULT_BOX
from . import images, shader_tree
from .ids import TREE_IDNAME
from .nodes import BOUNDS, ERRORS, NOTES, SDFNodeGroup, SDFNodeOutput

SHAPE = "SDFSocketShape"
GROUP_INPUT, GROUP_OUTPUT = "NodeGroupInput", "NodeGroupOutput"
MAX_GROUP_DEPTH = 64  # why: a deeper nesting is a recursion the id check missed, not a scene

# Blender socket idnames -> the value type they carry.
_SOCKET_TYPES = {
    "SDFSocketMatrix": MATRIX,
    "NodeSocketColor": COLOR,
    "NodeSocketBool": BOOL,
    "NodeSocketInt": INT,
}


class TreeError(Exception):
    def __init__(self, message: str, node=None):
        self.node_name = node.name if node is not None else None
        self.tree_name = node.id_data.name if node is not None else None
        where = f"node \"{node.name}\": " if node is not None else ""
        super().__init__(where + message)
        self.message = message


@dataclass
class Conversion:
    root: ir.Node
    warnings: list[str] = field(default_factory=list)


def convert(tree, scene: SceneContext | None = None) -> Conversion:
    """bpy SDFNodeTree -> Conversion(ir.Node root, warnings). Raises TreeError."""
    if tree is None:
        raise TreeError("no Spheretracer node tree is chosen (Render Properties > Scene Tree)")
    if tree.bl_idname != TREE_IDNAME:
        raise TreeError(f"\"{tree.name}\" is not a Spheretracer node tree")
    for key in [k for k in ERRORS if k[0] == tree.name]:
        del ERRORS[key]
    for key in [k for k in NOTES if k[0] == tree.name]:
        del NOTES[key]
    outputs = [n for n in tree.nodes if n.bl_idname == SDFNodeOutput.bl_idname and not n.mute]
    if not outputs:
        raise TreeError(f"node tree \"{tree.name}\" has no Scene Output node")
    if len(outputs) > 1:
        raise TreeError(
            f"node tree \"{tree.name}\" has {len(outputs)} Scene Output nodes; keep one"
        )
    images.begin()
    conversion = _converted(tree, outputs[0], "shape", scene)
    BOUNDS[tree.name] = ir.lipschitz(conversion.root)
    return conversion


def convert_node(tree, node, scene: SceneContext | None = None) -> Conversion:
    """The subtree whose output is `node` (a shape node of the top tree, say the active one:
    what a bake of one body takes). Raises TreeError."""
    if tree is None or tree.bl_idname != TREE_IDNAME:
        raise TreeError("no Spheretracer node tree is chosen (Render Properties > Scene Tree)")
    if node is None or not any(s.bl_idname == SHAPE for s in node.outputs):
        raise TreeError("choose a node with a Shape output (make it the active node)")
    return _converted(tree, node, None, scene)


def _converted(tree, node, identifier: str | None, scene: SceneContext | None) -> Conversion:
    """The shape linked into `node`'s input `identifier`, or with None the node's own."""
    warnings: list[str] = []
    try:
        root = _Converter(warnings, scene or SceneContext()).shape_at(
            _Frame(tree), node, identifier
        )
    except TreeError as error:
        if error.node_name is not None:
            ERRORS[(error.tree_name, error.node_name)] = error.message
        raise
    return Conversion(root, warnings)


@dataclass(frozen=True)
class _Frame:
    """Where a node is evaluated: the top tree, or inside a group node (and its parents)."""

    tree: object
    group_node: object = None
    parent: "_Frame | None" = None

    @property
    def depth(self) -> int:
        return 0 if self.parent is None else self.parent.depth + 1

    def trees(self):
        frame = self
        while frame is not None:
            yield frame.tree
            frame = frame.parent

    @property
    def key(self) -> tuple:
        frame, path = self, []
        while frame.parent is not None:
            path.append(frame.group_node.name)
            frame = frame.parent
        return tuple(path)


class _Links:
    """The links into each input socket, read once per tree and conversion. Why not
    `socket.links`: bpy's property scans all of the tree's links at every call, which made
    converting 1,024 bodies (4,098 nodes) take 16 to 22 s, 98% of a final render's CPU work."""

    def __init__(self):
        self._by_tree: dict[int, dict[int, tuple]] = {}

    def into(self, socket) -> tuple:
        """What `socket.links` gives for an input socket: its links, the highest
        multi_input_sort_id first."""
        tree = socket.id_data
        found = self._by_tree.get(tree.as_pointer())
        if found is None:
            found = self._by_tree[tree.as_pointer()] = _links_by_socket(tree)
        return found.get(socket.as_pointer(), ())


def _links_by_socket(tree) -> dict[int, tuple]:
    into: dict[int, list] = {}
    for link in tree.links:  # (an input socket is never a link's from_socket)
        into.setdefault(link.to_socket.as_pointer(), []).append(link)
    return {
        socket: tuple(sorted(found, key=lambda link: link.multi_input_sort_id, reverse=True))
        if len(found) > 1
        else tuple(found)
        for socket, found in into.items()
    }


def _linked_from(links: _Links, socket):
    """The node and socket feeding a socket, skipping reroutes; (None, None) if unlinked."""
    return _followed(links, links.into(socket)[0]) if socket.is_linked else (None, None)


def _all_linked_from(links: _Links, socket) -> list:
    """(node, socket) per link into a multi-input socket, in the order the editor shows."""
    into = sorted(links.into(socket), key=lambda link: getattr(link, "multi_input_sort_id", 0))
    return [found for found in (_followed(links, link) for link in into) if found[0] is not None]


def _followed(links: _Links, link):
    """The node and socket a link comes from, skipping reroutes; (None, None) if muted."""
    seen = set()
    while True:
        if link.is_muted or not link.is_valid:
            return None, None
        node = link.from_node
        if node.bl_idname != "NodeReroute":
            return node, link.from_socket
        if node.name in seen:  # found by fuzzing: reroutes linked in a circle
            raise TreeError("is part of a loop of links", node)
        seen.add(node.name)
        if not node.inputs[0].is_linked:
            return None, None
        link = links.into(node.inputs[0])[0]


def _value_type(socket) -> registry.ParamType:
    if socket.bl_idname in _SOCKET_TYPES:
        return _SOCKET_TYPES[socket.bl_idname]
    return VEC3 if socket.bl_idname.startswith("NodeSocketVector") else FLOAT


def _convert_value(value, source: registry.ParamType, target: registry.ParamType, node, name):
    """Blender's implicit conversions between value sockets: a number fills a vector, a vector
    averages into a number; matrices only go into matrices."""
    if (source is MATRIX) != (target is MATRIX):
        raise TreeError(f"input \"{name}\" cannot take a {source.name.lower()} link", node)
    if source.width == target.width or target in (INT, BOOL) and source.width == 1:
        return value
    if source.width == 1:
        return (float(value),) * target.width
    if target.width == 1:
        return float(np.mean(np.asarray(value, dtype=np.float64)[:3]))
    return tuple(value)[: target.width]


class _Converter:
    def __init__(self, warnings: list[str], scene: SceneContext):
        self.warnings = warnings
        self.scene = scene
        self.done: dict[tuple, ir.Node] = {}  # (frame, node name) -> IR: shared stays shared
        self.visiting: set[tuple] = set()
        self.input_values: dict[tuple, dict] = {}
        self.links = _Links()

    # Shapes ----------------------------------------------------------------------------------
    def shape_at(self, frame: _Frame, node, identifier: str | None) -> ir.Node:
        """The shape linked into an input socket (None: the node's own). Without recursion (a
        tree may be thousands of nodes deep): the walk runs on trampoline.run."""
        return trampoline.run(self._walk, frame, node, identifier, False)[0]

    def _walk(self, frame: _Frame, node, identifier: str | None, many: bool):
        if identifier is None:
            return [(yield from self._node(frame, node))]
        return (yield from self._shapes(frame, node, identifier, many))

    def _shapes(self, frame: _Frame, node, identifier: str, many: bool):
        """-> the shapes linked into a socket: one, or with `many` (a multi-input socket) one
        per link. A generator for trampoline.run: `yield` stands for a call of itself."""
        socket = node.inputs.get(identifier)
        if socket is None:
            raise TreeError(f"has no \"{identifier}\" input (a file from another version?)", node)
        links = self.links
        sources = _all_linked_from(links, socket) if many else [_linked_from(links, socket)]
        if not sources or sources[0][0] is None:
            raise TreeError(
                "has nothing linked into it"
                if many
                else f"input \"{socket.name}\" is not connected",
                node,
            )
        out: list[ir.Node] = []
        for source, from_socket in sources:
            if from_socket.bl_idname != SHAPE:
                raise TreeError(f"input \"{socket.name}\" needs a Shape, not a value", node)
            if source.bl_idname == GROUP_INPUT:
                if frame.group_node is None:
                    raise TreeError("a Group Input outside a group has nothing to pass", source)
                out += yield (frame.parent, frame.group_node, from_socket.identifier, False)
            elif source.bl_idname == SDFNodeGroup.bl_idname:
                inner, output = self._enter_group(frame, source)
                out += yield (inner, output, from_socket.identifier, False)
            else:
                out.append((yield from self._node(frame, source)))
        return out

    def _enter_group(self, frame: _Frame, group):
        tree = group.node_tree
        if tree is None:
            raise TreeError("has no node tree", group)
        if tree.bl_idname != TREE_IDNAME:
            raise TreeError(f"\"{tree.name}\" is not a Spheretracer node tree", group)
        if tree in frame.trees() or frame.depth >= MAX_GROUP_DEPTH:
            raise TreeError(f"uses \"{tree.name}\" inside itself (group recursion)", group)
        outputs = [n for n in tree.nodes if n.bl_idname == GROUP_OUTPUT and n.is_active_output]
        outputs = outputs or [n for n in tree.nodes if n.bl_idname == GROUP_OUTPUT]
        if not outputs:
            raise TreeError(f"group \"{tree.name}\" has no Group Output node", group)
        return _Frame(tree, group, frame), outputs[0]

    def _node(self, frame: _Frame, node):
        key = (frame.key, node.name)
        if key in self.done:
            return self.done[key]
        if key in self.visiting:
            raise TreeError("is part of a loop of links", node)
        op_id = getattr(node, "sdf_op", None)
        if op_id is None or not registry.exists(op_id):
            raise TreeError(f"is not a Spheretracer shape node ({node.bl_idname})", node)
        op = registry.get(op_id)
        if op.kind is Kind.INPUT:
            raise TreeError("gives values, not a Shape", node)
        if node.mute:
            if not op.inputs:
                raise TreeError("is muted and has no shape input to pass through", node)
            return (yield (frame, node, op.inputs[0], op.variadic))[0]
        self.visiting.add(key)
        inputs: list[ir.Node] = []
        for name in op.inputs:
            inputs += yield (frame, node, name, op.variadic)
        params = {p.name: self.param(frame, node, p) for p in op.params}
        if op.surface_param is not None and params[op.surface_param] is not None:
            params[op.surface_param] = self.surface(node, params[op.surface_param], inputs)
        self.visiting.discard(key)
        try:
            result = ir.Node(op.id, params, tuple(inputs))
        except ValueError as error:
            raise TreeError(str(error), node) from None
        self.done[key] = result
        return result

    # Values ----------------------------------------------------------------------------------
    def param(self, frame: _Frame, node, param: registry.Param):
        if param.items:  # a menu on the node
            return [item[0] for item in param.items].index(getattr(node, param.name))
        if param.type is POINTS:
            return self.points(node, param)
        if param.type is GRID:
            return self.grid(frame, node, param)
        if param.type is SURFACE:  # the Blender material, read once the inputs are (surface())
            return getattr(node, param.name, None)
        socket = node.inputs.get(param.name)
        if socket is None:  # a node from a newer or damaged file: keep rendering with defaults
            self.warnings.append(
                f"node \"{node.name}\" has no {param.ui_label} input; using its default"
            )
            return param.coerce(param.default)
        raw, source_type = self.socket_value(frame, node, socket, param.type)
        raw = _convert_value(raw, source_type, param.type, node, socket.name)
        try:
            value = param.coerce(raw)
        except (TypeError, ValueError) as error:
            raise TreeError(str(error), node) from None
        if _was_clamped(param, raw, value):
            limits = f"{param.min:g} to {param.max:g}"
            self.warnings.append(f"node \"{node.name}\": {param.ui_label} was clamped to {limits}")
        return value

    def surface(self, node, material, inputs: list[ir.Node]):
        """A Blender material's graph, Generated coordinates over the body's box (the
        Material node's subtree in its own space, as a mesh's are over its own box)."""
        box = DEFAULT_BOX
        if len(inputs) == 1:
            b = bounds.all_bounds(inputs[0], FrameContext())[id(inputs[0])]
            if b.finite:
                box = (b.lo, b.hi)
        notes: list[str] = []
        try:
            graph = shader_tree.read(material, notes.append, box)
        except (TypeError, ValueError) as error:
            raise TreeError(f"material \"{material.name}\": {error}", node) from None
        if box is DEFAULT_BOX and graph.uses_generated:
            notes.append(
                f"material \"{material.name}\": the body has no finite bounding box, so its "
                "Generated coordinates span -1 to 1"
            )
        self.warnings += [f"node \"{node.name}\": {note}" for note in notes]
        if notes:
            NOTES[(node.id_data.name, node.name)] = notes
        return graph

    def points(self, node, param: registry.Param):
        """The points of the object chosen on the node, read from the evaluated scene."""
        obj = getattr(node, param.name)
        if obj is None:
            raise TreeError(f"choose the {param.ui_label.lower()} whose points it uses", node)
        if self.scene.object_points is None:
            raise TreeError("points can only be read while rendering a scene", node)
        try:
            points, notes = self.scene.object_points(obj)
        except (TypeError, ValueError) as error:
            raise TreeError(str(error), node) from None
        for note in notes:
            self.warnings.append(f"node \"{node.name}\": {note}")
        if len(points) == 0:
            self.warnings.append(f"node \"{node.name}\": \"{obj.name}\" has no points")
        return points

    def grid(self, frame: _Frame, node, param: registry.Param):
        """The distance grid of the mesh object chosen on the node, at the node's Resolution,
        placed by the object's world matrix (both from the evaluated scene)."""
        obj = getattr(node, param.name)
        if obj is None:
            raise TreeError(f"choose the {param.ui_label.lower()} whose mesh it uses", node)
        if obj.type != 'MESH':
            raise TreeError(f"\"{obj.name}\" is a {obj.type.lower()}, not a mesh", node)
        if self.scene.object_grid is None:
            raise TreeError("meshes can only be read while rendering a scene", node)
        op = registry.get(node.sdf_op)
        resolution = self.param(frame, node, op.param("resolution"))
        try:
            placed = self.scene.object_grid(obj, resolution)
        except (TypeError, ValueError) as error:
            raise TreeError(f"\"{obj.name}\": {error}", node) from None
        if not placed.grid.closed:
            self.warnings.append(
                f"node \"{node.name}\": \"{obj.name}\" is not closed, so its inside is a "
                "guess (close it, or add a Solidify or Remesh modifier)"
            )
        return placed

    def socket_value(self, frame: _Frame, node, socket, wanted: registry.ParamType):
        """-> (value, its type) of an input socket: its own value, or what is linked into it."""
        source, from_socket = _linked_from(self.links, socket)
        if source is None:
            if wanted is MATRIX or not hasattr(socket, "default_value"):
                return registry.IDENTITY, MATRIX
            raw = socket.default_value
            return (tuple(raw) if hasattr(raw, "__len__") else raw), _value_type(socket)
        if from_socket.bl_idname == SHAPE:
            raise TreeError(f"input \"{socket.name}\" needs a value, not a Shape", node)
        if source.bl_idname == GROUP_INPUT:
            if frame.group_node is None:
                raise TreeError("a Group Input outside a group has nothing to pass", source)
            outer = frame.group_node
            outer_socket = next(
                (s for s in outer.inputs if s.identifier == from_socket.identifier), None
            )
            if outer_socket is None:  # the node's sockets lag the interface: use its default
                item = _interface_item(frame.tree, from_socket.identifier)
                return (
                    tuple(item.default_value)
                    if hasattr(item.default_value, "__len__")
                    else item.default_value
                ), _value_type(from_socket)
            return self.socket_value(frame.parent, outer, outer_socket, wanted)
        if source.bl_idname == SDFNodeGroup.bl_idname:
            inner, output = self._enter_group(frame, source)
            return self.socket_value(inner, output, output.inputs[from_socket.identifier], wanted)
        op_id = getattr(source, "sdf_op", None)
        if op_id is None or registry.get(op_id).kind is not Kind.INPUT:
            raise TreeError(
                f"input \"{socket.name}\" is linked from \"{source.name}\", which "
                "gives no value",
                node,
            )
        values = self.input_node(frame, source)
        types = dict(registry.get(op_id).outputs)
        return values[from_socket.identifier], types[from_socket.identifier]

    def input_node(self, frame: _Frame, node) -> dict:
        key = (frame.key, node.name)
        if key not in self.input_values:
            op = registry.get(node.sdf_op)
            params = {p.name: getattr(node, p.name) for p in op.params}
            try:
                self.input_values[key] = op.fn(params, self.scene)
            except (TypeError, ValueError) as error:
                raise TreeError(str(error), node) from None
        return self.input_values[key]


def _was_clamped(param: registry.Param, raw, value) -> bool:
    """Whether coercion moved the value into range (an iteration count over its safety cap, a
    negative size), as opposed to a plain float32/int conversion."""
    if param.type not in (FLOAT, INT, VEC3, COLOR):
        return False
    # why a plain-number path first: numpy on one value cost 30 us a socket, half of converting
    # 256 bodies (128 -> 70 ms); a value in range was never clamped (numpy agrees: the bounds
    # are floats, so rounding to float64 keeps an in-range value in range)
    values = raw if isinstance(raw, tuple) else (raw,)
    if all(isinstance(v, int | float) for v in values) and not any(
        v < param.min or v > param.max for v in values[: param.type.width]
    ):
        return False
    given = np.atleast_1d(np.asarray(raw, dtype=np.float64))[: param.type.width]
    kept = np.atleast_1d(np.asarray(value, dtype=np.float64))
    return bool(np.any((given < param.min) | (given > param.max)) and not np.allclose(given, kept))


def _interface_item(tree, identifier: str):
    for item in tree.interface.items_tree:
        if item.item_type == 'SOCKET' and item.identifier == identifier:
            return item
    raise KeyError(identifier)
