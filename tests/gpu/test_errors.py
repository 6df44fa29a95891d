"""Bad input: a clear message in the render report and an exception from
bpy.ops.render.render(), never a crash and never a silently black image."""

import bpy
import pytest
from spheretracer.sdf_engine.ir import node
from support import new_scene, render_passes


def _render_error(scene) -> str:
    with pytest.raises(RuntimeError) as raised:
        bpy.ops.render.render()
    return str(raised.value)


def test_no_tree_chosen():
    scene = new_scene(None)
    assert "no Spheretracer node tree is chosen" in _render_error(scene)


def test_a_tree_without_an_output_node():
    scene = new_scene(node("sphere"))
    tree = scene.sdf.node_tree
    tree.nodes.remove(tree.nodes["Scene Output"])
    assert "has no Scene Output node" in _render_error(scene)


def test_an_unlinked_required_input_names_the_node():
    scene = new_scene(node("difference", node("box"), node("sphere")))
    tree = scene.sdf.node_tree
    difference = next(n for n in tree.nodes if n.bl_idname == "SDFNodeDifference")
    tree.links.remove(difference.inputs["cutter"].links[0])
    message = _render_error(scene)
    assert f'node "{difference.name}": input "Cutter" is not connected' in message


def test_no_camera():
    # Blender itself stops a camera-less render before the engine runs, with this message.
    scene = new_scene(node("sphere"))
    scene.camera = None
    assert "no camera" in _render_error(scene)


def test_an_active_camera_that_is_not_a_camera():
    scene = new_scene(node("sphere"))
    empty = bpy.data.objects.new("Empty", None)
    scene.collection.objects.link(empty)
    scene.camera = empty
    message = _render_error(scene)
    assert "camera" in message.lower()


def test_a_render_after_an_error_works_again(tmp_path):
    scene = new_scene(None)
    _render_error(scene)
    scene = new_scene(node("sphere"))
    combined = render_passes(scene, tmp_path / "again.exr")["Combined"]
    assert combined[..., :3].max() > 0.1
