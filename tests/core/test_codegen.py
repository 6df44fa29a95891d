"""GLSL generation: values live in the parameter block, so the source depends on topology only."""

import re

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from spheretracer.sdf_engine import bounds, codegen, ir, shader
from spheretracer.sdf_engine.ir import node
from spheretracer.sdf_engine.registry import FrameContext

finite = st.floats(-50, 50, allow_nan=False)
positive = st.floats(0.001, 20, allow_nan=False)
vec3 = st.tuples(finite, finite, finite)


def scene(radius, half_size, k, location, rotation, color):
    return node(
        "smooth_union",
        node(
            "material",
            node("transform", node("sphere", radius=radius), location=location, rotation=rotation),
            base_color=color,
        ),
        node("difference", node("box", half_size=half_size), node("torus")),
        k=k,
    )


BASE = scene(0.5, (0.5, 0.5, 0.5), 0.2, (0, 0, 0), (0, 0, 0), (0.8, 0.8, 0.8))


@settings(max_examples=60, deadline=None)
@given(
    positive,
    st.tuples(positive, positive, positive),
    positive,
    vec3,
    vec3,
    st.tuples(*[st.floats(0, 1)] * 3),
)
def test_changing_values_leaves_the_generated_source_unchanged(r, b, k, loc, rot, col):
    changed = scene(r, b, k, loc, rot, col)
    assert codegen.generate(changed).source == codegen.generate(BASE).source
    assert ir.topology_key(changed) == ir.topology_key(BASE)
    assert np.all(np.isfinite(codegen.pack_params(changed)))


def test_no_user_value_appears_as_a_literal_in_the_source():
    odd = scene(
        0.123457,
        (0.2468, 0.3579, 0.4681),
        0.7531,
        (1.9753, 2.8642, 3.7531),
        (0.1111, 0.2222, 0.3333),
        (0.4444, 0.5555, 0.6666),
    )
    source = codegen.generate(odd).source
    for literal in ["0.1234", "0.2468", "0.7531", "1.9753", "0.4444", "0.1111"]:
        assert literal not in source


def test_a_topology_change_changes_the_source_and_the_key():
    other = node("union", BASE, node("sphere"))
    assert codegen.generate(other).key != codegen.generate(BASE).key
    assert codegen.generate(other).source != codegen.generate(BASE).source


def test_generation_is_deterministic():
    assert (
        codegen.generate(BASE).source
        == codegen.generate(
            scene(0.5, (0.5, 0.5, 0.5), 0.2, (0, 0, 0), (0, 0, 0), (0.8, 0.8, 0.8))
        ).source
    )


def test_the_parameter_block_has_one_row_per_slot_the_source_reads():
    program = codegen.generate(BASE)
    block = codegen.pack_params(BASE)
    assert block.shape == (program.n_slots, 4)
    read = {int(i) for i in re.findall(r"SDF_P\((\d+)\)", program.source)}
    # the tracer stages read the scene's box, the last rows, through SDF_SCENE_BOX; menu
    # choices are literals (part of the topology)
    box = int(re.search(r"#define SDF_SCENE_BOX (\d+)", program.source).group(1))
    assert box == program.n_slots - bounds.SLOTS
    menus = set(codegen.menu_constants(BASE))
    assert read | menus | set(range(box, program.n_slots)) == set(range(program.n_slots))
    assert not read & menus


def test_a_menu_choice_is_topology_and_a_literal():
    # A Material's pattern is a menu on the node: choosing another recompiles, as Blender's
    # shader editors do, and the program keeps only the chosen pattern's code.
    plain = node("material", node("sphere"), pattern=0)
    noise = node("material", node("sphere"), pattern=3)
    assert ir.topology_key(plain) != ir.topology_key(noise)
    assert ir.topology_key(plain) == ir.topology_key(
        node("material", node("sphere"), pattern=0, base_color=(0.1, 0.2, 0.3))
    )
    slot = next(iter(codegen.menu_constants(noise)))
    source = codegen.generate(noise).source
    assert f"SDF_P({slot})" not in source
    assert re.search(r"opMaterial\(p, p, SDF_P\(\d+\)\.xyz, 3, ", source)


def test_each_used_op_function_is_emitted_once():
    tree = node(
        "intersection", node("sphere"), node("intersection", node("sphere"), node("sphere"))
    )
    source = codegen.generate(tree).source
    assert source.count("float sdSphere(") == 1
    assert source.count("float opIntersection(") == 1


def test_a_shared_subtree_is_evaluated_once_per_point():
    shared = node("box")
    tree = node("union", shared, node("smooth_union", shared, node("sphere")))
    body = codegen.generate(tree).scene.split("SdfSurface sdf_surface")[0]
    assert body.count("sdBox(") == 1


def test_the_assembled_shader_declares_blocks_and_has_a_main():
    src = shader.assemble(codegen.generate(BASE))
    assert "struct SdfFrame" in src.typedefs and "struct SdfParams" in src.typedefs
    assert "void main()" in src.fragment
    assert "#version" not in src.fragment  # Blender adds its own header


def _lod_sponge(iterations=4, x=0.0):
    sponge = node("transform", node("menger", iterations=iterations), location=(x, 0.0, 1.0))
    return node("union", node("plane"), node("lod", sponge))


def test_folding_writes_the_frame_independent_values_as_literals():
    root = _lod_sponge()
    ctx = FrameContext(view_origin=(0.0, -5.0, 2.0), pixel_angle=1e-3)
    constants = codegen.constant_slots(root, ctx)
    n_ops = codegen.op_slot_count(root)
    # the LOD operator's viewer and p follow the camera: they stay in the parameter block
    assert len(constants) == n_ops - 2
    folded = codegen.generate(root, constants)
    read = {int(i) for i in re.findall(r"SDF_P\((\d+)\)", folded.scene)}
    assert {i for i in read if i < n_ops} == set(range(n_ops)) - set(constants)
    assert re.search(r"sdMenger\(p\d+, 1\.0, 4\)", folded.scene)  # a loop of known length
    generic = codegen.generate(root)
    assert folded.key != generic.key and folded.key.startswith(generic.key)


def test_a_folded_program_changes_with_its_values_but_not_with_the_camera():
    def key(root, origin):
        ctx = FrameContext(view_origin=origin, pixel_angle=1e-3)
        return codegen.generate(root, codegen.constant_slots(root, ctx)).key

    assert key(_lod_sponge(), (0, -5, 2)) == key(_lod_sponge(), (3, -4, 1))
    assert key(_lod_sponge(), (0, -5, 2)) != key(_lod_sponge(x=0.5), (0, -5, 2))
    assert key(_lod_sponge(), (0, -5, 2)) != key(_lod_sponge(iterations=5), (0, -5, 2))


def test_extreme_values_pack_finite():
    # found by tests/gpu/test_fuzz.py: a location at the float limit overflowed a bound
    far = (3.4028234663852886e38,) * 3
    for root in (
        node("transform", node("mandelbox"), location=far),
        node("transform", node("menger"), location=far, scale=(1e-4, 1e-4, 1e-4)),
        node("union", node("sphere"), node("transform", node("menger"), location=far)),
    ):
        assert np.isfinite(codegen.pack_params(root)).all()


def _street(radius: float, n: int = 24):
    """A group of houses whose parts share their values, and one value that an edit moves."""
    houses = []
    for i in range(n):
        walls = node("material", node("box", half_size=(0.3, 0.2, 0.2)), base_color=(0.8,) * 3)
        knob = node(
            "transform", node("sphere", radius=radius if i == 3 else 0.05), location=(0.3, 0, 0)
        )
        houses.append(node("transform", node("union", walls, knob), location=(float(i), 0.0, 0.0)))
    root = houses[0]
    for h in houses[1:]:
        root = node("union", root, h)
    return root


def test_packing_by_value_equals_packing_afresh():
    # rows and bounds are kept by value (a tree built again after an edit shares all but the
    # edited node's): a repack after an edit must be what a fresh process packs
    before = codegen.pack_params(_street(0.05))
    edited = codegen.pack_params(_street(0.08))
    codegen.packing._ROWS_BY_VALUE.clear()
    bounds._BY_VALUE.clear()
    fresh = codegen.pack_params(_street(0.08))
    assert not np.array_equal(before, edited)
    assert np.array_equal(edited, fresh)


def test_the_caches_by_value_stay_bounded(monkeypatch):
    monkeypatch.setattr(codegen.packing, "MAX_ROWS_BY_VALUE", 8)
    monkeypatch.setattr(bounds, "MAX_BY_VALUE", 8)
    for k in range(5):  # a slider drag: new values at every step
        codegen.pack_params(_street(0.05 + 0.01 * k))
    assert len(codegen.packing._ROWS_BY_VALUE) <= 8 and len(bounds._BY_VALUE) <= 8


def test_only_plain_values_key_the_caches():
    from spheretracer.sdf_engine import points

    assert ir.value_key(node("sphere", radius=0.5)) == ("sphere", 0.5)
    placed, _ = points.cleaned(np.tile(np.eye(4), (3, 1, 1)))
    assert ir.value_key(node("instance_on_points", node("sphere"), points=placed)) is None
