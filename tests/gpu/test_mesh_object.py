"""The Mesh Object node: a Blender mesh as a Shape. Its render has the silhouette Cycles
draws of the mesh itself, a bake of it returns the mesh, moving the object changes values
only (the grid is not rebuilt, the program not recompiled), editing the mesh rebuilds the
grid, and meshes that cannot make a grid say so on the node."""

import numpy as np
import pytest
from spheretracer.node_tree.to_ir import TreeError, convert
from spheretracer.sdf_engine import codegen, ir
from spheretracer.sdf_engine.blender import extract
from spheretracer.sdf_engine.ir import node
from support import new_scene, silhouette_iou

VIEW = {"camera_location": (0.0, -6.0, 0.0), "camera_rotation": (1.5707963, 0.0, 0.0)}


def _monkey_scene(root=None, resolution=160, size=(64, 36)):
    """A scene whose tree is a Mesh Object node of Blender's monkey, closed by a Remesh
    modifier. -> (scene, monkey, the node)."""
    import bpy

    scene = new_scene(root or node("mesh_object", resolution=resolution), size=size, **VIEW)
    bpy.ops.mesh.primitive_monkey_add(rotation=(0.2, 0.0, 0.4))
    monkey = bpy.context.active_object
    remesh = monkey.modifiers.new("Remesh", 'REMESH')
    remesh.mode, remesh.voxel_size = 'VOXEL', 0.04
    shape = next(n for n in scene.sdf.node_tree.nodes if getattr(n, "sdf_op", "") == "mesh_object")
    shape.mesh = monkey
    return scene, monkey, shape


def _converted(scene):
    import bpy

    depsgraph = bpy.context.evaluated_depsgraph_get()
    return convert(scene.sdf.node_tree, extract.scene_context_of(depsgraph))


def _mesh_node(root):
    return next(n for n in ir.walk(root) if n.op == "mesh_object")


@pytest.mark.parametrize("accelerate, least", [(False, 0.98), (True, 0.97)])
def test_the_render_has_the_silhouette_cycles_draws_of_the_mesh(tmp_path, accelerate, least):
    """Plain sphere tracing (Acceleration off) hits where the field is epsilon: the target
    IoU. Accelerated hits come at a quarter of a pixel's footprint of the field, which the
    grid divides by its steepness (1.6 on the monkey, grids.bounded), so the silhouette grows
    by under half a pixel: a lower bar, measured 0.981 (0.961 at half the footprint)."""
    scene, monkey, _ = _monkey_scene(size=(256, 256))
    scene.sdf.accelerate = accelerate
    iou, covered = silhouette_iou(scene, tmp_path, "mesh_object_silhouette")
    assert covered > 5000 and iou >= least, iou


def test_a_bake_of_the_node_returns_the_mesh_within_one_and_a_half_voxels():
    import bpy
    from mathutils.bvhtree import BVHTree

    scene, monkey, _ = _monkey_scene(resolution=96)
    grid = _mesh_node(_converted(scene).root).params["mesh"].grid
    assert bpy.ops.spheretracer.bake_mesh(voxel_size=grid.voxel) == {'FINISHED'}
    baked = bpy.context.active_object.data
    depsgraph = bpy.context.evaluated_depsgraph_get()
    tree = BVHTree.FromObject(monkey, depsgraph)
    world = np.asarray(monkey.matrix_world)
    inverse = np.linalg.inv(world)
    off = []
    for v in baked.vertices:
        local = inverse[:3, :3] @ np.asarray(v.co) + inverse[:3, 3]
        _, _, _, distance = tree.find_nearest(local)
        off.append(distance)
    assert len(off) > 2000
    print(f"round trip: {max(off) / grid.voxel:.2f} voxels at most, {len(off)} vertices")
    assert max(off) <= 1.5 * grid.voxel, max(off) / grid.voxel


def test_moving_the_object_changes_values_only_and_editing_the_mesh_rebuilds():
    import bpy

    scene, monkey, _ = _monkey_scene()
    first = _converted(scene).root
    monkey.location.x += 0.5
    bpy.context.view_layer.update()
    moved = _converted(scene).root
    assert _mesh_node(moved).params["mesh"].grid is _mesh_node(first).params["mesh"].grid
    assert codegen.generate(moved).key == codegen.generate(first).key
    assert not np.array_equal(codegen.pack_params(moved), codegen.pack_params(first))
    monkey.modifiers["Remesh"].voxel_size = 0.05  # another mesh: another grid
    bpy.context.view_layer.update()
    edited = _converted(scene).root
    assert _mesh_node(edited).params["mesh"].grid is not _mesh_node(first).params["mesh"].grid


def test_an_open_mesh_warns_that_its_inside_is_a_guess():
    import bpy

    scene, monkey, shape = _monkey_scene()
    monkey.modifiers.clear()  # Suzanne's eyes are separate, open shells
    conversion = _converted(scene)
    assert any("not closed" in w and shape.name in w for w in conversion.warnings)
    bpy.ops.render.render()  # and it still renders


@pytest.mark.parametrize(
    "spoil, message",
    [
        ("nothing", "choose the object"),
        ("faces", "has no faces"),
        ("nan", "not numbers"),
    ],
)
def test_meshes_that_make_no_grid_are_errors_on_the_node(spoil, message):
    import bpy

    scene, monkey, shape = _monkey_scene()
    if spoil == "nothing":
        shape.mesh = None
    else:
        monkey.modifiers.clear()
        mesh = monkey.data
        if spoil == "faces":
            bpy.ops.object.mode_set(mode='EDIT')
            bpy.ops.mesh.select_all(action='SELECT')
            bpy.ops.mesh.delete(type='ONLY_FACE')
            bpy.ops.object.mode_set(mode='OBJECT')
        else:
            mesh.vertices[0].co = (float("nan"), 0.0, 0.0)
    with pytest.raises(TreeError, match=message):
        _converted(scene)
    with pytest.raises(RuntimeError, match=message):
        bpy.ops.render.render()
