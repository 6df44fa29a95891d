"""The shader node types and graphs (sdf_engine/shading): each type's GLSL matches what it
declares, its numpy twin gives its outputs, and a graph's key is its structure alone."""

import re

import numpy as np
import pytest
from spheretracer.sdf_engine import codegen, evaluate, ir
from spheretracer.sdf_engine.shading import GNode, Graph, Link, all_types
from spheretracer.sdf_engine.shading.types import CLOSURE, FLOAT, GLSL_TYPE
from support import every_shader_node

TYPES = all_types()


def _menus(t):
    """Menu values for a node of type t: three elements where it has a run of them."""
    menus = [0] * len(t.menus)
    if t.repeat:
        menus[0] = 3
    return tuple(menus)


def _each_menus(t):
    """_menus(t), and where the GLSL is made per menu values, each value of each menu."""
    if not t.per_menus:
        return [_menus(t)]
    out = []
    for k, menu in enumerate(t.menus):
        for value in range(len(menu.items) or 2):
            menus = list(_menus(t))
            menus[k] = value
            out.append(tuple(menus))
    return out


@pytest.mark.parametrize("t", TYPES, ids=lambda t: t.id)
def test_each_types_glsl_takes_what_it_declares(t):
    for menus in _each_menus(t):
        name, source = t.name_for(menus), t.source_for(menus)
        found = re.findall(rf"\bvoid\s+{name}\s*\(([^)]*)\)\s*{{", source)
        assert len(found) == 1, f"{name} defined {len(found)} times"
        params = [p.split() for p in found[0].replace("\n", " ").split(",")]
        expected = ["int"] * (0 if t.per_menus else len(t.menus))
        expected += ["vec3"] * 3 if t.context else []
        expected += [GLSL_TYPE[i.type] for i in t.inputs_for(menus)]
        expected += [("out", GLSL_TYPE[o.type]) for o in t.outputs]
        got = [p[0] if p[0] != "out" else ("out", p[1]) for p in params]
        assert got == expected


@pytest.mark.parametrize("t", [t for t in TYPES if not t.closure], ids=lambda t: t.id)
def test_each_types_numpy_twin_gives_its_outputs(t):
    rng = np.random.default_rng(3)
    n = 17
    args = list(_menus(t)) + ([rng.normal(size=(n, 3))] * 3 if t.context else [])
    args += [rng.normal(size=(n, 3))] * 2 + [np.zeros(n)] if t.shading else []
    # (a camera at (0, -6, 1) looking along +Y, its view plane 0.36 x 0.2 at unit distance)
    rows = ((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, -6.0), (0.0, -1.0, 0.0, 1.0))
    args += [(rows, (-0.18, 0.18, -0.1, 0.1), 0.0)] if t.camera else []
    inputs = t.inputs_for(_menus(t))
    args += [rng.uniform(0.1, 1.0, (n,) if i.type == FLOAT else (n, 3)) for i in inputs]
    out = t.fn(*args)
    out = out if isinstance(out, tuple) else (out,)
    assert len(out) == len(t.outputs)
    for o, value in zip(t.outputs, out, strict=True):
        assert np.shape(value) == ((n,) if o.type == FLOAT else (n, 3)), o.identifier
        assert np.all(np.isfinite(value))


def _simple(scale=2.0, operation=2, link_to=0):
    nodes = (
        GNode("value", (), (0.25,)),
        GNode("math", (operation, 0), (0.0, scale, 0.0), (Link(0, 0),)),
        GNode("principled_bsdf", (), (), (None,) * link_to + (Link(1, 0),)),
    )
    return Graph(nodes)


def test_a_graphs_key_is_its_structure_not_its_values():
    assert _simple(2.0).key == _simple(5.0).key
    assert _simple(2.0).values() != _simple(5.0).values()
    assert _simple(operation=3).key != _simple().key  # a menu
    assert _simple(link_to=2).key != _simple().key  # a relink (into Roughness)


def test_a_graph_keeps_only_what_feeds_its_surface_in_one_order():
    unused = GNode("value", (), (9.0,))
    a = Graph((unused, *_simple().nodes[:1], *_reindexed(_simple().nodes[1:], 1)))
    assert a.key == _simple().key
    assert len(a.nodes) == 3


def _reindexed(nodes, by):
    return tuple(
        GNode(
            n.type,
            n.menus,
            n.values,
            tuple(None if k is None else Link(k.node + by, k.output) for k in n.links),
        )
        for n in nodes
    )


@pytest.mark.parametrize(
    "nodes, message",
    [
        ((GNode("value"),), "ends with a shader"),
        ((GNode("principled_bsdf", (), (), (Link(1, 0),)),), "no other"),
        (
            (
                GNode("mix_float", (0,), (), (Link(1),)),
                GNode("mix_float", (0,), (), (Link(0),)),
                GNode("principled_bsdf", (), (), (None, Link(0))),
            ),
            "loop of links",
        ),
        ((GNode("value"), GNode("mix_shader", (), (), (None, Link(0, 0)))), "cannot take"),
        ((GNode("mix_shader"),), "needs a shader"),
        ((GNode("principled_bsdf", (), (float("nan"),)),), "not a finite"),
        ((GNode("math", (1,)), GNode("emission")), "menu values"),
    ],
)
def test_a_malformed_graph_is_refused_saying_why(nodes, message):
    with pytest.raises(ValueError, match=message):
        Graph(nodes)


def test_a_material_with_a_graph_calls_the_graphs_function_with_the_graphs_values():
    graph = every_shader_node()
    root = ir.node("material", ir.node("sphere"), blender_material=graph)
    plain = ir.node("material", ir.node("sphere"))
    assert len(ir.topology(plain)[-1]) == 3  # trees without graphs keep their keys as before
    assert ir.topology(root)[-1][3] == graph.key
    assert [a.name for a in root.arguments()] == list(graph.values())
    assert len(codegen.pack_params(root, None)) >= len(graph.values())
    assert f"{graph.glsl_name}(p, " in codegen.generate(root).scene
    again = ir.from_dict(ir.to_dict(root))
    assert ir.topology_key(again) == ir.topology_key(root)
    assert again.surface.values() == graph.values()


def test_the_evaluator_shades_by_the_graph():
    graph = every_shader_node()
    root = ir.node("material", ir.node("sphere"), blender_material=graph)
    p = np.random.default_rng(1).uniform(-0.6, 0.6, (50, 3))
    surface = evaluate.surface(root, p)
    direct = graph.evaluate(p, p, *graph.values().values(), shading=evaluate.shading_of(root, p))
    for field in ("base_color", "metallic", "roughness", "emission"):
        np.testing.assert_allclose(surface[field], direct[field], err_msg=field)
    assert np.ptp(surface["base_color"]) > 0.1


def test_every_closure_gives_every_material_field():
    fields = set(evaluate.DEFAULT_MATERIAL)
    for t in TYPES:
        if t.closure and all(i.type != CLOSURE for i in t.inputs):
            n = 4
            args = [np.full((n,) if i.type == FLOAT else (n, 3), 0.5) for i in t.inputs]
            assert set(t.fn(*args)) == fields, t.id
