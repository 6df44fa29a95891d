"""Node tree -> IR, and the errors that name the node an artist has to fix."""

import bpy
import pytest
from spheretracer.node_tree.build import build_tree
from spheretracer.node_tree.nodes import ERRORS
from spheretracer.node_tree.to_ir import TreeError, convert
from spheretracer.sdf_engine import ir
from spheretracer.sdf_engine.ir import node

SCENE = node(
    "smooth_union",
    node(
        "material",
        node(
            "transform",
            node("sphere", radius=0.7),
            location=(1, 2, 3),
            rotation=(0.1, 0.2, 0.3),
            scale=(1, 2, 1),
        ),
        base_color=(0.9, 0.2, 0.1),
        reflectivity=0.5,
    ),
    node("difference", node("box", half_size=(0.4, 0.5, 0.6)), node("cylinder")),
    k=0.15,
)


@pytest.fixture(autouse=True)
def fresh_file():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def test_a_built_tree_converts_back_to_the_same_ir():
    tree = build_tree("T", SCENE)
    back = convert(tree).root
    assert ir.topology_key(back) == ir.topology_key(SCENE)
    for a, b in zip(ir.walk(back), ir.walk(SCENE), strict=False):
        assert a.op == b.op
        for name, value in b.params.items():
            assert a.params[name] == pytest.approx(value, abs=1e-6)  # sockets store float32


def test_no_tree_chosen_says_where_to_choose_one():
    with pytest.raises(TreeError, match="Render Properties"):
        convert(None)


def test_a_tree_without_an_output_node_is_an_error():
    tree = bpy.data.node_groups.new("Empty", "SDFNodeTree")
    tree.nodes.new("SDFNodeSphere")
    with pytest.raises(TreeError, match="no Scene Output"):
        convert(tree)


def test_an_unlinked_shape_input_names_the_node_and_the_input():
    tree = build_tree("T", node("union", node("sphere"), node("box")))
    union = next(n for n in tree.nodes if n.bl_idname == "SDFNodeUnion")
    tree.links.remove(union.inputs["b"].links[0])
    with pytest.raises(TreeError, match=f'node "{union.name}": input "B" is not connected'):
        convert(tree)
    assert ERRORS[(tree.name, union.name)] == 'input "B" is not connected'


def test_a_loop_of_links_is_an_error_not_a_recursion_crash():
    tree = build_tree("T", node("union", node("sphere"), node("box")))
    union = next(n for n in tree.nodes if n.bl_idname == "SDFNodeUnion")
    tree.links.new(union.outputs["shape"], union.inputs["b"])
    with pytest.raises(TreeError):
        convert(tree)


def test_a_muted_node_passes_its_first_input_through():
    tree = build_tree("T", node("transform", node("sphere"), location=(5, 0, 0)))
    next(n for n in tree.nodes if n.bl_idname == "SDFNodeTransform").mute = True
    assert convert(tree).root.op == "sphere"


def test_nan_values_are_an_error_on_the_node_and_negative_sizes_a_warning():
    tree = build_tree("T", node("sphere"))
    sphere = next(n for n in tree.nodes if n.bl_idname == "SDFNodeSphere")
    sphere.inputs["radius"].default_value = -1.0
    conversion = convert(tree)
    assert conversion.root.params["radius"] == 0.0
    assert any("clamped" in w for w in conversion.warnings)
    sphere.inputs["radius"].default_value = float("nan")
    with pytest.raises(TreeError, match="not a finite number"):
        convert(tree)


def test_the_transform_inverts_blenders_own_object_matrix():
    import numpy as np
    from mathutils import Euler, Matrix, Vector
    from spheretracer.sdf_engine.ops.domain.transform import inverse_rows

    location, rotation, scale = (1.0, -2.0, 0.5), (0.3, -1.1, 2.2), (0.5, 2.0, 1.5)
    world = Matrix.LocRotScale(Vector(location), Euler(rotation, 'XYZ'), Vector(scale))
    rows, _ = inverse_rows(location, rotation, scale)
    assert np.allclose(rows, np.array(world.inverted())[:3], atol=1e-6)


def test_reroutes_linked_in_a_circle_are_an_error_not_a_hang():
    # Found by tests/gpu/test_fuzz.py: the reroute walk looped forever.
    tree = build_tree("T", node("sphere"))
    reroute = tree.nodes.new("NodeReroute")
    tree.links.new(reroute.outputs[0], reroute.inputs[0])
    tree.links.new(reroute.outputs[0], tree.nodes["Scene Output"].inputs["shape"])
    with pytest.raises(TreeError, match="loop of links"):
        convert(tree)
