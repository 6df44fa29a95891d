"""Distance fields: exact primitives measure the true Euclidean distance, and every op keeps
|f(x) - f(y)| <= L |x - y| for its declared Lipschitz factor L."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from spheretracer.sdf_engine import evaluate, ir, registry
from spheretracer.sdf_engine.ir import node
from spheretracer.sdf_engine.registry import Kind
from support import random_params

EXACT_PRIMITIVES = [o for o in registry.all_ops() if o.kind is Kind.PRIMITIVE and o.exact]


def _surface_samples(root, n=400_000, seed=3):
    """Points on the zero set: random rays bisected across sign changes (brute force)."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(-1.2, 1.2, size=(n, 3))
    b = rng.uniform(-1.2, 1.2, size=(n, 3))
    da, db = evaluate.distance(root, a), evaluate.distance(root, b)
    keep = np.sign(da) != np.sign(db)
    a, b, da = a[keep], b[keep], da[keep]
    for _ in range(40):
        m = 0.5 * (a + b)
        dm = evaluate.distance(root, m)
        left = np.sign(dm) == np.sign(da)
        a = np.where(left[:, None], m, a)
        da = np.where(left, dm, da)
        b = np.where(left[:, None], b, m)
    return 0.5 * (a + b)


@pytest.mark.parametrize("op", EXACT_PRIMITIVES, ids=lambda o: o.id)
def test_exact_primitives_equal_the_distance_to_sampled_surface_points(op):
    root = node(op.id)
    surface = _surface_samples(root)
    assert len(surface) > 5000
    rng = np.random.default_rng(7)
    queries = rng.uniform(-1.0, 1.0, size=(60, 3))
    d = evaluate.distance(root, queries)
    outside = d > 0.05
    nearest = np.min(np.linalg.norm(queries[outside, None] - surface[None], axis=-1), axis=1)
    # Surface sampling leaves gaps of about 0.01; the exact distance can only be smaller.
    assert np.all(d[outside] <= nearest + 1e-6)
    assert np.all(nearest - d[outside] < 0.03)


# Small children, so that repetition ops see them fit in one cell.
CHILDREN = (
    node("sphere", radius=0.2),
    node("transform", node("box", half_size=(0.1, 0.2, 0.15)), location=(0.05, 0.0, 0.0)),
)
SHAPE_OPS = [o for o in registry.all_ops() if o.kind is not Kind.INPUT]


@pytest.mark.parametrize("op", SHAPE_OPS, ids=lambda o: o.id)
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_every_op_is_lipschitz_with_its_declared_factor(op, data):
    root = ir.Node(op.id, random_params(op, data.draw), CHILDREN[: len(op.inputs)])
    radius = op.bound_region(root.params) if op.bound_region else 2.0
    unit = st.floats(-1, 1, allow_nan=False)
    x = np.array([data.draw(st.tuples(unit, unit, unit)) for _ in range(16)]) * radius / np.sqrt(3)
    step = np.array([data.draw(st.tuples(unit, unit, unit)) for _ in range(16)]) * 0.1
    y = x + step * min(radius, 1.0)
    y *= np.minimum(1.0, radius / np.maximum(np.linalg.norm(y, axis=-1), 1e-12))[:, None]
    fx, fy = evaluate.distance(root, x), evaluate.distance(root, y)
    bound = ir.lipschitz(root) * np.linalg.norm(x - y, axis=-1) + op.lipschitz_tolerance
    assert np.all(np.abs(fx - fy) <= bound + 1e-9)  # float64 round-off only


def _all_neighbours(op_id, p, params):
    """The points of all eight neighbour cells, each axis's bit set or not (the definition)."""
    s = np.maximum(np.asarray(params["spacing"], dtype=np.float64), 1e-6)
    for bits in np.ndindex(2, 2, 2):
        if op_id == "repeat":
            on = (np.asarray(params["spacing"]) >= 1e-6).astype(np.float64)
            yield p - params["spacing"] * (np.floor(p / s) + bits) * on
        else:
            n = np.array([params["count_x"], params["count_y"], params["count_z"]], float)
            half = 0.5 * (n - 1.0)
            cell = np.clip(np.floor(p / s + half) + bits, 0.0, n - 1.0)
            yield p - np.asarray(params["spacing"]) * (cell - half)


@pytest.mark.parametrize(
    "repeat",
    [
        node("repeat", node("sphere", radius=0.4), spacing=(1.5, 0.0, 0.0)),
        node("repeat", node("sphere", radius=0.4), spacing=(1.5, 0.0, 1.2)),
        node("repeat", node("sphere", radius=0.4), spacing=(1.5, 1.1, 1.2)),
        # float32's 1e-6 is just under float64's: the packed spacing and count must agree
        node("repeat", node("sphere", radius=0.4), spacing=(float(np.float32(1e-6)), 2.0, 0.0)),
        node("repeat_limited", node("sphere", radius=0.4), count_x=3, count_y=1, count_z=2),
    ],
    ids=["one_axis", "two_axes", "three_axes", "tiny", "limited"],
)
def test_a_repetition_needs_only_the_copies_of_its_repeating_axes(repeat):
    # Numbered over the repeating axes, 2^k copies give the union all eight neighbours give.
    op = repeat.definition
    packed = op.packed(repeat.params)
    needed = int(packed[op.copies_arg])
    assert needed == 2 ** sum(1 for q in _all_neighbours_axes(repeat))
    p = np.random.default_rng(5).uniform(-4.0, 4.0, size=(20_000, 3))
    child = repeat.inputs[0]
    full = [evaluate.distance(child, q) for q in _all_neighbours(repeat.op, p, repeat.params)]
    np.testing.assert_allclose(evaluate.distance(repeat, p), np.min(full, axis=0), atol=1e-12)


def _all_neighbours_axes(repeat):
    if repeat.op == "repeat":
        return [v for v in repeat.params["spacing"] if v >= 1e-6]
    return [c for c in (repeat.params[f"count_{a}"] for a in "xyz") if c > 1]
