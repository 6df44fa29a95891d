"""Every node type renders in a small scene without a compile error, and a node group renders
exactly like its inlined contents."""

import bpy
import numpy as np
import pytest
from spheretracer.node_tree.nodes import node_idname
from spheretracer.sdf_engine import registry
from spheretracer.sdf_engine.ir import Node, node
from spheretracer.sdf_engine.registry import Kind
from support import add_group_node, make_group, new_scene, render_passes

VIEW = {"camera_location": (0.0, -6.0, 1.0), "camera_rotation": (1.45, 0.0, 0.0)}
SHAPE_OPS = [o for o in registry.all_ops() if o.kind is not Kind.INPUT]
INPUT_OPS = [o for o in registry.all_ops() if o.kind is Kind.INPUT]


def _smoke_tree(op):
    children = (node("sphere", radius=0.6), node("transform", node("box"), location=(0.5, 0, 0)))
    shape = Node(op.id, {}, children[: len(op.inputs)])
    return node("union", shape, node("plane", offset=-1.5))


def _assert_rendered(passes):
    combined = passes["Combined"]
    assert np.isfinite(combined).all()
    assert combined[..., :3].std() > 1e-3, "a flat image: nothing was traced"


@pytest.mark.parametrize("op", SHAPE_OPS, ids=lambda o: o.id)
def test_every_shape_node_renders(op, tmp_path):
    scene = new_scene(_smoke_tree(op), size=(32, 18), **VIEW)
    for param in (p for p in op.params if p.type is registry.POINTS):  # a few vertices
        mesh = bpy.data.meshes.new("Spots")
        mesh.from_pydata([(-0.8, 0.0, 0.0), (0.8, 0.0, 0.3)], [], [])
        spots = bpy.data.objects.new("Spots", mesh)
        scene.collection.objects.link(spots)
        shape = next(n for n in scene.sdf.node_tree.nodes if n.bl_idname == node_idname(op.id))
        setattr(shape, param.name, spots)
    for param in (p for p in op.params if p.type is registry.GRID):  # a closed mesh
        bpy.ops.mesh.primitive_ico_sphere_add(radius=0.8)
        shape = next(n for n in scene.sdf.node_tree.nodes if n.bl_idname == node_idname(op.id))
        setattr(shape, param.name, bpy.context.active_object)
    _assert_rendered(render_passes(scene, tmp_path / "smoke.exr"))


@pytest.mark.parametrize("op", INPUT_OPS, ids=lambda o: o.id)
def test_every_input_node_renders_through_a_link(op, tmp_path):
    root = node("union", node("object_transform", node("sphere")), node("plane", offset=-1.5))
    scene = new_scene(root, size=(32, 18), **VIEW)
    tree = scene.sdf.node_tree
    source = tree.nodes.new(node_idname(op.id))
    if op.id == "object_info":
        source.object = bpy.data.objects.new("Mover", None)
        source.object.location = (0.3, 0, 0.2)
        scene.collection.objects.link(source.object)
        target = next(n for n in tree.nodes if n.bl_idname == node_idname("object_transform"))
        tree.links.new(source.outputs["matrix"], target.inputs["matrix"])
    else:
        if op.id == "material_info":
            source.material = bpy.data.materials.new("Any")
        target = next(n for n in tree.nodes if n.bl_idname == node_idname("sphere"))
        tree.links.new(source.outputs[0], target.inputs["radius"])
    _assert_rendered(render_passes(scene, tmp_path / "input.exr"))


def test_a_node_group_renders_exactly_like_its_inlined_contents(tmp_path):
    inlined = node(
        "union",
        node("smooth_union", node("torus"), node("sphere", radius=0.5)),
        node("plane", offset=-1.0),
    )
    scene = new_scene(inlined, size=(48, 27), **VIEW)
    expected = render_passes(scene, tmp_path / "inlined.exr")["Combined"]

    scene = new_scene(
        node("union", node("torus"), node("plane", offset=-1.0)), size=(48, 27), **VIEW
    )
    tree = scene.sdf.node_tree
    group_node = add_group_node(tree, make_group())
    group_node.inputs["Radius"].default_value = 0.5
    union = next(n for n in tree.nodes if n.bl_idname == node_idname("union"))
    torus = next(n for n in tree.nodes if n.bl_idname == node_idname("torus"))
    tree.links.new(torus.outputs["shape"], group_node.inputs[0])
    tree.links.new(group_node.outputs[0], union.inputs["a"])
    grouped = render_passes(scene, tmp_path / "grouped.exr")["Combined"]
    assert expected[..., :3].std() > 0.01
    assert np.array_equal(grouped, expected)
