"""Bake to Mesh and Bake to Volume through Blender's operators, sampled by the GPU probe: the
meshes lie on the numpy evaluator's surface and are closed, their colours and material slots
are the Material nodes', the .vdb is a level set that Blender loads as a Volume object, and
bad input is a clear report (and leaves the file as it was)."""

import sys

import numpy as np
import pytest
from spheretracer.sdf_engine import bake, evaluate
from spheretracer.sdf_engine.ir import node
from support import ROOT, new_scene, render_passes, silhouette_iou

RED, BLUE = (0.8, 0.2, 0.1), (0.1, 0.3, 0.9)


def _baked(root, **props):
    """Bakes `root` in a fresh scene; -> (scene, the new mesh object)."""
    import bpy

    scene = new_scene(root)
    before = set(bpy.data.objects)
    assert bpy.ops.spheretracer.bake_mesh(**props) == {'FINISHED'}
    (obj,) = set(bpy.data.objects) - before
    return scene, obj


def _arrays(mesh):
    vertices = np.zeros(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("co", vertices)
    loops = np.zeros(len(mesh.loops), np.int32)
    mesh.loops.foreach_get("vertex_index", loops)
    starts = np.zeros(len(mesh.polygons), np.int32)
    totals = np.zeros(len(mesh.polygons), np.int32)
    mesh.polygons.foreach_get("loop_start", starts)
    mesh.polygons.foreach_get("loop_total", totals)
    return vertices.reshape(-1, 3).astype(np.float64), loops, starts, totals


def _edges_shared_twice(loops, starts, totals) -> bool:
    nxt = np.arange(len(loops)) + 1
    last = starts + totals - 1
    nxt[last] = starts  # each face's last loop closes onto its first
    edges = np.sort(np.stack([loops, loops[nxt]], axis=1), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return bool(np.all(counts == 2))


def _volume(vertices, loops, starts, totals) -> float:
    total = 0.0
    for k in range(1, totals.max() - 1):  # fan triangles (0, k, k + 1) of faces with > k + 1
        has = totals > k + 1
        a, b, c = (vertices[loops[starts[has] + j]] for j in (0, k, k + 1))
        total += np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0
    return total


@pytest.mark.parametrize(
    "shape, voxel",
    [
        (node("sphere", radius=1.0), 0.04),
        (node("box", half_size=(0.8, 0.5, 0.3)), 0.04),
        (node("menger", half_size=1.0, iterations=3), 1.0 / 54),
    ],
    ids=["sphere", "box", "menger3"],
)
def test_a_baked_mesh_lies_on_the_surface_and_is_closed(shape, voxel):
    root = node("material", shape, base_color=RED)
    _, obj = _baked(root, voxel_size=voxel)
    vertices, loops, starts, totals = _arrays(obj.data)
    distance = np.abs(evaluate.distance(root, vertices))
    assert len(vertices) > 500
    assert distance.max() <= voxel, f"a vertex {distance.max() / voxel:.2f} voxels off"
    assert _edges_shared_twice(loops, starts, totals)
    if shape.op == "sphere":
        assert abs(_volume(vertices, loops, starts, totals) / (4.0 / 3.0 * np.pi) - 1) < 0.01
    colors = np.zeros(len(vertices) * 4, np.float32)
    obj.data.color_attributes["Color"].data.foreach_get("color", colors)
    assert np.allclose(colors.reshape(-1, 4)[:, :3], RED, atol=1e-5)


def test_faces_get_the_material_slot_of_their_body_and_vertices_its_colour():
    left = node("material", node("sphere", radius=0.6), base_color=RED, roughness=0.2)
    right = node(
        "material",
        node("transform", node("box", half_size=(0.4, 0.4, 0.4)), location=(1.2, 0.0, 0.0)),
        base_color=BLUE,
        metallic=1.0,
    )
    _, obj = _baked(node("union", left, right), voxel_size=0.04)
    mesh = obj.data
    vertices, loops, starts, totals = _arrays(mesh)
    index = np.zeros(len(mesh.polygons), np.int32)
    mesh.polygons.foreach_get("material_index", index)
    centres = np.add.reduceat(vertices[loops], starts) / totals[:, None]
    assert len(mesh.materials) == 3  # the default, then one a Material node (IndexMA order)
    on_box = centres[:, 0] > 0.85
    assert np.all(index[on_box] == 2) and np.all(index[centres[:, 0] < 0.4] == 1)
    colors = np.zeros(len(vertices) * 4, np.float32)
    mesh.color_attributes["Color"].data.foreach_get("color", colors)
    colors = colors.reshape(-1, 4)[:, :3]
    assert np.allclose(colors[vertices[:, 0] > 0.85], BLUE, atol=1e-5)
    assert np.allclose(colors[vertices[:, 0] < 0.4], RED, atol=1e-5)
    bsdf = mesh.materials[2].node_tree.nodes["Principled BSDF"]
    assert bsdf.inputs["Metallic"].default_value == pytest.approx(1.0)
    assert bsdf.inputs["Base Color"].is_linked  # from the "Color" attribute


def test_cycles_renders_the_baked_mesh_with_the_silhouette_of_the_sdf_render(tmp_path):
    root = node(
        "smooth_union",
        node("sphere", radius=0.7),
        node("transform", node("torus", major_radius=0.8, minor_radius=0.2), rotation=(1.2, 0, 0)),
        k=0.2,
    )
    scene, obj = _baked(root, voxel_size=0.02)
    scene.render.resolution_x = scene.render.resolution_y = 256
    iou, _ = silhouette_iou(scene, tmp_path, "bake_silhouette", hide=obj)
    assert iou >= 0.98, iou


def test_the_active_node_bakes_its_subtree_only():
    import bpy

    root = node(
        "union",
        node("sphere", radius=0.5),
        node("transform", node("box", half_size=(0.3, 0.3, 0.3)), location=(2.0, 0.0, 0.0)),
    )
    scene = new_scene(root)
    tree = scene.sdf.node_tree
    box = next(n for n in tree.nodes if getattr(n, "sdf_op", "") == "transform")
    tree.nodes.active = box
    assert bpy.ops.spheretracer.bake_mesh(source='NODE', voxel_size=0.05) == {'FINISHED'}
    vertices = _arrays(bpy.context.active_object.data)[0]
    assert np.all(vertices[:, 0] > 1.6)


def test_a_volume_bake_writes_a_level_set_that_blender_loads(tmp_path):
    import bpy

    vdb = bake.openvdb_module()
    new_scene(node("sphere", radius=0.8))
    path = tmp_path / "ball.vdb"
    result = bpy.ops.spheretracer.bake_volume(voxel_size=0.05, filepath=str(path))
    assert result == {'FINISHED'}
    (grid,) = vdb.readAll(str(path))[0]
    assert grid.gridClass == vdb.GridClass.LEVEL_SET and grid.name == "distance"
    accessor = grid.getConstAccessor()
    # voxel (i, j, k) sits at origin + ijk h: the one nearest the centre reads about -0.8
    origin = np.asarray(grid.transform.indexToWorld((0, 0, 0)))
    centre = tuple(int(round(v)) for v in -origin / 0.05)
    inside, _ = accessor.probeValue(centre)
    assert inside == pytest.approx(-3 * 0.05)  # clamped to the band, and negative inside
    volume = bpy.data.volumes[-1]
    volume.grids.load()
    assert [g.name for g in volume.grids] == ["distance"]
    assert any(o.data == volume for o in bpy.data.objects if o.type == 'VOLUME')


def test_a_frame_range_writes_a_numbered_sequence(tmp_path):
    import bpy

    root = node("transform", node("sphere", radius=0.4), location=(0.0, 0.0, 0.0))
    scene = new_scene(root)
    scene.frame_start, scene.frame_end = 1, 2
    path = tmp_path / "seq.vdb"
    result = bpy.ops.spheretracer.bake_volume(
        voxel_size=0.05, filepath=str(path), use_frame_range=True
    )
    assert result == {'FINISHED'}
    assert (tmp_path / "seq_0001.vdb").exists() and (tmp_path / "seq_0002.vdb").exists()
    volume = bpy.data.volumes[-1]
    assert volume.is_sequence and volume.frame_duration == 2


def _refused(root, match, **props):
    import bpy

    scene = new_scene(root)
    objects = len(bpy.data.objects)
    with pytest.raises(RuntimeError, match=match):
        bpy.ops.spheretracer.bake_mesh(**props)
    assert len(bpy.data.objects) == objects  # nothing added
    return scene


def test_an_unbounded_field_needs_a_box_or_bakes_the_camera_view():
    import bpy

    scene = new_scene(node("plane", normal=(0.0, 1.0, 0.0), offset=-2.0))
    assert bpy.ops.spheretracer.bake_mesh(voxel_size=0.2) == {'FINISHED'}  # with a warning
    vertices = _arrays(bpy.context.active_object.data)[0]
    # the plane y = -2 in view (the camera at y = -6 looks along +y), the solid below it
    # closed where the box cuts it
    on_plane = vertices[np.abs(vertices[:, 1] + 2.0) < 1e-3]
    assert np.ptp(on_plane[:, 0]) > 3.0 and np.all(np.abs(vertices[:, 0]) < 12.0)
    assert vertices[:, 1].max() < -2.0 + 0.2  # (the cut closes within a voxel)
    bpy.data.objects.remove(scene.camera)
    with pytest.raises(RuntimeError, match="unbounded"):
        bpy.ops.spheretracer.bake_mesh(voxel_size=0.1)
    assert bpy.ops.spheretracer.bake_mesh(
        voxel_size=0.1, use_box=True, box_min=(-1, -3, -1), box_max=(1, -1, 1)
    ) == {'FINISHED'}
    vertices = _arrays(bpy.context.active_object.data)[0]
    assert np.any(np.abs(vertices[:, 1] + 2.0) < 1e-3)
    assert vertices[:, [0, 2]].min() >= -1.1 and vertices[:, [0, 2]].max() <= 1.1


def test_a_bake_beyond_the_memory_limit_is_refused_with_its_estimate():
    _refused(node("sphere"), r"would need about [\d.]+ GiB", voxel_size=1e-4, memory_limit=0.5)


def test_an_empty_tree_is_refused():
    import bpy

    scene = new_scene(node("sphere"))
    tree = scene.sdf.node_tree
    for link in list(tree.links):
        tree.links.remove(link)
    with pytest.raises(RuntimeError, match="not connected"):
        bpy.ops.spheretracer.bake_mesh(voxel_size=0.1)


def test_a_render_says_which_objects_it_does_not_draw(tmp_path, capfd):
    import bpy

    scene = new_scene(node("sphere"))
    bpy.ops.mesh.primitive_cube_add()
    render_passes(scene, tmp_path / "r.exr")
    out = capfd.readouterr().out
    assert "1 mesh, curve, text or volume object(s) are not drawn" in out and '"Cube"' in out


def test_a_baked_body_keeps_its_blender_material_and_cycles_renders_it_as_the_engine(tmp_path):
    """A body textured by a Blender material (Noise in Generated through a Color Ramp, and an
    image on its UV): the baked mesh takes the material itself, with the texture space and UV
    map the engine shaded it with, and Cycles renders it as the engine path traces the body."""
    import bpy

    sys.path.insert(0, str(ROOT))
    from bench import light_scenes

    root = node("material", node("box", half_size=(0.9, 0.6, 0.5)))
    scene = new_scene(root, size=(64, 48), camera_location=(2.2, -3.2, 2.0),
                      camera_rotation=(1.05, 0.0, 0.6))  # fmt: skip
    material = bpy.data.materials.new("Rock")
    if material.node_tree is None:
        material.use_nodes = True
    t = material.node_tree
    bsdf = next(n for n in t.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
    coords = t.nodes.new("ShaderNodeTexCoord")
    noise, ramp = t.nodes.new("ShaderNodeTexNoise"), t.nodes.new("ShaderNodeValToRGB")
    noise.inputs["Scale"].default_value = 2.5
    t.links.new(coords.outputs["Generated"], noise.inputs["Vector"])
    t.links.new(noise.outputs["Fac"], ramp.inputs["Fac"])
    ramp.color_ramp.elements[0].color = (0.7, 0.2, 0.05, 1.0)
    image = bpy.data.images.new("Stripes", 8, 1)
    stripes = np.ones((1, 8, 4), np.float32)
    stripes[0, ::2, :3] = 0.2
    image.pixels.foreach_set(stripes.ravel())
    texture = t.nodes.new("ShaderNodeTexImage")  # (its Vector unlinked: the UV map)
    texture.image, texture.interpolation = image, 'Closest'
    mix = t.nodes.new("ShaderNodeMix")
    mix.data_type, mix.blend_type = 'RGBA', 'MULTIPLY'
    mix.inputs["Factor"].default_value = 1.0
    t.links.new(ramp.outputs["Color"], mix.inputs[6])
    t.links.new(texture.outputs["Color"], mix.inputs[7])
    t.links.new(mix.outputs[2], bsdf.inputs["Base Color"])
    next(
        n for n in scene.sdf.node_tree.nodes if n.bl_idname == "SDFNodeMaterial"
    ).blender_material = material
    before = set(bpy.data.objects)
    assert bpy.ops.spheretracer.bake_mesh(voxel_size=0.01) == {'FINISHED'}
    (baked,) = set(bpy.data.objects) - before
    assert baked.data.materials[1] == material, "the material itself, not a copy"
    assert tuple(baked.data.texspace_size) == pytest.approx((0.9, 0.6, 0.5), abs=1e-3)
    scene.sdf.integrator, scene.sdf.samples = 'PATH', 256
    scene.sdf.texture_filter = False
    baked.hide_render = True
    ours = render_passes(scene, tmp_path / "ours.exr")["Combined"]
    baked.hide_render = False
    light_scenes.use_cycles(scene, 256)
    theirs = render_passes(scene, tmp_path / "cycles.exr")["Combined"]
    assert np.ptp(theirs[..., 0]) > 0.1  # (textured, not flat)
    psnr = light_scenes.psnr(ours, theirs)
    assert psnr >= 30.0, psnr
