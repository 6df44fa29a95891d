"""The op registry: one declarative `Op` per primitive, combinator, domain op or material.

Everything else (node classes, menus, GLSL generation, the numpy evaluator, tests) is derived
from these definitions, so adding an op means adding one file under `ops/`. Pure Python + numpy.
"""

from __future__ import annotations

import enum
import functools
import importlib
import math
import pkgutil
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np


class Kind(enum.Enum):
    """How an op takes part in the field; codegen dispatches on this, never on an op id."""

    PRIMITIVE = "primitive"  # float sdX(vec3 p, args...)
    COMBINE = "combine"  # float opX(float a[, float b], args...)
    DOMAIN = "domain"  # vec3 opX(vec3 p, args...) for the child, then optional distance post
    MATERIAL = "material"  # assigns a material to its subtree; the distance passes through
    INPUT = "input"  # a value source (number, vector, object matrix, time) resolved on the CPU


class ParamType(enum.Enum):
    # (name, GLSL type, components): the name keeps members distinct (Enum merges equal values)
    FLOAT = ("float", "float", 1)
    INT = ("int", "int", 1)
    BOOL = ("bool", "bool", 1)
    VEC3 = ("vec3", "vec3", 3)
    COLOR = ("color", "vec3", 3)  # linear RGB; alpha is not used by the tracer
    MATRIX = ("matrix", "mat4", 16)  # row-major 4x4, e.g. an object's world matrix; CPU only
    OBJECT = ("object", "", 0)  # a Blender object chosen on an Input node; never in the IR
    BLEND_MATERIAL = ("blend_material", "", 0)  # a Blender material, likewise
    # points.Points read from a Blender object (Instance on Points): data rows, never slots
    POINTS = ("points", "", 0)
    GRID = ("grid", "", 0)  # a mesh object's distance grid (grids.Placed): data rows
    # A Blender material's node tree (shading.Graph): its own function and values replace the
    # op's (ir.Node.arguments); on the node, a Blender material to choose
    SURFACE = ("surface", "", 0)

    def __init__(self, _name: str, glsl: str, width: int):
        self.glsl = glsl
        self.width = width


FLOAT, INT, BOOL, VEC3, COLOR, MATRIX, OBJECT, BLEND_MATERIAL, POINTS, GRID, SURFACE = (
    ParamType.FLOAT,
    ParamType.INT,
    ParamType.BOOL,
    ParamType.VEC3,
    ParamType.COLOR,
    ParamType.MATRIX,
    ParamType.OBJECT,
    ParamType.BLEND_MATERIAL,
    ParamType.POINTS,
    ParamType.GRID,
    ParamType.SURFACE,
)
IDENTITY = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Param:
    """A user-facing parameter. `name` is one identifier everywhere: IR key, socket identifier."""

    name: str
    type: ParamType
    default: Any
    min: float = -math.inf
    max: float = math.inf
    subtype: str = 'NONE'  # Blender property/socket subtype: 'DISTANCE', 'ANGLE', 'FACTOR', ...
    label: str = ""
    description: str = ""
    # INT only: named choices (identifier, label, description); the value is the index. Nodes
    # show them as a menu on the node instead of a socket.
    items: tuple[tuple[str, str, str], ...] = ()

    @property
    def ui_label(self) -> str:
        return self.label or self.name.replace("_", " ").title()

    def coerce(self, value: Any) -> Any:
        """A value of this param's type, clamped to its range (the tracer must stay bounded)."""
        if self.type is BOOL:
            return bool(value)
        if self.type in (OBJECT, BLEND_MATERIAL):
            return value
        if self.type is POINTS:
            from .points import EMPTY, Points, cleaned

            if isinstance(value, Mapping):  # ir.to_dict's form
                value = cleaned(value["matrices"], value.get("colors"))[0]
            if value is not None and not isinstance(value, Points):
                raise ValueError(f"{self.ui_label} needs points, got {type(value).__name__}")
            return value or EMPTY
        if self.type is GRID:
            from .grids import DEFAULT, Placed, from_dict

            if isinstance(value, Mapping):  # ir.to_dict's form
                value = from_dict(value)
            if value is not None and not isinstance(value, Placed):
                raise ValueError(f"{self.ui_label} needs a mesh grid, got {type(value).__name__}")
            return value or DEFAULT
        if self.type is SURFACE:
            from .shading import Graph

            if isinstance(value, Mapping):  # ir.to_dict's form
                value = Graph.from_dict(value)
            if value is not None and not isinstance(value, Graph):
                raise ValueError(
                    f"{self.ui_label} needs a shader graph, got {type(value).__name__}"
                )
            return value
        if self.type.width > 1:
            values = tuple(np.asarray(value, dtype=np.float64).ravel())
            if len(values) < self.type.width:
                raise ValueError(
                    f"{self.ui_label} needs {self.type.width} components, got {len(values)}"
                )
            return tuple(self._clamp(v) for v in values[: self.type.width])
        if self.type is INT:
            return int(round(self._clamp(value)))
        return self._clamp(value)

    def _clamp(self, value: Any) -> float:
        v = float(value)
        if not math.isfinite(v):
            raise ValueError(f"{self.ui_label} is {v}, not a finite number")
        return min(max(v, self.min), self.max)


@dataclass(frozen=True)
class GpuArg:
    """An argument of the GLSL function after `p` (or the child distances): one vec4 slot."""

    name: str
    glsl: str  # 'float', 'vec3', 'vec4', 'int'


Number = float | Callable[[Mapping[str, Any]], float]


@dataclass(frozen=True)
class FrameContext:
    """What packing may read besides an op's own values: the viewer and the pixel footprint
    (the LOD operator needs both). Changes every frame, never changes the shader source."""

    view_origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pixel_angle: float = 0.0  # radians covered by one pixel at the image centre; 0 = ortho
    lod_scale: float = 1.0  # engine-wide LOD factor; 0 switches every LOD node off
    view_range: float = math.inf  # no point the tracer evaluates is farther from view_origin
    # The camera as the frame block holds it, for the numpy twin of what reads it (Texture
    # Coordinate's Camera and Window): (its rows camera_rows, (xmin, xmax, ymin, ymax) of its
    # view plane, frame.projection); None: no camera
    camera: tuple | None = None


@dataclass(frozen=True)
class SceneContext:
    """What Input nodes read from the scene when a tree is converted."""

    frame: float = 1.0  # current frame, subframe included
    fps: float = 24.0
    object_matrix: Callable[[Any], tuple[float, ...]] | None = None  # bpy object -> 16 floats
    # bpy object -> (points.Points, notes on what was left out): Instance on Points' points
    object_points: Callable[[Any], tuple[Any, list[str]]] | None = None
    # (bpy mesh object, resolution) -> grids.Placed: the Mesh Object node's grid and matrix
    object_grid: Callable[[Any, int], Any] | None = None


@dataclass(frozen=True)
class Op:
    id: str  # stable forever: stored in .blend files and IR JSON
    kind: Kind
    label: str
    category: str
    glsl: str  # the GLSL function(s); the main one is named `glsl_name`
    glsl_name: str
    fn: Callable[..., np.ndarray]  # numpy twin of glsl_name, same argument order
    params: tuple[Param, ...] = ()
    inputs: tuple[str, ...] = ()  # names of the shape inputs (children)
    # COMBINE only: its one input takes any number of shapes (a multi-input socket, as
    # Geometry Nodes' Join Geometry); the GLSL reduces them two at a time (joins.py).
    variadic: bool = False
    # COMBINE only: this op is the Join node in that mode over its inputs (Union: min is
    # associative), so a tree of it flattens into one Join (joins.flatten).
    join_mode: int | None = None
    exact: bool = False  # distance is the Euclidean distance (not only a bound)
    lipschitz: Number = 1.0  # bound on |grad| of this op w.r.t. its input distance/point
    # An op steeper than 1 that divides its own distance by its factor (twist, bend, displace):
    # the factor, (params) -> float. Only its body takes the shorter steps; the scene's field
    # stays 1-Lipschitz (its `lipschitz` is 1). The node shows it.
    step_factor: Callable[[Mapping[str, Any]], float] | None = None
    # Escape-time fractal estimates jump where the escape count changes: the largest such jump
    # (scene units, at the default size), so |f(x) - f(y)| <= L |x - y| + tolerance.
    lipschitz_tolerance: float = 0.0
    # Rows of the data texture the op reads (a mesh's distance grid): (params) -> (R, 4)
    # float32. codegen places them after the groups' rows and sets the GPU argument `data` to
    # (first row, 0, 0, 0); the numpy twin gets the rows themselves as `data`, so the two
    # read one layout.
    data: Callable[[Mapping[str, Any]], np.ndarray] | None = None
    # GPU packing: (params, FrameContext) -> the GLSL function's extra arguments. Default: the
    # params as they are.
    pack: Callable[[Mapping[str, Any], FrameContext], Mapping[str, Any]] | None = None
    gpu_args: tuple[GpuArg, ...] | None = None
    # DOMAIN only: a distance correction applied after the child (e.g. scale), GLSL + numpy.
    post_glsl_name: str | None = None
    post_fn: Callable[..., np.ndarray] | None = None
    # DOMAIN only: how many copies of the child are evaluated and joined by union (repetition
    # looks at the neighbouring cells too). With copies > 1 the point function takes the copy
    # index: `vec3 opX(vec3 p, int copy, ...)`, numpy `fn(p, copy, ...)`.
    copies: int = 1
    # With copies > 1: the GPU argument that holds how many of them this node needs, the copy
    # loop's count (a repetition along fewer axes has fewer distinct neighbour cells; the
    # viewport's program reads values from the block, so no compiler merges the duplicates).
    copies_arg: str | None = None
    # COMBINE only: the function also takes the point after the distances (LOD, displacement).
    point_arg: bool = False
    # COMBINE with two inputs: the second child's share of the material, in [0, 1]: 0 or 1 for
    # hard operations, the blend weight for smooth ones. GLSL `float <glsl_name>Weight(a, b,
    # args...)`; this is its numpy twin, (a, b, *args) -> (N,).
    weight_fn: Callable[..., np.ndarray] | None = None
    # Where the declared Lipschitz factor holds: a radius around the origin (twist and bend grow
    # steeper away from their axis), or None for everywhere.
    bound_region: Callable[[Mapping[str, Any]], float] | None = None
    # Parameter ranges under which the property tests check the bound, where the op needs them
    # narrower than its UI range (repetition needs the child to fit in one cell).
    test_ranges: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    # Bounding volume (bounds.py): (params, children's Bounds, FrameContext) -> this op's
    # Bound in its input space. None: unbounded, and no subtree below it skips its box.
    bound: Callable[..., Any] | None = None
    # Its pack or bound reads the FrameContext (the LOD operator): subtrees without such an op
    # pack the same every frame, so the viewport's per-frame packing reuses them.
    reads_frame: bool = False
    # Rough cost of one evaluation, in simple GLSL calls: decides which subtrees are worth a
    # bounding-box test (bounds.tested). An iterated fractal costs about ten.
    cost: float = 1.0
    # INPUT only: output sockets (name, type); `fn(params, SceneContext)` returns their values.
    outputs: tuple[tuple[str, ParamType], ...] = ()
    icon: str = 'NONE'
    description: str = ""
    aliases: tuple[str, ...] = ()

    def lipschitz_of(self, params: Mapping[str, Any]) -> float:
        return float(self.lipschitz(params) if callable(self.lipschitz) else self.lipschitz)

    def steps_shorter(self, params: Mapping[str, Any]) -> float:
        """How much shorter steps are in this op's body (its own factor or the scene's)."""
        return float(self.step_factor(params)) if self.step_factor else self.lipschitz_of(params)

    def defaults(self) -> dict[str, Any]:
        return {p.name: p.default for p in self.params}

    def packed(self, params: Mapping[str, Any], ctx: FrameContext | None = None) -> dict[str, Any]:
        if self.pack:
            return dict(self.pack(params, ctx or FrameContext()))
        return {p.name: params[p.name] for p in self.params}

    def arguments(self) -> tuple[GpuArg, ...]:
        if self.gpu_args is not None:
            return self.gpu_args
        return tuple(GpuArg(p.name, p.type.glsl) for p in self.params if p.type.glsl)

    @functools.cached_property
    def surface_param(self) -> str | None:
        """The param that may hold a shader graph (the Material's Blender material), if any."""
        return next((p.name for p in self.params if p.type is SURFACE), None)

    def param(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)


_REGISTRY: dict[str, Op] = {}
_ALIASES: dict[str, str] = {}


def op(**kwargs: Any) -> Callable[[Callable[..., np.ndarray]], Callable[..., np.ndarray]]:
    """Decorator: registers the decorated numpy function as the twin of one op's GLSL."""

    def wrap(fn: Callable[..., np.ndarray]) -> Callable[..., np.ndarray]:
        kwargs.setdefault("kind", Kind.PRIMITIVE)
        kwargs.setdefault("glsl", "")
        kwargs.setdefault("glsl_name", "")
        kwargs["params"] = tuple(kwargs.get("params", ()))
        kwargs["inputs"] = tuple(kwargs.get("inputs", ()))
        defn = Op(fn=fn, **kwargs)
        if defn.id in _REGISTRY:
            raise ValueError(f"op id {defn.id!r} registered twice")
        _check(defn)
        _REGISTRY[defn.id] = defn
        for alias in defn.aliases:
            _ALIASES[alias] = defn.id
        fn.op = defn  # type: ignore[attr-defined]
        return fn

    return wrap


def _check(defn: Op) -> None:
    """What codegen relies on beyond the types: menus reach the GPU as they are (their slots
    become literals, codegen.menu_constants), and a copy count is an int argument."""
    for p in defn.params:
        if p.items and (p.type is not INT or defn.pack is not None):
            raise ValueError(f"{defn.id}: menu {p.name!r} must be an INT the op does not pack")
    if defn.variadic and (defn.kind is not Kind.COMBINE or len(defn.inputs) != 1):
        raise ValueError(f"{defn.id}: a variadic op is a COMBINE with one (multi-)input")
    if defn.copies_arg is not None:
        arg = next((a for a in defn.arguments() if a.name == defn.copies_arg), None)
        if defn.copies < 2 or arg is None or arg.glsl != "int":
            raise ValueError(f"{defn.id}: copies_arg {defn.copies_arg!r} is no int argument")


_DISCOVERED: list[bool] = []


def _discover() -> None:
    """Imports every op module once. why a flag: importing one op module directly (to use a
    helper of it) registers that op alone, so an empty registry is not the test."""
    if _DISCOVERED:
        return
    _DISCOVERED.append(True)
    from . import ops

    for info in pkgutil.walk_packages(ops.__path__, ops.__name__ + "."):
        importlib.import_module(info.name)


def all_ops() -> Sequence[Op]:
    """Every registered op, in a stable order (category, then id)."""
    _discover()
    return sorted(_REGISTRY.values(), key=lambda o: (o.category, o.id))


def get(op_id: str) -> Op:
    _discover()
    return _REGISTRY[_ALIASES.get(op_id, op_id)]


def exists(op_id: str) -> bool:
    _discover()
    return _ALIASES.get(op_id, op_id) in _REGISTRY
