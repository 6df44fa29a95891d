"""The shader node types: one declarative `NodeType` per Blender shader node the engine
compiles, each in a file of its own under nodes/ (its sockets, its menus, its GLSL function and
the numpy twin of it), as the SDF ops are under ops/. Pure Python + numpy.

Calling convention, GLSL and numpy alike: the menus first (ints, literals in the program: a
menu is structure, as Blender's own shader editors recompile when one changes), then the inputs
in socket order, then the outputs (GLSL `out` parameters; numpy returns them as a tuple). A node
with `context` also takes the point first: `p` (world), `q` (the Material node's own space:
Object coordinates) and `generated` (the body's box mapped to [0, 1]^3)."""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

FLOAT, VECTOR, COLOR, CLOSURE = "float", "vector", "color", "closure"
GLSL_TYPE = {FLOAT: "float", VECTOR: "vec3", COLOR: "vec3", CLOSURE: "SdfMaterial"}
# What an unlinked hidden Vector input of a texture reads in Cycles: Generated coordinates.
GENERATED = "generated"
NORMAL = "normal"  # an unlinked Normal input: the shading point's normal (Cycles' N)
UV = "uv"  # an Image Texture's unlinked Vector: UV coordinates (bodies': Generated's XY)


@dataclass(frozen=True)
class In:
    identifier: str  # Blender's socket identifier (unique on the node, unlike its name)
    type: str
    default: Any = 0.0
    # GENERATED, UV or NORMAL: unlinked, that coordinate or the shading normal, not a value
    implicit: str | None = None


@dataclass(frozen=True)
class Out:
    identifier: str
    type: str
    # Where the engine cannot give this output yet: what it gives instead (its value is
    # zero), named in a warning when the output is linked.
    note: str | None = None


@dataclass(frozen=True)
class Menu:
    """An enum (or, without items, a boolean) property of the Blender node."""

    name: str
    # Blender's identifiers (or an int property's values); the value is the index
    items: tuple[str | int, ...] = ()
    # The choices this file implements (default: all); another one is named in a warning and
    # the first item is used.
    supported: tuple[str, ...] | None = None
    # Not a property of the node but a choice Blender's version makes (Voronoi's cell hash):
    # the value is how many of these versions the running Blender has reached.
    versions: tuple[tuple[int, int], ...] | None = None
    # Not a property but whether this output of the node is linked (Image Texture's Alpha,
    # which changes what its Color gives): 1 where it is.
    linked: str | None = None


@dataclass(frozen=True)
class NodeType:
    id: str  # stable: the type's part of a graph's key
    blender: str  # the node's bl_idname
    label: str
    glsl: str | Callable[..., str]  # with `repeat`: for a count of elements; see per_menus
    glsl_name: str
    fn: Callable[..., Any]
    inputs: tuple[In, ...] = ()
    outputs: tuple[Out, ...] = ()
    menus: tuple[Menu, ...] = ()
    context: bool = False
    # Reads where the point is shaded (the normal facing the ray, the direction back along it,
    # whether the ray comes from inside): in GLSL the sdf_shading_* globals, in the numpy twin
    # three arguments after the context's, before the inputs. A function of the menus where
    # only some read it (Image Texture's Box projection).
    shading: bool | Callable[[tuple[int, ...]], bool] = False
    # Reads the camera (in GLSL the frame block's F.camera, F.view_plane, F.lens; the numpy
    # twin one argument after the shading's: FrameContext.camera, or None).
    camera: bool = False
    # Inputs the integrators do not model, with the value that leaves each out of Blender's
    # result (a Principled BSDF's Coat Weight of 0): another value, or a link, is named in a
    # warning.
    ignored: tuple[tuple[str, Any], ...] = ()
    # The node's value is its output's own (Value, RGB): read into its one input.
    output_value: bool = False
    # Inputs once per element of a collection of the Blender node (a Color Ramp's stops): its
    # path, and the run of inputs (each named for the element's attribute; "alpha": its
    # colour's fourth). The count is the node's first menu (structure: a stop added compiles,
    # a stop moved does not), and the GLSL is made per count (`glsl(count)`, named
    # `<glsl_name>_<count>`).
    elements: str | None = None
    repeat: tuple[In, ...] = ()
    # Number properties of the node that are values, not structure (Brick's Offset and
    # Squash): read from the node by name into inputs after its sockets, never linked.
    properties: tuple[In, ...] = ()
    # The property (of `properties`) that holds the node's image: its slot in the image pool
    # (shading/images.py), read from the Blender node's image.
    image: str | None = None
    # The property that holds the node's curve as a lookup table in the pool (RGB Curves),
    # read from the Blender node's mapping.
    table: str | None = None
    # GLSL libraries (glsl_library) the function calls: each emitted once, before it. A
    # function of the menus where they depend on them (Noise's dimensions).
    libraries: tuple[str, ...] | Callable[..., tuple[str, ...]] = ()
    # The GLSL is made for the node's menu values (`glsl(*menus)`, a function named
    # `<glsl_name>_<menu>_<menu>...`, called without them), so the compiler sees only the
    # chosen operation: one function of every operation, chosen by an int argument, made a
    # 30-node material's program compile 3.5x as long as a plain Material's on llvmpipe.
    per_menus: bool = False

    def libraries_for(self, menus) -> tuple[str, ...]:
        return self.libraries(*menus) if callable(self.libraries) else self.libraries

    def reads_shading(self, menus) -> bool:
        return bool(self.shading(menus) if callable(self.shading) else self.shading)

    def inputs_for(self, menus) -> tuple[In, ...]:
        """The inputs of a node with these menu values: its sockets, its properties, its
        elements' run repeated."""
        own = self.inputs + self.properties
        if not self.repeat:
            return own
        return own + tuple(r for k in range(menus[0]) for r in _numbered(self.repeat, k))

    def name_for(self, menus) -> str:
        if self.per_menus:
            return "_".join([self.glsl_name, *(str(int(m)) for m in menus)])
        return f"{self.glsl_name}_{menus[0]}" if self.repeat else self.glsl_name

    def source_for(self, menus) -> str:
        if self.per_menus:
            return self.glsl(*(int(m) for m in menus))
        return self.glsl(menus[0]) if callable(self.glsl) else self.glsl

    # The node's property and value that select this type among several of one bl_idname
    # (the Mix node: data_type 'FLOAT', 'VECTOR' or 'RGBA').
    variant: tuple[str, str] | None = None
    aliases: tuple[str, ...] = ()  # older bl_idnames of the node (Glossy's before 4.0)

    @property
    def closure(self) -> bool:
        return any(o.type == CLOSURE for o in self.outputs)


def _numbered(run: tuple[In, ...], k: int) -> tuple[In, ...]:
    return tuple(In(f"{i.identifier}_{k}", i.type, i.default) for i in run)


_TYPES: dict[str, NodeType] = {}
_LIBRARIES: dict[str, tuple[str, tuple[str, ...]]] = {}


def glsl_library(name: str, source: str, requires: tuple[str, ...] = ()) -> str:
    """GLSL shared by node types (a hash, a noise): emitted once in a program, after what it
    requires. -> its name, for NodeType.libraries."""
    if name in _LIBRARIES and _LIBRARIES[name][0] != source:
        raise ValueError(f"GLSL library {name!r} defined twice")
    _LIBRARIES[name] = (source, tuple(requires))
    return name


def library_sources(names) -> dict[str, str]:
    """The libraries `names` need, each after those it requires: name -> source, in order."""
    out: dict[str, str] = {}

    def add(name: str) -> None:
        if name not in out:
            source, requires = _LIBRARIES[name]
            for r in requires:
                add(r)
            out[name] = source

    for name in names:
        add(name)
    return out


_DISCOVERED: list[bool] = []


def shader_node(**kwargs: Any) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Decorator: registers the decorated numpy function as the twin of one node's GLSL."""

    def wrap(fn: Callable[..., Any]) -> Callable[..., Any]:
        for name in ("inputs", "outputs", "menus", "properties"):
            kwargs[name] = tuple(kwargs.get(name, ()))
        if not callable(kwargs.get("libraries")):
            kwargs["libraries"] = tuple(kwargs.get("libraries", ()))
        kwargs.setdefault("glsl_name", "sn_" + kwargs["id"])
        defn = NodeType(fn=fn, **kwargs)
        if defn.id in _TYPES:
            raise ValueError(f"shader node type {defn.id!r} registered twice")
        _TYPES[defn.id] = defn
        return fn

    return wrap


def _discover() -> None:
    if _DISCOVERED:
        return
    _DISCOVERED.append(True)
    from . import nodes

    for info in pkgutil.walk_packages(nodes.__path__, nodes.__name__ + "."):
        importlib.import_module(info.name)


def get(type_id: str) -> NodeType:
    _discover()
    return _TYPES[type_id]


def all_types() -> list[NodeType]:
    _discover()
    return sorted(_TYPES.values(), key=lambda t: t.id)


def for_blender(bl_idname: str, properties: Callable[[str], Any]) -> NodeType | None:
    """The type that compiles a Blender node: by its bl_idname and, where several share it,
    the property that tells them apart (read through `properties`)."""
    _discover()
    for t in _TYPES.values():
        named = t.blender == bl_idname or bl_idname in t.aliases
        if named and (t.variant is None or properties(t.variant[0]) == t.variant[1]):
            return t
    return None
