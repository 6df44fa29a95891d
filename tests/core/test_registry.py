"""Every op is one self-contained definition, and every definition is well-formed. Parametrised
over the registry, so a new op is checked the moment its file exists."""

import importlib
import pkgutil
import re

import numpy as np
import pytest
from spheretracer.sdf_engine import evaluate, ir, ops, registry
from spheretracer.sdf_engine.registry import Kind

OPS = [o for o in registry.all_ops() if o.kind is not Kind.INPUT]  # inputs have no GLSL
IDENT = re.compile(r"^[a-z][a-z0-9_]*$")


def _op_modules():
    for info in pkgutil.walk_packages(ops.__path__, ops.__name__ + "."):
        module = importlib.import_module(info.name)
        if not info.ispkg and not info.name.rsplit(".", 1)[-1].startswith("_"):
            yield module


def test_every_module_under_ops_registers_exactly_one_op():
    for module in _op_modules():
        defined = [v.op for v in vars(module).values() if callable(v) and hasattr(v, "op")]
        assert len(defined) == 1, f"{module.__name__} registers {len(defined)} ops"


def test_the_foundation_ops_exist():
    for op_id in [
        "sphere",
        "box",
        "torus",
        "cylinder",
        "plane",
        "union",
        "intersection",
        "difference",
        "smooth_union",
        "transform",
        "material",
    ]:
        assert registry.exists(op_id)


@pytest.mark.parametrize("op", OPS, ids=lambda o: o.id)
def test_op_ids_and_param_names_are_stable_identifiers(op):
    assert IDENT.match(op.id)
    for param in op.params:
        assert IDENT.match(param.name)
        # (a Material's Blender material: none is a value)
        assert param.coerce(param.default) is not None or param.type is registry.SURFACE


@pytest.mark.parametrize("op", OPS, ids=lambda o: o.id)
def test_glsl_defines_its_function_once_with_the_argument_names(op):
    pattern = re.compile(rf"\b\w+\s+{op.glsl_name}\s*\(([^)]*)\)\s*{{")
    found = pattern.findall(op.glsl)
    assert len(found) == 1, f"{op.glsl_name} defined {len(found)} times"
    names = [arg.split()[-1] for arg in found[0].split(",")]
    expected = [a.name for a in op.arguments()]
    assert names[len(names) - len(expected) :] == expected


def _default_tree(op: registry.Op) -> ir.Node:
    children = [ir.node("sphere"), ir.node("transform", ir.node("box"), location=(0.4, 0, 0))]
    return ir.Node(op.id, {}, tuple(children[: len(op.inputs)]))


@pytest.mark.parametrize("op", OPS, ids=lambda o: o.id)
def test_numpy_twin_returns_finite_distances_and_a_nonempty_surface(op):
    rng = np.random.default_rng(1)
    points = rng.uniform(-1.5, 1.5, size=(4000, 3))
    d = evaluate.distance(_default_tree(op), points)
    assert d.shape == (4000,)
    assert np.all(np.isfinite(d))
    # Escape-time fractals estimate no negative interior; reaching zero is a surface too.
    assert d.min() < 1e-3 and (d > 0).any(), "the defaults should give a surface in [-1.5, 1.5]^3"


@pytest.mark.parametrize(
    "op", [o for o in OPS if o.kind is Kind.COMBINE and len(o.inputs) == 2], ids=lambda o: o.id
)
def test_combinators_define_a_material_weight(op):
    assert op.weight_fn is not None
    assert f"float {op.glsl_name}Weight(" in op.glsl
    a, b = np.array([0.1, 0.5, -0.2]), np.array([0.3, 0.1, -0.2])
    w = np.asarray(op.weight_fn(a, b, *[p.default for p in op.params]))
    assert w.shape == (3,) and np.all((w >= 0) & (w <= 1))


def test_aliases_resolve_to_the_current_op():
    # A renamed op keeps loading through its aliases; this one exists only in the test.
    @registry.op(
        id="test_only_ball",
        label="Ball",
        category="Test",
        glsl_name="sdBall",
        glsl="float sdBall(vec3 p) { return length(p) - 1.0; }",
        aliases=("test_only_old_ball",),
    )
    def sd_ball(p):
        return np.linalg.norm(p, axis=-1) - 1.0

    try:
        assert registry.get("test_only_old_ball").id == "test_only_ball"
        assert ir.node("test_only_old_ball").op == "test_only_ball"
    finally:
        registry._REGISTRY.pop("test_only_ball")
        registry._ALIASES.pop("test_only_old_ball")
