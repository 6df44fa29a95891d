"""Instance on Points without Blender: the points are checked once (sdf_engine/points.py),
they are values (no new program when they move or their number changes), and the grid's field
equals the brute-force field of every instance near the surfaces."""

import numpy as np
import pytest
from spheretracer.sdf_engine import codegen, evaluate, joins, points
from spheretracer.sdf_engine.ir import node
from spheretracer.sdf_engine.ops.domain.transform import euler_xyz_matrix


def placed(n, seed=0, spread=2.0, colors=False):
    """n random affine maps (rotation, non-uniform scale, location) as points."""
    rng = np.random.default_rng(seed)
    m = np.tile(np.eye(4), (n, 1, 1))
    for i in range(n):
        m[i, :3, :3] = euler_xyz_matrix(*rng.uniform(-3, 3, 3)) * rng.uniform(0.3, 1.5, 3)
        m[i, :3, 3] = rng.uniform(-spread, spread, 3)
    found, notes = points.cleaned(m, rng.uniform(0, 1, (n, 3)) if colors else None)
    assert not notes
    return found


def instanced(p, mode=1, color=0, shape=None):
    shape = shape or node("material", node("box", half_size=(0.2, 0.1, 0.3)), base_color=(1, 1, 1))
    return node("instance_on_points", shape, points=p, mode=mode, k=0.1, color=color)


def test_points_that_cannot_be_drawn_are_left_out_and_said():
    m = np.tile(np.eye(4), (5, 1, 1))
    m[1, 0, 3] = np.nan
    m[2, 1, 3] = 1e20
    m[3, :3, :3] = 0.0  # scaled to nothing
    colors = np.ones((5, 3))
    colors[4, 0] = np.inf
    kept, notes = points.cleaned(m, colors)
    assert len(kept) == 2
    text = " ".join(notes)
    for said in ("not numbers", "beyond", "scale of zero", "colour that is not a number"):
        assert said in text
    assert np.isfinite(kept.colors).all()


def test_moving_points_or_changing_their_number_keeps_the_program():
    a = codegen.generate(instanced(placed(10)))
    b = codegen.generate(instanced(placed(1000, seed=2)))
    assert a.source == b.source and a.key == b.key
    assert codegen.generate(instanced(placed(10), color=1)).key != a.key  # a menu is topology


@pytest.mark.parametrize("mode", [0, 1])
def test_the_grid_field_of_points_equals_every_instance_near_the_surfaces(mode):
    root = node("union", node("plane", offset=-3.0), instanced(placed(60), mode=mode))
    rng = np.random.default_rng(4)
    near = rng.uniform(-3, 3, (20000, 3))
    brute = evaluate.distance(root, near)
    fast = evaluate.distance(root, near, accelerated=True)
    assert np.all(fast <= brute + 1e-12)
    close = np.abs(brute) < 0.05
    assert close.sum() > 200
    np.testing.assert_allclose(fast[close], brute[close], atol=1e-12)


def test_instances_are_the_shape_moved_by_each_points_map():
    p = placed(3)
    shape = node("torus")
    root = instanced(p, mode=0, shape=shape)
    x = np.random.default_rng(5).uniform(-3, 3, (500, 3))
    one_by_one = []
    for m in p.matrices:
        inverse = np.linalg.inv(m)
        local = x @ inverse[:3, :3].T + inverse[:3, 3]
        smallest = np.linalg.svd(m[:3, :3], compute_uv=False)[-1]
        one_by_one.append(evaluate.distance(shape, local) * smallest)
    np.testing.assert_allclose(evaluate.distance(root, x), np.min(one_by_one, axis=0), atol=1e-12)


def test_the_instance_field_stays_one_lipschitz():
    root = instanced(placed(20), mode=1)
    rng = np.random.default_rng(6)
    x = rng.uniform(-3, 3, (3000, 3))
    y = x + rng.normal(0, 0.05, x.shape)
    slope = np.abs(evaluate.distance(root, x) - evaluate.distance(root, y))
    assert np.all(slope <= np.linalg.norm(x - y, axis=1) + 1e-9)


def test_point_colours_multiply_the_base_colour():
    p = placed(5, colors=True)
    root = instanced(p, mode=0, color=1)
    centres = p.matrices[:, :3, 3]
    surface = evaluate.surface(root, centres)  # inside each box, its own instance is nearest
    np.testing.assert_allclose(surface["base_color"], p.colors, atol=1e-12)


def test_a_hundred_thousand_points_pack_into_the_data_texture():
    p = placed(100_000, spread=50.0)
    root = node("union", node("plane"), instanced(p))
    packed = codegen.pack_params(root)
    assert np.isfinite(packed).all()
    codegen.data_texture(packed)
    (group,) = joins.plan(joins.flatten(root)).groups
    assert group.count == 100_000


def test_no_points_is_an_empty_body():
    root = node("union", node("sphere"), instanced(points.EMPTY))
    x = np.random.default_rng(7).uniform(-2, 2, (100, 3))
    np.testing.assert_allclose(evaluate.distance(root, x), evaluate.distance(node("sphere"), x))
    np.testing.assert_allclose(
        evaluate.distance(root, x, accelerated=True), evaluate.distance(node("sphere"), x)
    )
    assert np.isfinite(codegen.pack_params(root)).all()


def test_points_survive_the_json_form_of_the_ir():
    import json

    from spheretracer.sdf_engine import ir

    root = instanced(placed(4, colors=True), color=1)
    again = ir.from_dict(json.loads(json.dumps(ir.to_dict(root))))
    back = again.params["points"]
    np.testing.assert_allclose(back.matrices, root.params["points"].matrices)
    np.testing.assert_allclose(back.colors, root.params["points"].colors)
