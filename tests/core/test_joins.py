"""Scale (joins.py): union trees flatten into Joins, a Join's inputs of one topology become one
loop over rows culled by a grid, and none of it recurses on the tree's depth."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from spheretracer.sdf_engine import bounds, codegen, evaluate, ir, joins
from spheretracer.sdf_engine.ir import node
from spheretracer.sdf_engine.ops.combine.join import op_join
from spheretracer.sdf_engine.ops.combine.smooth_union import op_smooth_union


def body(location, radius=0.3, color=(0.8, 0.2, 0.2)):
    sphere = node("sphere", radius=radius)
    return node("transform", node("material", sphere, base_color=color), location=location)


def scattered(n, seed=0, spread=2.0, radius=(0.1, 0.4)):
    rng = np.random.default_rng(seed)
    return [
        body(tuple(rng.uniform(-spread, spread, 3)), float(rng.uniform(*radius)), tuple(c))
        for c in rng.uniform(0.0, 1.0, (n, 3))
    ]


def chained(shapes, op="union"):
    root = shapes[0]
    for s in shapes[1:]:
        root = node(op, root, s)
    return root


def balanced(shapes):
    while len(shapes) > 1:
        shapes = [
            node("union", *shapes[i : i + 2]) if i + 1 < len(shapes) else shapes[i]
            for i in range(0, len(shapes), 2)
        ]
    return shapes[0]


def test_a_chain_of_unions_flattens_into_one_join_in_link_order():
    shapes = scattered(5)
    flat = joins.flatten(node("union", chained(shapes[:3]), chained(shapes[3:])))
    assert flat.op == "join" and flat.params["mode"] == 0
    assert list(flat.inputs) == shapes
    assert ir.materials(flat) == [s.inputs[0] for s in shapes]  # material indices kept


def test_fewer_bodies_than_a_group_stay_inline_code():
    flat = joins.flatten(chained(scattered(joins.MIN_GROUP - 1)))
    assert flat.op == "join" and not joins.plan(flat).groups


def test_a_single_union_and_other_combinations_stay_as_they_are():
    pair = node("union", node("sphere"), node("box"))
    assert joins.flatten(pair) is pair
    smooth = node("smooth_union", pair, node("torus"))
    assert joins.flatten(smooth) is smooth


def test_inputs_of_one_topology_form_one_group_and_others_stay_inline():
    same = joins.MIN_GROUP
    shapes = scattered(same) + [node("box"), node("torus")]
    flat = joins.flatten(chained(shapes))
    plan = joins.plan(flat)
    (group,) = plan.groups
    assert group.instances == tuple(shapes[:same])
    assert plan.members[id(flat)] == (group, shapes[same], shapes[same + 1])
    inside = {id(n) for s in shapes[:same] for n in ir.walk(s)}
    assert plan.inside == inside  # the group's nodes get no block slots


def _house(location, parts=3):
    """A Transform over a Join of `parts` bodies: an instance that holds a Join itself."""
    inner = node("union", node("box"), node("material", node("sphere", radius=0.2)))
    for i in range(parts - 2):
        inner = node("union", inner, node("transform", node("torus"), location=(0, 0, i)))
    return node("transform", inner, location=location)


def test_instances_that_hold_a_join_of_inline_members_form_a_group():
    houses = [_house((float(i), 0.0, 0.0)) for i in range(joins.MIN_GROUP)]
    flat = joins.flatten(chained(houses + [node("box")]))
    plan = joins.plan(flat)
    (group,) = plan.groups
    assert group.count == joins.MIN_GROUP
    inner = group.template.inputs[0]
    assert inner.op == "join" and all(isinstance(m, ir.Node) for m in plan.members[id(inner)])
    small = codegen.generate(chained(houses + [node("box")])).source
    more = [_house((float(i), 1.0, 0.0)) for i in range(200)]
    assert codegen.generate(chained(houses + more + [node("box")])).source.count("\n") == (
        small.count("\n")
    )


def _rings(n_rings, per_ring):
    return [
        node("transform", chained(scattered(per_ring, seed=i)), location=(i, 0, 0))
        for i in range(n_rings)
    ]


def test_instances_that_hold_a_group_of_their_own_inline_it_and_form_one_group():
    # rings of spheres, each of which would be a group: one group of rings instead, each ring's
    # spheres inline in it (a group of groups would need rows of rows), so the code is one
    # ring's whatever the count, where a group per ring made the code grow with the rings
    rings = _rings(joins.MIN_GROUP, joins.MIN_GROUP)
    flat = joins.flatten(chained(rings))
    plan = joins.plan(flat)
    (group,) = plan.groups
    assert group.join is flat and group.count == joins.MIN_GROUP
    inner = group.template.inputs[0]
    assert inner.op == "join" and all(isinstance(m, ir.Node) for m in plan.members[id(inner)])
    small = codegen.generate(chained(rings)).source.count("\n")
    assert codegen.generate(chained(_rings(64, joins.MIN_GROUP))).source.count("\n") == small


def test_even_two_instances_that_hold_groups_form_one():
    # below MIN_GROUP too: each would otherwise bring a group's code of its own, inlined at
    # every field call of the tracer (8 houses of 16 windows compiled in 41 s on llvmpipe)
    flat = joins.flatten(chained(_rings(2, joins.MIN_GROUP) + [node("box")]))
    (group,) = joins.plan(flat).groups
    assert group.count == 2 and group.join is flat


def test_instances_too_large_to_inline_their_groups_stay_inline(monkeypatch):
    monkeypatch.setattr(joins, "MAX_TEMPLATE_NODES", 3 * joins.MIN_GROUP)  # below a ring's
    flat = joins.flatten(chained(_rings(joins.MIN_GROUP, joins.MIN_GROUP)))
    plan = joins.plan(flat)
    assert len(plan.groups) == joins.MIN_GROUP  # one per ring...
    assert all(g.join is not flat for g in plan.groups)  # ...and none of the rings
    assert plan.members[id(flat)] == flat.inputs


@pytest.mark.parametrize("count", [joins.MIN_GROUP + 1, 1000])
def test_the_generated_code_does_not_grow_with_the_number_of_bodies(count):
    small = codegen.generate(chained(scattered(joins.MIN_GROUP)))
    big = codegen.generate(chained(scattered(count, seed=3)))
    assert big.source == small.source
    assert big.n_slots == small.n_slots  # the instances' values are data rows, not slots


@pytest.mark.parametrize("shape", ["chained", "balanced"])
def test_ten_thousand_bodies_convert_pack_and_generate_without_recursion(shape):
    shapes = scattered(10_000, spread=30.0)
    root = chained(shapes) if shape == "chained" else balanced(shapes)
    assert len(list(ir.walk(root))) > 10_000 * 3
    program = codegen.generate(root)
    assert program.scene.count("sdSphere(") == 2  # one body: its distance and its surface
    packed = codegen.pack_params(root)
    assert np.isfinite(packed).all()
    codegen.data_texture(packed)  # fits a texture
    ir.from_dict(ir.to_dict(root))
    ir.lipschitz(root)


def test_a_deep_chain_that_cannot_flatten_reads_its_block_from_the_data_texture():
    # smooth unions are not associative: 2,000 of them stay a chain 2,000 nodes deep
    root = chained(scattered(2000, spread=20.0), op="smooth_union")
    program = codegen.generate(root)
    assert program.params_in_data and program.n_slots > codegen.MAX_UNIFORM_SLOTS
    packed = codegen.pack_params(root)
    assert len(packed) >= program.n_slots
    points = np.random.default_rng(1).uniform(-20, 20, (50, 3))
    assert np.isfinite(evaluate.distance(root, points)).all()


def test_too_much_data_for_a_texture_is_a_clear_error():
    with pytest.raises(ValueError, match="more than the .* a GPU texture holds"):
        codegen.data_texture(np.zeros((codegen.MAX_DATA_ROWS * codegen.DATA_WIDTH + 1, 4)))


def _probe_points(root, rng, n=4000):
    """Random points, points on cell borders and points near the surfaces and blend regions."""
    flat = joins.flatten(root)
    box = bounds.all_bounds(flat, ir_ctx())[id(flat)]
    lo, hi = np.asarray(box.lo) - 0.5, np.asarray(box.hi) + 0.5
    points = rng.uniform(lo, hi, (n, 3))
    packed = codegen.pack_params(root)
    for group in joins.plan(flat).groups:
        at = codegen.group_slot(root, group) + joins.HEAD_SLOTS  # the finest grid's rows
        origin, size, dims = packed[at, :3], packed[at + 1, :3], packed[at + 2, :3]
        cells = rng.integers(0, np.maximum(dims, 1).astype(int), (n // 4, 3))
        border = origin + cells * size  # exactly on cell corners and faces
        border[:, 0] += rng.uniform(0, size[0], n // 4)
        points = np.concatenate([points, border])
    near = rng.uniform(lo, hi, (n * 4, 3))
    d = evaluate.distance(root, near)
    return np.concatenate([points, near[np.abs(d) < 0.2]])


def ir_ctx():
    from spheretracer.sdf_engine.registry import FrameContext

    return FrameContext()


@pytest.mark.parametrize("slack", [0.0, 0.3, 1e30])
@pytest.mark.parametrize("mode", [0, 1])
def test_the_grid_field_equals_brute_force_within_the_slack_and_never_exceeds_it(mode, slack):
    rng = np.random.default_rng(7 + mode)
    shapes = scattered(300, seed=mode, spread=3.0, radius=(0.05, 0.3))
    root = ir.Node("join", {"mode": mode, "k": 0.2}, (node("box"), *shapes))
    points = _probe_points(root, rng)
    brute = evaluate.distance(root, points)
    fast = evaluate.distance(root, points, accelerated=True, slack=slack)
    # float64 on both sides; the bound only ever stands in below the true field
    assert np.all(fast <= brute + 1e-12)
    packed = codegen.pack_params(root)
    group = joins.plan(joins.flatten(root)).groups[0]
    header = packed[codegen.group_slot(root, group) :][: joins.GROUP_SLOTS]
    level = joins.level_of(header, slack)
    exact_below = header[0, 2] * 2.0**level  # c edge_l / 2 = c R_l - k
    if level == header[0, 1] - 1:  # the list of every instance: exact everywhere
        exact_below = np.inf
    assert exact_below >= slack
    near = brute < exact_below
    assert near.mean() > 0.3  # the test looks where it matters
    np.testing.assert_allclose(fast[near], brute[near], rtol=0, atol=1e-12)


def test_every_cell_of_every_level_lists_every_instance_within_its_reach():
    rng = np.random.default_rng(3)
    centre = rng.uniform(-5, 5, (200, 3))
    half = rng.uniform(0.01, 0.5, (200, 3))
    lo, hi, rate = centre - half, centre + half, np.ones(200)
    levels, always, c, _, _ = joins.build_levels(lo, hi, rate, 0.1)
    assert len(always) == 0 and len(levels) > 2
    assert [level.edge for level in levels[1:-1]] == [2 * level.edge for level in levels[:-2]]
    assert set(levels[-1].entries) == set(range(200))  # the last lists every instance
    for level in levels[:-1]:
        dims = level.dims
        for cell in rng.integers(0, dims, (100, 3)):
            i = cell[0] + dims[0] * (cell[1] + dims[1] * cell[2])
            listed = set(level.entries[level.start[i] : level.start[i] + level.count[i]])
            cell_lo = level.origin + cell * level.size
            gap = np.maximum(np.maximum(cell_lo - hi, lo - (cell_lo + level.size)), 0.0)
            assert set(np.flatnonzero(np.linalg.norm(gap, axis=1) <= level.reach)) <= listed


def test_instances_without_a_finite_box_are_candidates_everywhere():
    floors = [node("transform", node("plane"), location=(0, 0, z)) for z in (-1.0, -2.0)]
    root = ir.Node("join", {"mode": 0}, (*floors, *scattered(20)))
    points = np.random.default_rng(2).uniform(-6, 6, (500, 3))
    brute = evaluate.distance(root, points)
    fast = evaluate.distance(root, points, accelerated=True)
    near = brute < 0.3
    np.testing.assert_allclose(fast[near], brute[near], atol=1e-12)


distances = st.lists(st.floats(-2, 2), min_size=2, max_size=2)


@settings(max_examples=200, deadline=None)
@given(distances, st.floats(0.0, 1.0))
def test_a_smooth_join_of_two_is_the_smooth_union_node(pair, k):
    a, b = (np.array([v]) for v in pair)
    np.testing.assert_allclose(op_join(np.stack([a, b]), 1, k), op_smooth_union(a, b, k))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-2, 2), min_size=1, max_size=8), st.floats(0.0, 1.0), st.randoms())
def test_a_join_ignores_link_order_and_bodies_beyond_the_blend(values, k, random):
    d = np.array(values)[:, None]
    order = list(range(len(d)))
    random.shuffle(order)  # why not the array: shuffling a 2-D array in place copies rows
    shuffled = d[order]
    for mode in (0, 1):
        assert op_join(d, mode, k) == op_join(shuffled, mode, k)
        far = np.concatenate([d, [[d.min() + k + 1e-9]]])
        assert op_join(far, mode, k) == op_join(d, mode, k)


@settings(max_examples=100, deadline=None)
@given(st.integers(2, 6), st.floats(0.01, 1.0), st.integers(0, 10_000))
def test_a_smooth_join_stays_one_lipschitz_however_many_bodies_meet(n, k, seed):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-0.5, 0.5, (n, 3))
    radii = rng.uniform(0.1, 0.5, n)
    x, y = rng.uniform(-1, 1, (2, 200, 3))

    def field(p):
        d = np.linalg.norm(p[None] - centres[:, None], axis=-1) - radii[:, None]
        return op_join(d, 1, k)

    slope = np.abs(field(x) - field(y)) / np.linalg.norm(x - y, axis=1)
    assert slope.max() <= 1.0 + 1e-9


def _row_of_bodies(shift: float, count: int = 20):
    body = lambda z: node("transform", node("sphere", radius=0.2), location=(shift, 0.0, z))  # noqa: E731
    return node("join", *(body(z) for z in np.linspace(-2.0, 2.0, count)))


def test_motion_blur_packs_a_group_once_for_both_times():
    """Motion blur mixes the two blocks at each sample's time: a group's header, grids and
    balls must be the same in both and hold the bodies wherever they are in the shutter,
    and its instance values are there twice, the close's h0.x rows after the open's."""
    opened, closed = _row_of_bodies(-1.0), _row_of_bodies(1.0)
    ctx = codegen.FrameContext()
    p, q = codegen.pack_motion(opened, ctx, closed, ctx)
    (group,) = joins.plan(opened).groups
    h = codegen.op_slot_count(opened) + joins.GROUP_SLOTS * group.index
    header = slice(h, h + joins.GROUP_SLOTS)
    assert np.array_equal(p[header], q[header])
    delta, values, stride = int(p[h, 0]), int(p[h, 3]), int(p[h + 3, 0])
    assert delta == group.count * stride
    for tree, at in ((opened, values), (closed, values + delta)):
        alone = codegen.pack_params(tree, ctx)
        own = int(alone[h, 3])  # (its own grid is smaller: its values start sooner)
        for i in range(group.count):  # (the rows after each instance's ball)
            mine, its = at + i * stride, own + i * stride
            assert np.array_equal(p[mine + 1 : mine + stride], alone[its + 1 : its + stride])
    # each ball holds the instance at both times (x from -1.2 to 1.2 for a ball of 0.2; read
    # unmixed, so only the open's rows hold it)
    ball = p[values]
    assert ball[3] >= 1.2 - 1e-6 and abs(ball[0]) < 1e-6
    # the hull (h1, h2) spans both
    assert p[h + 1, 0] <= -1.2 + 1e-6 and p[h + 2, 0] >= 1.2 - 1e-6
    with pytest.raises(codegen.MotionError):
        codegen.pack_motion(opened, ctx, _row_of_bodies(1.0, count=21), ctx)
    # bodies that hold still (a moving camera's street) are written once
    still, _ = codegen.pack_motion(opened, ctx, _row_of_bodies(-1.0), ctx)
    assert still[h, 0] == 0.0 and len(still) == len(codegen.pack_params(opened, ctx))


def test_motion_blur_of_a_block_in_the_data_texture_puts_both_blocks_first(monkeypatch):
    monkeypatch.setattr(codegen.layout, "MAX_UNIFORM_SLOTS", 4)
    lifted = lambda z, x: node("transform", _row_of_bodies(x), location=(0.0, 0.0, z))  # noqa: E731
    opened, closed = lifted(-0.5, -1.0), lifted(0.5, 1.0)  # (the block moves, and the group)
    ctx = codegen.FrameContext()
    p, q = codegen.pack_motion(opened, ctx, closed, ctx)
    size = codegen.block_size(opened)
    assert codegen.generate(opened, motion=True).params_in_data
    assert np.array_equal(p[size : 2 * size], q[:size])  # (read SDF_BLOCK_ROWS on)
    assert not np.array_equal(p[:size], q[:size])
    h = codegen.op_slot_count(opened)
    assert int(p[h, 3]) >= 2 * size  # the data rows start after both blocks


def test_motion_blur_widens_every_bounding_box_to_hold_both_times():
    """(Every second box was narrowed to the overlap of the two times', as if boxes were two
    rows, not bounds.SLOTS: a body moving farther than its size vanished from the blur.)"""
    from spheretracer.sdf_engine import bounds

    def scene(x: float):
        body = lambda z: node("transform", node("menger", iterations=2), location=(x, 0.0, z))  # noqa: E731
        return node("union", node("union", body(0.0), body(3.0)), body(6.0))

    ctx = codegen.FrameContext()
    opened, closed = scene(-2.0), scene(2.0)
    p, q = codegen.pack_motion(opened, ctx, closed, ctx)
    rows = codegen.box_rows(opened)
    assert (rows.stop - rows.start) // bounds.SLOTS >= 3  # (the bodies' boxes and the root's)
    at_open, at_close = codegen.pack_params(opened, ctx), codegen.pack_params(closed, ctx)
    for first in range(rows.start, rows.stop, bounds.SLOTS):
        lo, hi = first, first + 1
        assert np.all(p[lo, :3] <= np.minimum(at_open[lo, :3], at_close[lo, :3]))
        assert np.all(p[hi, :3] >= np.maximum(at_open[hi, :3], at_close[hi, :3]))
        assert np.array_equal(p[first : first + bounds.SLOTS], q[first : first + bounds.SLOTS])
