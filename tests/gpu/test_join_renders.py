"""Scale on the real GPU path: a Join's groups in GLSL against the numpy evaluator's grid, the
Join node's multi-input socket, and renders that do not depend on how the bodies are stored
(grouped rows, inline code, or a parameter block read from the data texture)."""

import sys
from dataclasses import replace

import numpy as np
import pytest
from spheretracer.sdf_engine import codegen, evaluate, ir, joins
from spheretracer.sdf_engine.ir import node
from support import ROOT, new_scene, render_passes, save_failure

sys.path.insert(0, str(ROOT))
from bench.scenes import house_with_windows  # noqa: E402

# float32 GPU against float64 numpy, over the probe box [-1.5, 1.5]^3 (test_op_glsl's)
TOLERANCE = 1e-4 * 3.0
VIEW = {"camera_location": (0.0, -6.0, 3.0), "camera_rotation": (1.1, 0.0, 0.0)}


def bodies(n, seed=0, spread=1.2):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        sphere = node("sphere", radius=float(rng.uniform(0.08, 0.25)))
        coloured = node("material", sphere, base_color=tuple(rng.uniform(0, 1, 3)))
        out.append(node("transform", coloured, location=tuple(rng.uniform(-spread, spread, 3))))
    return out


def scene_root(mode, n=60):
    floor = node("material", node("plane", offset=-1.3), base_color=(0.5, 0.5, 0.5))
    return ir.Node("join", {"mode": mode, "k": 0.15}, (floor, *bodies(n)))


def nested_root(mode, n=60):
    """Groups inside groups: Instance on Points of a Join of bodies, beside a Join's group."""
    from spheretracer.sdf_engine import points
    from spheretracer.sdf_engine.ops.domain.transform import euler_xyz_matrix

    rng = np.random.default_rng(9)
    m = np.tile(np.eye(4), (12, 1, 1))
    for i in range(12):
        m[i, :3, :3] = euler_xyz_matrix(*rng.uniform(-3, 3, 3)) * rng.uniform(0.3, 0.6)
        m[i, :3, 3] = rng.uniform(-1.0, 1.0, 3)
    placed, _ = points.cleaned(m, rng.uniform(0, 1, (12, 3)))
    cluster = ir.Node("join", {"mode": 1, "k": 0.1}, tuple(bodies(joins.MIN_GROUP, 3, 0.6)))
    scattered = node("instance_on_points", cluster, points=placed, mode=mode, k=0.15, color=1)
    return node("union", scene_root(mode, n), scattered)


def house(rng, mode):
    """A Join of three parts, two of them with a Material of their own, under a Transform."""
    walls = node("box", half_size=tuple(rng.uniform(0.08, 0.15, 3)))
    roof = node(
        "material",
        node("transform", node("round_box", half_size=(0.16, 0.1, 0.03)), location=(0, 0, 0.15)),
        base_color=tuple(rng.uniform(0, 1, 3)),
    )
    door = node(
        "material",
        node("transform", node("sphere", radius=0.05), location=(0.12, 0, -0.05)),
        base_color=(0.2, 0.1, 0.05),
    )
    parts = ir.Node("join", {"mode": mode, "k": 0.05}, (walls, roof, door))
    return node("transform", parts, location=tuple(rng.uniform(-1.2, 1.2, 3)))


def street_root(mode, n=24):
    """Instances that hold a Join of their own: a group of houses (joins._plan)."""
    rng = np.random.default_rng(5)
    floor = node("material", node("plane", offset=-1.3), base_color=(0.5, 0.5, 0.5))
    street = ir.Node("join", {"mode": mode, "k": 0.1}, tuple(house(rng, mode) for _ in range(n)))
    return node("material", node("union", floor, street), base_color=(0.9, 0.9, 0.2))


def context_root(mode, n=24):
    """Two groups whose instances have no Material of their own, under one Material: both take
    the context's (inlined once for the two), the points' colours tinting it."""
    from spheretracer.sdf_engine import points

    rng = np.random.default_rng(7)
    plain = [
        node("transform", node("sphere", radius=0.12), location=tuple(rng.uniform(-1.2, 1.2, 3)))
        for _ in range(n)
    ]
    m = np.tile(np.eye(4), (12, 1, 1))
    m[:, :3, 3] = rng.uniform(-1.0, 1.0, (12, 3))
    placed, _ = points.cleaned(m, rng.uniform(0, 1, (12, 3)))
    box = node("box", half_size=(0.1, 0.1, 0.1))
    scattered = node("instance_on_points", box, points=placed, mode=mode, k=0.1, color=1)
    floor = node("material", node("plane", offset=-1.3), base_color=(0.5, 0.5, 0.5))
    joined = ir.Node("join", {"mode": mode, "k": 0.1}, (floor, *plain, scattered))
    return node("material", joined, base_color=(0.9, 0.6, 0.2))


def windows_root(mode, n=16):
    """Houses whose windows would each make a group: the street groups the houses instead,
    every house's windows inline in it (joins._grouped)."""
    rng = np.random.default_rng(11)
    houses = (house_with_windows(tuple(rng.uniform(-1.2, 1.2, 3)), mode=mode) for _ in range(n))
    floor = node("material", node("plane", offset=-1.3), base_color=(0.5, 0.5, 0.5))
    return ir.Node("join", {"mode": mode, "k": 0.1}, (floor, *houses))


ROOTS = {
    "windows": (windows_root, 1),
    "join": (scene_root, 1),
    "nested": (nested_root, 3),
    "houses": (street_root, 1),
    "context": (context_root, 2),
}


@pytest.mark.parametrize("nested", list(ROOTS))
@pytest.mark.parametrize("slack", [0.0, 0.3, 1e30])
@pytest.mark.parametrize("mode", [0, 1], ids=["union", "smooth"])
def test_a_groups_glsl_matches_the_numpy_grid(mode, slack, nested):
    moderngl = pytest.importorskip("moderngl")  # the standalone runner's context
    from spheretracer.sdf_engine import frame, standalone
    from spheretracer.sdf_engine.camera import Camera, Film
    from spheretracer.sdf_engine.frame import Frame, Settings, probe_points

    build, groups = ROOTS[nested]
    root = build(mode)
    assert len(joins.plan(joins.flatten(root)).groups) == groups
    box = (-1.5, -1.5, -1.5), (1.5, 1.5, 1.5)
    settings = Settings(probe_slices=4, probe_min=box[0], probe_max=box[1], probe_slack=slack)
    f = Frame(Camera(((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))), Film(64, 96))
    f = replace(f, settings=settings)
    runner = standalone.Runner()
    compiled = runner.compile(codegen.generate(root, probe=True))
    ctx = frame.frame_context(f.camera, f.film, settings)
    images, _ = runner.render(compiled, frame.pack(f), codegen.pack_params(root, ctx), 64, 96)
    gpu = images["color"]
    points = probe_points(f.film, settings).reshape(-1, 3)
    fast = evaluate.distance(root, points, ctx, accelerated=True, slack=slack).reshape(96, 64)
    brute = evaluate.distance(root, points, ctx).reshape(96, 64)
    surface = evaluate.surface(root, points, ctx)
    error = np.abs(gpu[..., 0] - fast)
    if error.max() > TOLERANCE:
        save_failure(f"join_glsl_{mode}_{slack:g}", {"gpu": gpu[..., 0], "numpy": fast})
    assert error.max() <= TOLERANCE, f"max |GLSL - numpy| = {error.max():.2e}"
    if slack > 1e29:
        assert np.abs(gpu[..., 0] - brute).max() <= TOLERANCE  # nothing stands in
    near = np.abs(brute) < 0.05  # materials only matter at surfaces
    assert near.sum() > 100
    # where two bodies tie, float32 and float64 may pick different ones: a few points
    ids, red = surface["id"].reshape(96, 64), surface["base_color"][:, 0].reshape(96, 64)
    assert (gpu[..., 1] == ids)[near].mean() >= 0.99
    assert (np.abs(gpu[..., 2] - red) < 1e-3)[near].mean() >= 0.99
    del moderngl


def _render(root, tmp_path, name, accelerate=True):
    scene = new_scene(root, size=(96, 64), **VIEW)
    scene.view_layers[0].use_pass_z = True
    scene.view_layers[0].use_pass_material_index = True
    scene.sdf.accelerate = accelerate
    return render_passes(scene, tmp_path / f"{name}.exr")


def _assert_same_picture(a, b, name):
    colour = np.abs(a["Combined"][..., :3] - b["Combined"][..., :3])
    hit_a, hit_b = a["Depth"][..., 0] < 1e9, b["Depth"][..., 0] < 1e9
    if colour.max() > 1e-4 or not np.array_equal(hit_a, hit_b):
        save_failure(name, {"a": a["Combined"], "b": b["Combined"], "diff": colour})
    assert a["Combined"][..., :3].std() > 0.05  # a lit picture with bodies, not a flat colour
    assert np.array_equal(hit_a, hit_b)
    assert colour.max() <= 1e-4  # float32 rounding of the same field
    assert np.array_equal(a["Material Index"], b["Material Index"])


@pytest.mark.parametrize("accelerate", [False, True], ids=["plain", "accelerated"])
def test_grouped_bodies_render_as_the_same_bodies_inlined(tmp_path, monkeypatch, accelerate):
    grouped = _render(scene_root(1, n=40), tmp_path, "grouped", accelerate)
    monkeypatch.setattr(joins, "MIN_GROUP", 10**9)  # every input inline, as before groups
    inline = _render(scene_root(1, n=40), tmp_path, "inline", accelerate)
    if not accelerate:  # plain tracing evaluates every instance: the very same field
        _assert_same_picture(grouped, inline, "join_grouped_vs_inline")
        return
    # Accelerated, empty cells give a smaller bound than the inlined bodies' boxes, so steps
    # differ, and with them which silhouette pixels hit at the pixel footprint (as
    # test_acceleration's on/off): measured 97% of the hits the same at 96 x 64 pixels.
    hit_a, hit_b = grouped["Depth"][..., 0] < 1e9, inline["Depth"][..., 0] < 1e9
    assert (hit_a == hit_b).mean() >= 0.98
    both = hit_a & hit_b
    assert (grouped["Material Index"][..., 0] == inline["Material Index"][..., 0])[
        both
    ].mean() >= 0.95
    colour = np.abs(grouped["Combined"][..., :3] - inline["Combined"][..., :3])
    assert np.mean(colour) < 0.02


def test_a_block_read_from_the_data_texture_renders_the_same(tmp_path, monkeypatch):
    root = node("smooth_union", *bodies(2, seed=4), k=0.3)
    root = node("union", node("difference", node("box"), node("torus")), root)
    in_block = _render(root, tmp_path, "block")
    monkeypatch.setattr(codegen.layout, "MAX_UNIFORM_SLOTS", 4)
    assert codegen.generate(root).params_in_data
    in_data = _render(root, tmp_path, "data")
    _assert_same_picture(in_block, in_data, "join_block_vs_data")


def test_the_join_nodes_links_become_its_inputs_in_order():
    import bpy
    from spheretracer.node_tree.to_ir import convert

    shapes = bodies(5)
    scene = new_scene(ir.Node("join", {"mode": 1, "k": 0.2}, tuple(shapes)))
    tree = scene.sdf.node_tree
    (join,) = [n for n in tree.nodes if getattr(n, "sdf_op", None) == "join"]
    assert join.inputs["shapes"].is_multi_input and len(join.inputs["shapes"].links) == 5
    root = convert(tree).root
    assert root.op == "join" and root.params == {"mode": 1, "k": pytest.approx(0.2)}
    assert [ir.topology(c) for c in root.inputs] == [ir.topology(s) for s in shapes]
    for converted, given in zip(root.inputs, shapes, strict=True):  # float32 sockets
        np.testing.assert_allclose(converted.params["location"], given.params["location"], 1e-6)
    del bpy


def test_a_join_with_nothing_linked_says_so_on_the_node():
    from spheretracer.node_tree.nodes import ERRORS
    from spheretracer.node_tree.to_ir import TreeError, convert

    scene = new_scene(ir.Node("join", {"mode": 0}, (node("sphere"),)))
    tree = scene.sdf.node_tree
    (join,) = [n for n in tree.nodes if getattr(n, "sdf_op", None) == "join"]
    for link in list(join.inputs["shapes"].links):
        tree.links.remove(link)
    with pytest.raises(TreeError, match="has nothing linked into it"):
        convert(tree)
    assert ERRORS[(tree.name, join.name)] == "has nothing linked into it"


def test_bodies_chained_in_the_node_editor_render_each_with_its_material(tmp_path):
    # why 128: Blender's own node creation grows with the tree (about 8 ms a node here at
    # 3,000 nodes), so 1,024 bodies are drawn from the IR below instead
    shapes = bodies(128, seed=5, spread=1.5)
    root = node("union", node("plane", offset=-1.6), shapes[0])
    for s in shapes[1:]:
        root = node("union", root, s)  # chained, as an artist links them
    passes = _render(root, tmp_path, "chained")
    hit = passes["Depth"][..., 0] < 1e9
    assert hit.mean() > 0.5 and passes["Combined"][..., :3].std() > 0.05
    assert len(np.unique(passes["Material Index"][hit])) > 60  # each body its own material


def test_a_thousand_and_twenty_four_bodies_draw_from_one_small_program():
    pytest.importorskip("moderngl")
    from spheretracer.sdf_engine import frame, standalone
    from spheretracer.sdf_engine.camera import Camera, Film
    from spheretracer.sdf_engine.frame import Frame, Light

    shapes = bodies(1024, seed=6, spread=1.5)
    root = node("union", node("plane", offset=-1.6), shapes[0])
    for s in shapes[1:]:
        root = node("union", root, s)
    program = codegen.generate(root)
    assert program.scene.count("\n") < 200
    m = ((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, -1.0, -6.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    sun = Light('SUN', (1.0, 1.0, 1.0), 3.0, direction=(0.3, 0.5, -0.8), size=0.1)
    f = Frame(Camera(m), Film(96, 64), lights=(sun,), step_scale=1.0 / ir.lipschitz(root))
    ctx = frame.frame_context(f.camera, f.film, f.settings)
    runner = standalone.Runner()
    images, _ = runner.render(
        runner.compile(program), frame.pack(f), codegen.pack_params(root, ctx), 96, 64, ("aux",)
    )
    aux = images["aux"]  # depth, steps, material index, hit
    hit = aux[..., 3] > 0.5
    assert hit.mean() > 0.5
    # each body its own material: 184 of them in view at 96 x 64 (the others hidden)
    assert len(np.unique(aux[..., 2][hit])) > 150 and aux[..., 2].max() > 1000
