"""Input nodes and node groups resolve to plain IR values and shapes when a tree converts."""

import bpy
import numpy as np
import pytest
from spheretracer.node_tree.build import build_tree
from spheretracer.node_tree.nodes import node_idname
from spheretracer.node_tree.to_ir import TreeError, convert
from spheretracer.sdf_engine import codegen, ir, registry
from spheretracer.sdf_engine.blender.extract import scene_context_of
from spheretracer.sdf_engine.ir import node
from support import add_group_node, make_group


@pytest.fixture(autouse=True)
def fresh_file():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def _node(tree, op_id):
    return next(n for n in tree.nodes if n.bl_idname == node_idname(op_id))


def test_a_value_node_feeds_several_inputs_without_changing_the_shader():
    tree = build_tree("T", node("smooth_union", node("sphere"), node("torus"), k=0.1))
    value = tree.nodes.new(node_idname("value"))
    value.value = 0.8
    tree.links.new(value.outputs["value"], _node(tree, "sphere").inputs["radius"])
    tree.links.new(value.outputs["value"], _node(tree, "smooth_union").inputs["k"])
    before = convert(tree).root
    assert before.inputs[0].params["radius"] == pytest.approx(0.8)
    assert before.params["k"] == pytest.approx(0.8)
    value.value = 0.3
    after = convert(tree).root
    assert after.inputs[0].params["radius"] == pytest.approx(0.3)
    assert codegen.generate(after).source == codegen.generate(before).source


def test_a_number_fills_a_vector_and_a_vector_averages_into_a_number():
    tree = build_tree("T", node("union", node("box"), node("sphere")))
    value, vector = tree.nodes.new(node_idname("value")), tree.nodes.new(node_idname("vector"))
    value.value, vector.vector = 0.25, (0.1, 0.2, 0.6)
    tree.links.new(value.outputs["value"], _node(tree, "box").inputs["half_size"])
    tree.links.new(vector.outputs["vector"], _node(tree, "sphere").inputs["radius"])
    root = convert(tree).root
    assert root.inputs[0].params["half_size"] == pytest.approx((0.25, 0.25, 0.25))
    assert root.inputs[1].params["radius"] == pytest.approx(0.3)


def test_time_gives_frame_and_seconds():
    scene = bpy.context.scene
    scene.frame_set(48)
    scene.render.fps = 24
    tree = build_tree("T", node("sphere"))
    time = tree.nodes.new(node_idname("time"))
    tree.links.new(time.outputs["seconds"], _node(tree, "sphere").inputs["radius"])
    root = convert(tree, scene_context_of(bpy.context.evaluated_depsgraph_get())).root
    assert root.params["radius"] == pytest.approx(2.0)


def test_object_info_drives_object_transform_with_the_evaluated_matrix():
    scene = bpy.context.scene
    empty = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(empty)
    empty.location = (0, 0, 0)
    empty.keyframe_insert("location", frame=1)
    empty.location = (4, 0, 0)
    empty.keyframe_insert("location", frame=11)
    tree = build_tree("T", node("object_transform", node("sphere")))
    info = tree.nodes.new(node_idname("object_info"))
    info.object = empty
    tree.links.new(info.outputs["matrix"], _node(tree, "object_transform").inputs["matrix"])
    for frame, x in ((1, 0.0), (6, 2.0), (11, 4.0)):
        scene.frame_set(frame)
        root = convert(tree, scene_context_of(bpy.context.evaluated_depsgraph_get())).root
        matrix = np.asarray(root.params["matrix"]).reshape(4, 4)
        assert matrix[0, 3] == pytest.approx(x, abs=1e-5)


def test_object_info_without_an_object_is_an_error_on_that_node():
    tree = build_tree("T", node("object_transform", node("sphere")))
    info = tree.nodes.new(node_idname("object_info"))
    tree.links.new(info.outputs["matrix"], _node(tree, "object_transform").inputs["matrix"])
    with pytest.raises(TreeError, match=f'node "{info.name}": no object is chosen'):
        convert(tree, scene_context_of(bpy.context.evaluated_depsgraph_get()))


def test_a_matrix_into_a_number_is_a_type_mismatch():
    tree = build_tree("T", node("sphere"))
    info = tree.nodes.new(node_idname("object_info"))
    info.object = bpy.data.objects.new("E", None)
    tree.links.new(info.outputs["matrix"], _node(tree, "sphere").inputs["radius"])
    with pytest.raises(TreeError, match="cannot take a matrix link"):
        convert(tree, scene_context_of(bpy.context.evaluated_depsgraph_get()))


def test_a_group_converts_to_its_inlined_contents():
    group = make_group()
    tree = build_tree("T", node("transform", node("box"), location=(1, 0, 0)))
    output = tree.nodes["Scene Output"]
    group_node = add_group_node(tree, group)
    assert [s.name for s in group_node.inputs] == ["Shape", "Radius"]
    group_node.inputs["Radius"].default_value = 0.7
    tree.links.new(_node(tree, "transform").outputs["shape"], group_node.inputs[0])
    tree.links.new(group_node.outputs[0], output.inputs["shape"])
    inlined = node(
        "smooth_union",
        node("transform", node("box"), location=(1, 0, 0)),
        node("sphere", radius=0.7),
    )
    root = convert(tree).root
    assert ir.topology_key(root) == ir.topology_key(inlined)
    for a, b in zip(ir.walk(root), ir.walk(inlined), strict=False):
        for name, value in b.params.items():
            assert a.params[name] == pytest.approx(value, abs=1e-6)  # sockets store float32


def test_groups_that_contain_each_other_are_reported_not_recursed_forever():
    first, second = make_group("First"), make_group("Second")
    into_second = add_group_node(first, second)
    into_first = add_group_node(second, first)
    tree = build_tree("T", node("sphere"))
    group_node = add_group_node(tree, first)
    tree.links.new(_node(tree, "sphere").outputs["shape"], group_node.inputs[0])
    tree.links.new(group_node.outputs[0], tree.nodes["Scene Output"].inputs["shape"])
    for group, inner in ((first, into_second), (second, into_first)):
        group.links.new(inner.outputs[0], _node(group, "smooth_union").inputs["b"])
        group.links.new(_node(group, "sphere").outputs["shape"], inner.inputs[0])
    with pytest.raises(TreeError, match="group recursion"):
        convert(tree)


def test_the_output_node_knows_how_much_deformations_shorten_the_steps():
    from spheretracer.node_tree.nodes import BOUNDS

    # A twist divides its own distance by its factor: the scene's steps stay whole.
    tree = build_tree("T", node("union", node("twist", node("box"), rate=2.0), node("sphere")))
    convert(tree)
    assert BOUNDS["T"] == 1.0
    tree = build_tree("M", node("mandelbox"))
    convert(tree)
    assert BOUNDS["M"] == pytest.approx(registry.get("mandelbox").lipschitz_of({}))
    assert BOUNDS["M"] > 1.5


def test_material_info_reads_a_principled_bsdf_into_a_material_node():
    material = bpy.data.materials.new("Brass")
    material.use_nodes = True
    bsdf = material.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.9, 0.6, 0.2, 1.0)
    bsdf.inputs["Metallic"].default_value = 1.0
    bsdf.inputs["Roughness"].default_value = 0.3
    tree = build_tree("T", node("material", node("sphere")))
    info = tree.nodes.new(node_idname("material_info"))
    info.material = material
    target = _node(tree, "material")
    for name in ("base_color", "metallic", "roughness"):
        tree.links.new(info.outputs[name], target.inputs[name])
    params = convert(tree).root.params
    assert params["base_color"] == pytest.approx((0.9, 0.6, 0.2))
    assert params["metallic"] == pytest.approx(1.0)
    assert params["roughness"] == pytest.approx(0.3)
