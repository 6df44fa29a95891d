"""A Blender material's node tree -> the engine's shader graph (sdf_engine/shading). The Shader
Editor's reroutes, muted nodes, muted links and node groups are resolved here; a node the
engine does not compile yet, an output it cannot give and an input it does not model are each
named in a warning, and what is used instead (the input's own value) is said: never a silent
black. Errors (a group inside itself) raise ValueError."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import bpy
import numpy as np

from ..sdf_engine import shading
from ..sdf_engine.shading import GNode, Graph, Link
from ..sdf_engine.shading.types import CLOSURE, FLOAT, NodeType
from . import curves, images

OUTPUT = "ShaderNodeOutputMaterial"
REROUTE, GROUP = "NodeReroute", "ShaderNodeGroup"
GROUP_INPUT, GROUP_OUTPUT = "NodeGroupInput", "NodeGroupOutput"
MAX_DEPTH = 32  # nested groups; deeper is a recursion the check missed


def read(material, warn: Callable[[str], None], box=shading.graph.DEFAULT_BOX) -> Graph:
    """The graph of `material`'s surface, Generated coordinates over `box` (the body's)."""
    return _Reader(material, warn).graph(box)


@dataclass(frozen=True)
class _Frame:
    """Where a node sits: the material's tree, or a group's inside the group node of a frame."""

    tree: object
    group_node: object = None
    parent: _Frame | None = None

    def key(self) -> tuple:
        out, f = [], self
        while f is not None:
            out.append(f.group_node.name if f.group_node is not None else "")
            f = f.parent
        return tuple(out)

    def depth(self) -> int:
        return len(self.key()) - 1


class _Reader:
    def __init__(self, material, warn: Callable[[str], None]):
        self.material = material
        self.warn = lambda text: warn(f"material \"{material.name}\": {text}")
        self.nodes: list[GNode] = []
        self.done: dict[tuple, int] = {}

    def graph(self, box) -> Graph:
        surface = self._surface()
        if surface is None:
            self.nodes.append(_viewport_colour(self.material))
        return Graph(tuple(self.nodes), box, self.material.name)

    def _surface(self) -> int | None:
        """The index of the closure at the Material Output's Surface; None: viewport colour."""
        tree = self.material.node_tree
        if tree is None or (bpy.app.version < (5, 0) and not self.material.use_nodes):
            self.warn("uses no nodes: its viewport colour is used (Viewport Display)")
            return None
        outputs = [n for n in tree.nodes if n.bl_idname == OUTPUT and n.target in ('ALL', 'CYCLES')]
        active = [n for n in outputs if n.is_active_output]
        if not outputs:
            self.warn("has no Material Output node: its viewport colour is used")
            return None
        output = (active or outputs)[0]
        frame = _Frame(tree)
        found = self._source(frame, output.inputs["Surface"])
        if found is None or found[0] == "value":
            self.warn("has nothing linked to its Surface: it renders black, as in Cycles")
            return self._black()
        return self._link(found, CLOSURE, "Surface", output)

    # Links ----------------------------------------------------------------------------------
    def _source(self, frame: _Frame, socket):
        """(frame, node, output socket) that feeds `socket`, through reroutes, muted nodes and
        groups; None where nothing does (a muted link, a muted node that passes nothing)."""
        for _ in range(10_000):  # why bounded: a loop of reroutes must not hang the render
            links = [k for k in socket.links if not k.is_muted] if socket.is_linked else []
            if not links:
                return None
            node, out = links[0].from_node, links[0].from_socket
            if node.bl_idname == REROUTE:
                socket = node.inputs[0]
            elif node.mute:
                passed = [k.from_socket for k in node.internal_links if k.to_socket == out]
                if not passed:
                    return None
                socket = passed[0]
            elif node.bl_idname == GROUP:
                inner = self._enter(frame, node)
                if inner is None:
                    return None
                frame, output = inner
                socket = next((s for s in output.inputs if s.identifier == out.identifier), None)
                if socket is None:
                    return None
            elif node.bl_idname == GROUP_INPUT:
                if frame.group_node is None:
                    return None
                outer = frame.group_node
                socket = next((s for s in outer.inputs if s.identifier == out.identifier), None)
                frame = frame.parent
                if socket is None:
                    return None
                if not socket.is_linked:
                    return ("value", socket)
            else:
                return (frame, node, out)
        raise ValueError("a loop of reroutes")

    def _enter(self, frame: _Frame, group):
        tree = group.node_tree
        if tree is None:
            return None
        f = frame
        while f is not None:
            if f.tree == tree:
                raise ValueError(f"node group \"{tree.name}\" is used inside itself")
            f = f.parent
        if frame.depth() >= MAX_DEPTH:
            raise ValueError(f"node groups nested deeper than {MAX_DEPTH}")
        outputs = [n for n in tree.nodes if n.bl_idname == GROUP_OUTPUT]
        active = [n for n in outputs if n.is_active_output]
        if not outputs:
            return None
        return _Frame(tree, group, frame), (active or outputs)[0]

    def _link(self, found, wanted: str, input_name: str, consumer) -> int | None:
        """The graph node index for a link's source; None (and a warning) where the source
        cannot be compiled."""
        frame, node, out = found
        t = shading.for_blender(node.bl_idname, lambda name: getattr(node, name, None))
        if t is None:
            self.warn(
                f"node \"{node.name}\" ({node.bl_label}) is not supported yet: "
                f"\"{input_name}\" of \"{consumer.name}\" uses its own value"
            )
            return None
        index = next((i for i, o in enumerate(t.outputs) if o.identifier == out.identifier), None)
        if index is None or (t.outputs[index].type == CLOSURE) != (wanted == CLOSURE):
            self.warn(
                f"output \"{out.name}\" of \"{node.name}\" cannot feed \"{input_name}\" of "
                f"\"{consumer.name}\": it uses its own value"
            )
            return None
        note = t.outputs[index].note
        if note is not None:
            self.warn(
                f"output \"{out.name}\" of \"{node.name}\" {note}: \"{input_name}\" of "
                f"\"{consumer.name}\" uses its own value"
            )
            return None
        return self._node(frame, node, t), index

    # Nodes ----------------------------------------------------------------------------------
    def _node(self, frame: _Frame, node, t: NodeType) -> int:
        key = (frame.key(), node.name)
        if key in self.done:
            if self.done[key] < 0:
                raise ValueError(f"node \"{node.name}\" is part of a loop of links")
            return self.done[key]
        self.done[key] = -1
        values, links = [], []
        menus = [self._menu(node, t, m) for m in t.menus]
        for inp in t.inputs:
            socket = _socket(node.inputs, inp.identifier)
            value = _own(socket, inp) if not t.output_value else _own(node.outputs[0], inp)
            link = None
            found = self._source(frame, socket) if socket is not None else None
            if found is not None and found[0] == "value":  # a group's unlinked input
                value, found = _own(found[1], inp), None
            if found is not None:
                made = self._link(found, inp.type, socket.name, node)
                link = None if made is None else Link(*made)
            if link is None and inp.type == CLOSURE:
                link = Link(self._black(), 0)
            values.append(value)
            links.append(link)
        values += [self._property(node, t, p) for p in t.properties]  # (never linked)
        values += _element_values(node, t)
        self._check_ignored(frame, node, t)
        self.nodes.append(GNode(t.id, tuple(menus), tuple(values), tuple(links)))
        self.done[key] = len(self.nodes) - 1
        return self.done[key]

    def _property(self, node, t: NodeType, prop) -> float:
        if prop.identifier == t.image:  # its slot in the image pool
            return images.slot_of(node.image, self.warn, f"{t.label} \"{node.name}\"")
        if prop.identifier == t.table:  # its curve's table, in the pool too
            return curves.slot_of(node, rgb=len(node.mapping.curves) == 4)
        return float(getattr(node, prop.identifier))

    def _menu(self, node, t: NodeType, menu) -> int:
        if menu.versions is not None:
            return sum(bpy.app.version >= v for v in menu.versions)
        if menu.linked is not None:
            out = _socket(node.outputs, menu.linked)
            return int(out is not None and any(not k.is_muted for k in out.links))
        value = _attribute(node, menu.name)
        if menu.name == t.elements:  # the element count
            return len(value)
        if not menu.items:
            return int(bool(value))
        if value not in menu.items or (menu.supported is not None and value not in menu.supported):
            fallback = (menu.supported or menu.items)[0]
            name = menu.name.rsplit(".", 1)[-1].replace("_", " ")
            self.warn(
                f"{t.label} \"{node.name}\": {name} {value} is not supported yet; {fallback} is "
                "used"
            )
            return menu.items.index(fallback)
        return menu.items.index(value)

    def _check_ignored(self, frame: _Frame, node, t: NodeType) -> None:
        for identifier, neutral in t.ignored:
            socket = _socket(node.inputs, identifier)
            if socket is None:
                continue
            found = self._source(frame, socket)
            if found is not None and found[0] != "value":
                self.warn(f"\"{socket.name}\" of \"{node.name}\" is linked; it is not modelled yet")
            elif neutral is not None and hasattr(socket, "default_value"):
                value = np.ravel(socket.default_value)[: np.size(neutral)]
                if not np.allclose(value, neutral):
                    self.warn(
                        f"\"{socket.name}\" of \"{node.name}\" is {_text(value)}; it is not "
                        "modelled yet (left out)"
                    )

    def _black(self) -> int:
        """No light and no reflection: an empty shader input, as Cycles renders it."""
        self.nodes.append(GNode("emission", (), ((0.0, 0.0, 0.0), 0.0), ()))
        return len(self.nodes) - 1


def _attribute(node, path: str):
    """A property of the node by dotted path ("color_ramp.interpolation")."""
    value = node
    for name in path.split("."):
        value = getattr(value, name, None)
    return value


def _element_values(node, t: NodeType) -> list:
    """The values of the node's elements (a Color Ramp's stops, by position), each run in the
    order of t.repeat."""
    if t.elements is None:
        return []
    out = []
    for element in sorted(_attribute(node, t.elements), key=lambda e: e.position):
        for inp in t.repeat:
            if inp.identifier == "alpha":
                out.append(float(element.color[3]))
            else:
                out.append(_own_value(getattr(element, inp.identifier), inp))
    return out


def _socket(sockets, identifier: str):
    return next((s for s in sockets if s.identifier == identifier), None)


def _own(socket, inp):
    """A socket's own value as the input's type takes it (an absent socket: the default)."""
    if socket is None or inp.type == CLOSURE or not hasattr(socket, "default_value"):
        return inp.default
    return _own_value(socket.default_value, inp)


def _own_value(raw, inp):
    if hasattr(raw, "__len__"):
        values = tuple(float(x) for x in raw[:3])
        if inp.type == FLOAT:
            return float(np.dot(values, shading.graph.LUMINANCE)) if len(raw) >= 3 else values[0]
        return values
    return float(raw) if inp.type == FLOAT else (float(raw),) * 3


def _set_elements(node, t: NodeType, menus, values) -> None:
    """The node's elements (a Color Ramp's stops) as the graph has them, in position order."""
    if t.elements is None:
        return
    elements = _attribute(node, t.elements)
    while len(elements) > menus[0]:
        elements.remove(elements[-1])
    while len(elements) < menus[0]:
        elements.new(1.0)
    width = len(t.repeat)
    for k, element in enumerate(elements):
        names = [i.identifier for i in t.repeat]
        run = dict(zip(names, values[k * width : (k + 1) * width], strict=True))
        element.position = run["position"]
        element.color = (*run["color"], run.get("alpha", 1.0))


def _text(value) -> str:
    return ", ".join(f"{v:g}" for v in value)


def _viewport_colour(material) -> GNode:
    """The material's Viewport Display values as a Principled surface (what Solid mode shows)."""
    colour = tuple(float(c) for c in material.diffuse_color[:3])
    return GNode(
        "principled_bsdf",
        (),
        (
            colour,
            float(material.metallic),
            float(material.roughness),
            1.5,
            0.5,
            0.0,
            (1.0, 1.0, 1.0),
            0.0,
        ),
        (),
    )


def build(graph: Graph, name: str | None = None):
    """A new Blender material whose node tree is `graph` (the inverse of read(), for scenes
    made in code: build_tree gives a Material node carrying a graph this material)."""
    material = bpy.data.materials.new(name or graph.name or "Material")
    if bpy.app.version < (5, 0):
        material.use_nodes = True
    tree = material.node_tree
    tree.nodes.clear()
    made = []
    for i, n in enumerate(graph.nodes):
        t = n.definition
        node = tree.nodes.new(t.blender)
        node.location = (220.0 * i, -60.0 * (i % 4))
        if t.variant is not None:
            setattr(node, *t.variant)
        for menu, value in zip(t.menus, n.menus, strict=False):
            if menu.name != t.elements and menu.versions is None and menu.linked is None:
                owner, _, attribute = menu.name.rpartition(".")
                owner = _attribute(node, owner) if owner else node
                setattr(owner, attribute, menu.items[value] if menu.items else bool(value))
        own = len(t.inputs) + len(t.properties)
        for prop, value in zip(t.properties, n.values[len(t.inputs) : own], strict=True):
            if prop.identifier == t.image:
                node.image = bpy.data.images.get(images.POOL.name_of(int(value)) or "")
            elif prop.identifier == t.table:
                pass  # (a table is not a curve again: the node keeps Blender's default)
            else:
                setattr(node, prop.identifier, value)
        _set_elements(node, t, n.menus, n.values[own:])
        for inp, value, link in zip(t.inputs, n.values, n.links, strict=False):
            socket = node.outputs[0] if t.output_value else _socket(node.inputs, inp.identifier)
            if link is not None:
                source = made[link.node]
                out = graph.nodes[link.node].definition.outputs[link.output].identifier
                tree.links.new(_socket(source.outputs, out), socket)
            elif inp.implicit is None and inp.type != CLOSURE:
                width = len(socket.default_value) if hasattr(socket.default_value, "__len__") else 0
                values = value if isinstance(value, tuple) else (value,)
                socket.default_value = (*values, 1.0)[:width] if width else values[0]
        made.append(node)
    output = tree.nodes.new(OUTPUT)
    output.location = (220.0 * len(made), 0.0)
    tree.links.new(made[-1].outputs[0], output.inputs["Surface"])
    return material
