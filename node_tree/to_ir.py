"""Node tree -> scene IR. Every problem becomes a `TreeError` naming the node that caused it,
so the render report and the node itself can say what to fix."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..sdf_engine import ir, registry
from .nodes import ERRORS, SDFNodeOutput
from .tree import TREE_IDNAME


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


def _linked_from(socket):
    """The node feeding a socket, skipping reroutes and muted links; None if unlinked."""
    while socket.is_linked:
        link = socket.links[0]
        if link.is_muted or not link.is_valid:
            return None, None
        node = link.from_node
        if node.bl_idname == "NodeReroute":
            socket = node.inputs[0]
            continue
        return node, link.from_socket
    return None, None


def convert(tree) -> Conversion:
    """bpy SDFNodeTree -> Conversion(ir.Node root, warnings). Raises TreeError."""
    if tree is None:
        raise TreeError("no Spheretracer node tree is chosen (Render Properties > Scene Tree)")
    if tree.bl_idname != TREE_IDNAME:
        raise TreeError(f"\"{tree.name}\" is not a Spheretracer node tree")
    for key in [k for k in ERRORS if k[0] == tree.name]:
        del ERRORS[key]
    outputs = [n for n in tree.nodes if n.bl_idname == SDFNodeOutput.bl_idname and not n.mute]
    if not outputs:
        raise TreeError(f"node tree \"{tree.name}\" has no Scene Output node")
    if len(outputs) > 1:
        raise TreeError(
            f"node tree \"{tree.name}\" has {len(outputs)} Scene Output nodes; keep one"
        )
    conversion = Conversion(root=None)  # type: ignore[arg-type]
    try:
        conversion.root = _Converter(conversion.warnings).shape_input(outputs[0], "shape")
    except TreeError as error:
        if error.node_name is not None:
            ERRORS[(error.tree_name, error.node_name)] = error.message
        raise
    return conversion


class _Converter:
    def __init__(self, warnings: list[str]):
        self.warnings = warnings
        self.done: dict[str, ir.Node] = {}  # node name -> IR node: shared subtrees stay shared
        self.visiting: set[str] = set()

    def shape_input(self, node, identifier: str) -> ir.Node:
        socket = node.inputs[identifier]
        source, from_socket = _linked_from(socket)
        if source is None:
            raise TreeError(f"input \"{socket.name}\" is not connected", node)
        if from_socket.bl_idname != "SDFSocketShape":
            raise TreeError(f"input \"{socket.name}\" needs a Shape, not a value", node)
        return self.node(source)

    def node(self, node) -> ir.Node:
        if node.name in self.done:
            return self.done[node.name]
        if node.name in self.visiting:
            raise TreeError("is part of a loop of links", node)
        op_id = getattr(node, "sdf_op", None)
        if op_id is None or not registry.exists(op_id):
            raise TreeError(f"is not a Spheretracer shape node ({node.bl_idname})", node)
        op = registry.get(op_id)
        if node.mute:
            if not op.inputs:
                raise TreeError("is muted and has no shape input to pass through", node)
            return self.shape_input(node, op.inputs[0])
        self.visiting.add(node.name)
        inputs = tuple(self.shape_input(node, name) for name in op.inputs)
        params = {p.name: self.value(node, p) for p in op.params}
        self.visiting.discard(node.name)
        try:
            result = ir.Node(op.id, params, inputs)
        except ValueError as error:
            raise TreeError(str(error), node) from None
        self.done[node.name] = result
        return result

    def value(self, node, param: registry.Param):
        socket = node.inputs[param.name]
        if socket.is_linked:
            raise TreeError(
                f"input \"{socket.name}\" is linked; value links are not supported yet", node
            )
        raw = socket.default_value
        raw = tuple(raw) if hasattr(raw, "__len__") else raw
        try:
            value = param.coerce(raw)
        except (TypeError, ValueError) as error:
            raise TreeError(str(error), node) from None
        if value != (raw[:3] if isinstance(raw, tuple) else raw) and param.type is not registry.INT:
            self.warnings.append(f"node \"{node.name}\": {param.ui_label} was clamped to its range")
        return value
