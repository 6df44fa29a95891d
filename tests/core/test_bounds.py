"""Bounding volumes (bounds.py): every op's declared box and rate hold, f(x) >= c dist(x, box)
outside the box, for random parameters, children and points; and the tested subtrees are the
ones the codegen skips."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from spheretracer.sdf_engine import bounds, evaluate, ir, registry
from spheretracer.sdf_engine.ir import node
from spheretracer.sdf_engine.registry import FrameContext, Kind
from support import random_params

BOUNDED = [o for o in registry.all_ops() if o.bound is not None]


def _box_distance(b: bounds.Bound, p: np.ndarray) -> np.ndarray:
    q = np.maximum(np.asarray(b.lo) - p, p - np.asarray(b.hi))
    return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)


def _child(draw):
    """A small body somewhere near the origin: a sphere or a rotated box."""
    where = draw(st.tuples(*[st.floats(-0.6, 0.6)] * 3))
    if draw(st.booleans()):
        body = node("sphere", radius=draw(st.floats(0.05, 0.4)))
    else:
        body = node("box", half_size=draw(st.tuples(*[st.floats(0.05, 0.4)] * 3)))
    return node("transform", body, location=where, rotation=draw(st.tuples(*[st.floats(0, 3)] * 3)))


def test_every_shape_op_but_the_unbounded_ones_declares_a_bound():
    unbounded = {o.id for o in registry.all_ops() if o.kind is not Kind.INPUT} - {
        o.id for o in BOUNDED
    }
    # Escape-time fractals whose extent has no simple closed form stay unbounded (safe).
    assert unbounded == {"material", "mandelbox", "sierpinski"}


@pytest.mark.parametrize("op", BOUNDED, ids=lambda o: o.id)
@settings(max_examples=30, deadline=None)
@given(data=st.data())
def test_the_field_is_at_least_rate_times_the_distance_to_the_box(op, data):
    children = tuple(_child(data.draw) for _ in op.inputs)
    root = ir.Node(op.id, random_params(op, data.draw), children)
    ctx = FrameContext(view_origin=(0.0, -6.0, 2.0), pixel_angle=1e-3, view_range=200.0)
    b = bounds.all_bounds(root, ctx)[id(root)]
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31)))
    points = rng.uniform(-6.0, 6.0, size=(4000, 3))
    outside = _box_distance(b, points) > 0
    f = evaluate.distance(root, points[outside], ctx)
    # float64 with escape-time estimates' declared tolerance
    slack = op.lipschitz_tolerance + 1e-7 * (1.0 + np.abs(f))
    assert np.all(f >= b.rate * _box_distance(b, points[outside]) - slack)


def test_the_union_tree_becomes_a_hierarchy_of_tested_subtrees():
    sponge = node("transform", node("menger", iterations=6), location=(3, 0, 1))
    cheap = node("sphere")
    root = node("union", node("union", node("plane"), sponge), cheap)
    tested = bounds.tested(root)
    assert sponge in tested and cheap not in tested  # a sphere is cheaper than its test
    block = bounds.pack(root, FrameContext())
    assert block.shape == (bounds.SLOTS * (len(tested) + 1), 4)
    # the root's box: below the floor's top and the sponge's, unbounded across
    lo, hi = block[-3, :3], block[-2, :3]
    assert hi[2] == pytest.approx(2.0) and lo[0] <= -1e29 and hi[0] >= 1e29


def test_a_smooth_blend_above_a_subtree_widens_its_margin():
    def margin(k):
        sponge = node("transform", node("menger", iterations=6), location=(3, 0, 1))
        root = node("smooth_union", node("plane"), node("union", sponge, node("sphere")), k=k)
        row = bounds.tested(root).index(sponge)
        return bounds.pack(root, FrameContext())[bounds.SLOTS * row + 1, 3]

    assert margin(0.4) - margin(0.0) == pytest.approx(1.25 * 0.4)
    # and a box skips only beyond half its half diagonal (nearer it is too loose)
    assert margin(0.0) == pytest.approx(bounds.SKIP_BEYOND * np.sqrt(3.0))


def test_a_box_open_along_an_axis_never_stands_in_for_its_subtree():
    columns = node("repeat", node("menger", iterations=3), spacing=(3.0, 3.0, 0.0))
    root = node("union", node("sphere"), columns)
    row = bounds.tested(root).index(columns)
    assert bounds.pack(root, FrameContext())[bounds.SLOTS * row + 1, 3] >= bounds.BIG


def test_a_degenerate_child_under_a_shell_is_unbounded_not_an_error():
    # found by the fuzz test: a pyramid of size 0 has rate 0, and the onion divided by it
    root = node("onion", node("pyramid", half_base=0.0, height=0.0), thickness=0.0)
    b = bounds.all_bounds(root, FrameContext())[id(root)]
    assert not b.finite


def test_a_mix_feels_a_far_child_so_neither_child_skips():
    # found in review: with a finite margin a far sponge stood in for itself by its box, which
    # moved the blend's surface and mixed the default material into the other body's
    sponge = node("menger", iterations=4)
    far_box = node("transform", node("box"), location=(10.0, 0.0, 0.0))
    root = node("mix", sponge, far_box)
    packed = bounds.pack(root, FrameContext())
    tested = bounds.tested(root)
    assert tested  # the sponge is worth a test, but its margin says never
    margins = packed[1 : bounds.SLOTS * len(tested) : bounds.SLOTS, 3]
    assert np.all(margins >= 1e29)
