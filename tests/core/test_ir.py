"""The scene IR: validation of values and arity, serialisation, and the Lipschitz product."""

import math

import pytest
from spheretracer.sdf_engine import ir
from spheretracer.sdf_engine.ir import node


def test_values_are_clamped_to_the_declared_range():
    assert node("sphere", radius=-2.0).params["radius"] == 0.0
    assert node("material", node("sphere"), metallic=3.0).params["metallic"] == 1.0


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_values_are_rejected_with_the_parameter_name(bad):
    with pytest.raises(ValueError, match="Radius"):
        node("sphere", radius=bad)


def test_wrong_arity_and_unknown_parameters_are_rejected():
    with pytest.raises(ValueError, match="takes 2 shape inputs"):
        node("union", node("sphere"))
    with pytest.raises(ValueError, match="no parameter"):
        node("sphere", size=1.0)


def test_round_trip_through_a_dict_keeps_topology_and_values():
    tree = node(
        "smooth_union",
        node("sphere", radius=0.7),
        node("transform", node("box"), location=(1, 2, 3)),
        k=0.3,
    )
    again = ir.from_dict(ir.to_dict(tree))
    assert ir.topology_key(again) == ir.topology_key(tree)
    assert ir.to_dict(again) == ir.to_dict(tree)


def test_shared_subtrees_are_listed_once():
    shared = node("sphere")
    tree = node("union", shared, node("transform", shared))
    assert len(list(ir.walk(tree))) == 3  # union, transform, and the sphere once


def test_lipschitz_of_plain_ops_is_one():
    assert (
        ir.lipschitz(
            node("union", node("sphere"), node("transform", node("box"), scale=(0.2, 3, 1)))
        )
        == 1.0
    )


def test_packing_keeps_no_tree_alive():
    # the per-node caches (walk order, packed rows, bounds) must let a tree go: the viewport
    # builds a new one at every slider step
    import gc
    import weakref

    from spheretracer.sdf_engine import codegen

    tree = node("union", node("lod", node("menger")), node("transform", node("box")))
    codegen.pack_params(tree)
    gone = weakref.ref(tree)
    del tree
    gc.collect()
    assert gone() is None


def test_a_frame_keeps_no_tree_alive_whose_root_is_a_grouped_join():
    # a Join's group holds its Join, here the (flattened) root: a cache by root that kept the
    # plan kept every frame's tree, and its packed block, alive
    import gc
    import weakref

    from spheretracer.sdf_engine import codegen, joins

    spheres = [node("transform", node("sphere"), location=(i, 0, 0)) for i in range(20)]
    tree = node("union", node("union", *spheres[:2]), node("join", *spheres[2:]))
    flat, plan = codegen.prepared(tree)
    assert plan.groups[0].join is flat is joins.flatten(tree)
    ctx = codegen.FrameContext()
    ir.lipschitz(tree)
    ir.topology_key(tree)
    codegen.generate(tree, codegen.constant_slots(tree, ctx))
    codegen.pack_params(tree, ctx)
    gone = [weakref.ref(n) for n in (tree, flat, spheres[0])]
    del tree, flat, plan, spheres
    gc.collect()
    assert [n() for n in gone] == [None, None, None]
