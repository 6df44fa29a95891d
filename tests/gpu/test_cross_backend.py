"""Every generated program passes the cross-backend check (tools/shader_check.py): OpenGL 4.30
as Blender submits it, Vulkan SPIR-V, GLSL ES 3.20's strict typing and Blender's Metal rules;
over every op, both integrators, coverage, motion blur, the probe, paged outputs, a block read
from the data texture, the bench scenes and fuzzed trees. And a broken rule fails it."""

import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from spheretracer.sdf_engine import codegen, demo, frame, ir, shader
from spheretracer.sdf_engine.camera import Camera, Film
from spheretracer.sdf_engine.ir import node
from spheretracer.sdf_engine.registry import Kind, all_ops
from support import ROOT

sys.path.insert(0, str(ROOT / "bench"))
import scenes  # noqa: E402
import shader_check  # noqa: E402 (tools/, on the path from conftest)
from test_fuzz import valid_trees  # noqa: E402

SHAPE_OPS = [o for o in all_ops() if o.kind is not Kind.INPUT]


@pytest.fixture(scope="module")
def frames():
    """Blender's OpenGL frames around our programs, captured from this bpy through Mesa (it
    raises if Blender's submission is not our source as shader_check.preprocess predicts)."""
    return shader_check.capture_frames()


def _children(op):
    red = node("material", node("sphere", radius=0.6), base_color=(1, 0, 0))
    blue = node("material", node("transform", node("box"), location=(0.4, 0.1, 0.0)))
    return (red, blue)[: len(op.inputs)]


def _assert_passes(frames, src):
    found = shader_check.problems(frames, src)
    assert not found, "\n".join(found[:20])


def test_blenders_submission_is_our_source_preprocessed_in_a_frame_of_its_own(frames):
    assert set(frames) == {False, True}
    for paged, captured in frames.items():
        assert captured.head.startswith("#version 430")
        assert "uniform F { SdfFrame _F; };" in captured.middle
        assert ("sdf_output_page" in captured.middle) is paged  # (the paged push constant)
        assert ("sdf_target5" in captured.middle) is not paged


@pytest.mark.parametrize("op", SHAPE_OPS, ids=lambda o: o.id)
def test_every_op_passes_on_every_backend(frames, op):
    root = ir.Node(op.id, {}, _children(op))
    _assert_passes(frames, shader.assemble(codegen.generate(root)))


VARIANTS = {
    "direct": {},
    "path tracing": {"path_tracing": True},
    "coverage": {"coverage": True},
    "motion blur": {"motion": True},
    "probe": {"probe": True},
}


@pytest.mark.parametrize("paged", [False, True], ids=["one draw", "paged"])
@pytest.mark.parametrize("variant", VARIANTS)
def test_every_program_kind_of_the_demo_passes(frames, variant, paged):
    program = codegen.generate(demo.scene_tree(), **VARIANTS[variant])
    _assert_passes(frames, shader.assemble(program, local_params=True, paged=paged))
    _assert_passes(frames, shader.assemble(program, count_evals=True, paged=paged))


def test_folded_constants_and_a_block_in_the_data_texture_pass(frames, monkeypatch):
    root = demo.scene_tree()
    camera, film = Camera(tuple(tuple(r) for r in np.eye(4))), Film(64, 36)
    constants = codegen.constant_slots(root, frame.frame_context(camera, film, frame.Settings()))
    assert constants
    folded = codegen.generate(root, constants)
    _assert_passes(frames, shader.assemble(folded, local_params=True))
    monkeypatch.setattr(codegen.layout, "MAX_UNIFORM_SLOTS", 4)
    in_data = codegen.generate(root, motion=True)
    assert in_data.params_in_data
    _assert_passes(frames, shader.assemble(in_data, local_params=True))


@pytest.mark.parametrize("name", list(scenes.scenes()))
def test_every_bench_scene_passes(frames, name):
    root = scenes.scenes()[name].root
    _assert_passes(frames, shader.assemble(codegen.generate(root, path_tracing=True)))
    _assert_passes(frames, shader.assemble(codegen.generate(root, coverage=True)))


@settings(max_examples=12, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(valid_trees())
def test_random_trees_pass_on_every_backend(frames, root):
    _assert_passes(frames, shader.assemble(codegen.generate(root)))


# ---- a broken rule fails the check


def _sphere():
    return shader.assemble(codegen.generate(node("sphere")))


def test_a_constructor_call_without_its_metal_declaration_fails(frames):
    src = _sphere()
    declaration = (
        "    METAL_CONSTRUCTOR_4(SdfHit, float, t, int, steps, bool, hit, float, radius)\n"
    )
    assert declaration in src.fragment and "SdfHit(" in src.fragment
    planted = src.fragment.replace(declaration, "")
    found = shader_check.metal_problems(src.typedefs, planted)
    assert len(found) == 1 and "struct SdfHit" in found[0] and "METAL_CONSTRUCTOR_4" in found[0]
    # and a declaration that lists the members out of order
    shuffled = planted.replace(
        "    float radius;  // the last", "    METAL_CONSTRUCTOR_4(SdfHit, int, steps, float, t, "
        "bool, hit, float, radius)\n    float radius;  // the last"
    )  # fmt: skip
    assert "in order" in " ".join(shader_check.metal_problems(src.typedefs, shuffled))


def test_a_whole_array_assignment_fails(frames):
    src = shader.assemble(codegen.generate(node("sphere")), local_params=True)
    copy = "    sdf_p[0] = P.v[0];\n"  # (shader._copy_params)
    assert copy in src.fragment
    planted = src.fragment.replace(copy, "    sdf_p = P.v;\n")
    found = shader_check.metal_problems(src.typedefs, planted)
    assert found and all("assigned whole" in f for f in found)


PLANTS = {  # a break of each Metal rule, appended to a sphere's program -> what the check says
    "array constructor": ("float sdf_x() { float a[2] = float[2](1.0, 2.0); return a[0]; }",),
    "C++/Metal word": ("float sdf_x() { float half = 1.0; return half; }",),
    "name Metal's prelude uses": ("float sdf_x(float level) { return level; }",),
    "function prototype": ("float sdf_x(vec3 p);",),
    "initialised from a resource": ("float sdf_x = F.film.z;",),
    "as an array size": ("const int SDF_X = 2;", "float sdf_x() { float a[SDF_X]; return 0.0; }"),
    "out argument": (
        "void sdf_x(out float y) { y = 1.0; }",
        "float sdf_y() { vec3 v; sdf_x(v.x); return v.x; }",
    ),
    "push constant": ("float sdf_x() { vec2 tile_offset = vec2(0.0); return tile_offset.x; }",),
    "more than METAL_CONSTRUCTOR_4": (
        "struct SdfX { float a; float b; float c; float d; float e; };",
        "float sdf_x() { return SdfX(1.0, 2.0, 3.0, 4.0, 5.0).a; }",
    ),
}


@pytest.mark.parametrize("said", list(PLANTS))
def test_each_metal_rule_broken_fails(frames, said):
    src = _sphere()
    assert shader_check.metal_problems(src.typedefs, src.fragment) == []
    planted = src.fragment + "\n" + "\n".join(PLANTS[said]) + "\n"
    found = shader_check.metal_problems(src.typedefs, planted)
    assert found and all(said in f for f in found), found


def test_a_uniform_block_member_metal_lays_out_otherwise_fails(frames):
    src = _sphere()
    planted = src.typedefs.replace("    vec4 march;", "    vec3 march;\n    bool flag;")
    found = shader_check.metal_problems(planted, src.fragment)
    assert len(found) == 2 and all("std140 and Metal" in f for f in found), found


def test_an_implicit_int_to_float_conversion_in_an_op_fails(frames):
    src = _sphere()
    planted_op = (
        "float sdPlanted(vec3 p, float radius) {\n    float r = 1;\n    return length(p) - r;\n}"
    )
    planted = src.fragment.replace("float sdSphere(", planted_op + "\nfloat sdSphere(", 1)
    program = frames[False].program(src.typedefs, planted)
    assert shader_check.compile_problems(program, "opengl") == []  # GLSL 4 converts it
    found = shader_check.compile_problems(program, "es")
    assert found and any("cannot convert" in f or "int" in f for f in found), found


def test_a_program_that_does_not_compile_fails_on_opengl_and_vulkan(frames):
    src = _sphere()
    planted = src.fragment.replace("return length(p) - radius;", "return length(p) - radius2;")
    assert planted != src.fragment
    program = frames[False].program(src.typedefs, planted)
    for backend in ("opengl", "vulkan"):
        found = shader_check.compile_problems(program, backend)
        assert any("radius2" in f for f in found), (backend, found)


@pytest.mark.parametrize("variant", ["direct", "folded", "path tracing"])
def test_a_blender_material_of_every_shader_node_passes(frames, variant):
    from support import every_shader_node

    root = node("material", node("sphere", radius=0.6), blender_material=every_shader_node())
    camera, film = Camera(tuple(tuple(r) for r in np.eye(4))), Film(64, 36)
    ctx = frame.frame_context(camera, film, frame.Settings())
    constants = codegen.constant_slots(root, ctx) if variant == "folded" else None
    program = codegen.generate(root, constants, path_tracing=variant == "path tracing")
    _assert_passes(frames, shader.assemble(program))
