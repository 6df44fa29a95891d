"""Files from earlier versions of the add-on load as the current version."""

import shutil

import bpy
from spheretracer.node_tree.nodes import on_node
from spheretracer.node_tree.to_ir import convert
from spheretracer.node_tree.version_update import DATA_VERSION, stored_version
from spheretracer.sdf_engine import registry
from support import ROOT

FIXTURE = ROOT / "tests" / "blender" / "fixtures" / "scene_v1.blend"  # saved by commit 68f04fe


def test_a_v1_file_gets_the_sockets_its_nodes_gained_and_converts(tmp_path):
    copy = tmp_path / "scene_v1.blend"
    shutil.copy(FIXTURE, copy)  # why: never touch the fixture itself
    bpy.ops.wm.open_mainfile(filepath=str(copy))
    tree = bpy.context.scene.sdf.node_tree
    assert tree is not None and tree.name == "Scene v1"
    assert stored_version(tree) == DATA_VERSION
    material = registry.get("material")
    for node in (n for n in tree.nodes if n.bl_idname == "SDFNodeMaterial"):
        expected = ["shape"] + [p.name for p in material.params if not on_node(material, p)]
        assert [s.identifier for s in node.inputs] == expected
        assert node.inputs["specular"].default_value == material.param("specular").default
    conversion = convert(tree)
    assert {n.op for n in _walk(conversion.root)} >= {"menger", "lod", "material", "sphere"}
    assert not conversion.warnings


def test_upgrading_twice_changes_nothing_more(tmp_path):
    from spheretracer.node_tree.version_update import upgrade_tree

    copy = tmp_path / "scene_v1.blend"
    shutil.copy(FIXTURE, copy)
    bpy.ops.wm.open_mainfile(filepath=str(copy))
    tree = bpy.context.scene.sdf.node_tree
    before = [[s.identifier for s in n.inputs] for n in tree.nodes]
    tree.sdf_data_version = 1
    upgrade_tree(tree)
    assert [[s.identifier for s in n.inputs] for n in tree.nodes] == before


def _walk(root):
    from spheretracer.sdf_engine import ir

    return ir.walk(root)


def test_coverage_saved_as_a_switch_reads_as_on_and_a_new_file_gets_auto(tmp_path):
    """Coverage was a switch before it became Off / On / Auto, numbered so that a stored 0 or
    1 reads as Off or On; a file that never set it gets the new default, Auto."""
    copy = tmp_path / "coverage_on.blend"
    shutil.copy(FIXTURE.parent / "coverage_on_v2.blend", copy)  # saved by 713576b, switch on
    bpy.ops.wm.open_mainfile(filepath=str(copy))
    assert bpy.context.scene.sdf.coverage == 'ON'
    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.context.scene.sdf.coverage == 'AUTO'
