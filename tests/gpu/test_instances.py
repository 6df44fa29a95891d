"""Instance on Points through Blender: the points of a mesh, an instancer or a particle system
read from the evaluated depsgraph, renders that equal the same bodies placed one by one, and
the node's errors and warnings for points that are missing or broken."""

import numpy as np
import pytest
from spheretracer.sdf_engine import ir
from spheretracer.sdf_engine.ir import node
from support import new_scene, render_passes, save_failure

VIEW = {"camera_location": (0.0, -6.0, 3.0), "camera_rotation": (1.1, 0.0, 0.0)}
SPOTS = [(-1.0, 0.0, 0.0), (0.2, 0.5, 0.3), (1.1, -0.4, -0.2), (0.0, 1.0, 0.6)]


def _mesh(name, vertices, colors=None):
    import bpy

    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([tuple(v) for v in vertices], [], [])
    if colors is not None:
        attribute = mesh.color_attributes.new("Col", 'FLOAT_COLOR', 'POINT')
        attribute.data.foreach_set("color", np.c_[colors, np.ones(len(colors))].ravel())
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def _ball():
    return node("material", node("sphere", radius=0.35), base_color=(0.9, 0.4, 0.2))


def _instanced_scene(obj_of_scene, **params):
    """A scene whose tree is Instance on Points of a ball over a floor; the node's object is
    set by `obj_of_scene(scene)`. -> (scene, the Instance on Points node)."""
    root = node(
        "union",
        node("plane", offset=-1.0),
        node("instance_on_points", _ball(), mode=1, k=0.2, **params),
    )
    scene = new_scene(root, size=(96, 64), **VIEW)
    (placer,) = [
        n for n in scene.sdf.node_tree.nodes if getattr(n, "sdf_op", "") == "instance_on_points"
    ]
    placer.points = obj_of_scene(scene)
    return scene, placer


def _passes(scene, path):
    scene.view_layers[0].use_pass_z = True
    scene.view_layers[0].use_pass_material_index = True
    scene.sdf.accelerate = False  # plain tracing: the same field, the same steps
    return render_passes(scene, path)


def test_instances_on_a_meshs_vertices_render_as_the_bodies_placed_one_by_one(tmp_path):
    scene, _ = _instanced_scene(lambda s: _mesh("Spots", SPOTS))
    instanced = _passes(scene, tmp_path / "instanced.exr")
    placed = [node("transform", _ball(), location=spot) for spot in SPOTS]
    one_by_one = node(
        "union",
        node("plane", offset=-1.0),
        ir.Node("join", {"mode": 1, "k": 0.2}, tuple(placed)),
    )
    reference = _passes(new_scene(one_by_one, size=(96, 64), **VIEW), tmp_path / "placed.exr")
    colour = np.abs(instanced["Combined"][..., :3] - reference["Combined"][..., :3])
    if colour.max() > 1e-4:
        save_failure("instances_vs_placed", {"a": instanced["Combined"], "diff": colour})
    assert instanced["Combined"][..., :3].std() > 0.05
    assert colour.max() <= 1e-4  # float32 rounding: the same field either way
    hit = instanced["Depth"][..., 0] < 1e9
    np.testing.assert_array_equal(hit, reference["Depth"][..., 0] < 1e9)


def _converted(scene):
    import bpy
    from spheretracer.node_tree.to_ir import convert
    from spheretracer.sdf_engine.blender.extract import scene_context_of

    depsgraph = bpy.context.evaluated_depsgraph_get()
    return convert(scene.sdf.node_tree, scene_context_of(depsgraph))


def _placed_points(conversion):
    return next(n for n in ir.walk(conversion.root) if n.op == "instance_on_points").params[
        "points"
    ]


def test_moving_a_vertex_changes_values_not_the_program():
    import bpy

    scene, _ = _instanced_scene(lambda s: _mesh("Spots", SPOTS))
    before = _converted(scene)
    mesh = bpy.data.objects["Spots"].data
    mesh.vertices[0].co = (3.0, 0.0, 0.0)
    mesh.update()
    after = _converted(scene)
    assert ir.topology_key(after.root) == ir.topology_key(before.root)
    moved = _placed_points(after).matrices[:, :3, 3]
    assert moved[0].tolist() == [3.0, 0.0, 0.0] and len(moved) == len(SPOTS)


def test_an_instancers_instances_and_their_colours_are_the_points():
    import bpy

    def instancer(scene):
        parent = _mesh("Parent", SPOTS)
        child = _mesh("Child", [(0.0, 0.0, 0.0)])
        child.parent = parent
        parent.instance_type = 'VERTS'
        return parent

    scene, _ = _instanced_scene(instancer)
    points = _placed_points(_converted(scene))
    assert len(points) == len(SPOTS)
    found = sorted(map(tuple, np.round(points.matrices[:, :3, 3], 6)))
    assert found == sorted(SPOTS)
    colours = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    _mesh("Coloured", SPOTS, colours)
    scene.sdf.node_tree.nodes["Instance on Points"].points = bpy.data.objects["Coloured"]
    np.testing.assert_allclose(_placed_points(_converted(scene)).colors, colours, atol=1e-6)


def test_a_particle_systems_live_particles_are_the_points():
    import bpy

    def emitter(scene):
        bpy.ops.mesh.primitive_plane_add(size=2.0)
        obj = bpy.context.active_object
        system = obj.modifiers.new("Particles", 'PARTICLE_SYSTEM').particle_system
        system.settings.count = 50
        system.settings.frame_start = system.settings.frame_end = 1
        system.settings.lifetime = 100
        system.settings.normal_factor = 0.0
        return obj

    scene, _ = _instanced_scene(emitter)
    scene.frame_set(2)
    points = _placed_points(_converted(scene))
    assert len(points) == 50
    z = points.matrices[:, 2, 3]
    assert np.all(np.abs(points.matrices[:, :2, 3]) <= 1.0 + 1e-6) and np.ptp(z) < 0.5


def test_broken_points_are_left_out_with_a_warning_and_no_object_is_an_error():
    from spheretracer.node_tree.nodes import ERRORS
    from spheretracer.node_tree.to_ir import TreeError

    spots = [*SPOTS, (float("nan"), 0.0, 0.0)]
    scene, placer = _instanced_scene(lambda s: _mesh("Broken", spots))
    conversion = _converted(scene)
    assert len(_placed_points(conversion)) == len(SPOTS)
    assert any("1 points have" in w and placer.name in w for w in conversion.warnings)
    placer.points = _mesh("Empty", [])
    assert any("has no points" in w for w in _converted(scene).warnings)
    placer.points = None
    with pytest.raises(TreeError, match="choose the object"):
        _converted(scene)
    assert "choose the object" in ERRORS[(scene.sdf.node_tree.name, placer.name)]


def test_an_object_without_points_is_an_error_on_the_node():
    import bpy
    from spheretracer.node_tree.to_ir import TreeError

    def text(scene):
        obj = bpy.data.objects.new("Words", bpy.data.curves.new("Words", 'FONT'))
        scene.collection.objects.link(obj)
        return obj

    scene, _ = _instanced_scene(text)
    with pytest.raises(TreeError, match="has no points"):
        _converted(scene)


def test_a_geometry_nodes_instancers_instances_are_the_points():
    import bpy

    def instancer(scene):
        obj = _mesh("Scatter", SPOTS)
        tree = bpy.data.node_groups.new("Scatter", 'GeometryNodeTree')
        tree.interface.new_socket("Geometry", in_out='INPUT', socket_type='NodeSocketGeometry')
        tree.interface.new_socket("Geometry", in_out='OUTPUT', socket_type='NodeSocketGeometry')
        given, result = tree.nodes.new('NodeGroupInput'), tree.nodes.new('NodeGroupOutput')
        place = tree.nodes.new('GeometryNodeInstanceOnPoints')
        place.inputs['Scale'].default_value = (0.5, 0.5, 0.5)
        tree.links.new(given.outputs[0], place.inputs['Points'])
        tree.links.new(tree.nodes.new('GeometryNodeMeshCube').outputs[0], place.inputs['Instance'])
        tree.links.new(place.outputs[0], result.inputs[0])
        obj.modifiers.new("Scatter", 'NODES').node_group = tree
        return obj

    scene, _ = _instanced_scene(instancer)
    points = _placed_points(_converted(scene))
    assert len(points) == len(SPOTS)
    assert sorted(map(tuple, np.round(points.matrices[:, :3, 3], 6))) == sorted(SPOTS)
    np.testing.assert_allclose(points.singular, 0.5, atol=1e-6)  # each point's scale
