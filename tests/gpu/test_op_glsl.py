"""Every op's GLSL against its numpy twin: the generated sdf_map is evaluated on the GPU at a
grid of points (the 'field slices' debug output) and compared with the numpy evaluator."""

import numpy as np
import pytest
from spheretracer.sdf_engine import ir, registry
from spheretracer.sdf_engine.ir import node
from spheretracer.sdf_engine.registry import Kind
from support import param_range, probe_field, save_failure

SHAPE_OPS = [o for o in registry.all_ops() if o.kind is not Kind.INPUT]
EXTENT = 1.5  # the probe box is [-1.5, 1.5]^3
# float32 on the GPU against float64 numpy: 1e-4 of the scene scale (the probe box).
TOLERANCE = 1e-4 * 2 * EXTENT


def _children(op):
    red = node("material", node("sphere", radius=0.6), base_color=(1, 0, 0))
    blue = node(
        "material",
        node("transform", node("box", half_size=(0.3, 0.5, 0.4)), location=(0.4, 0.1, 0.0)),
        base_color=(0, 0, 1),
    )
    return (red, blue)[: len(op.inputs)]


def _varied_params(op, seed):
    """Values spread over each parameter's range (or test range), reproducibly."""
    rng = np.random.default_rng(seed)
    params = {}
    for p in op.params:
        lo, hi = param_range(op, p)
        if p.type is registry.BOOL:
            params[p.name] = bool(rng.integers(0, 2))
        elif p.type is registry.INT:
            params[p.name] = int(rng.integers(int(np.ceil(lo)), int(np.floor(hi)) + 1))
        elif p.type.width == 3:
            params[p.name] = tuple(rng.uniform(lo, hi, 3))
        elif p.type is registry.FLOAT:
            params[p.name] = float(rng.uniform(lo, hi))
    return params


@pytest.mark.parametrize("variant", ["defaults", "varied"])
@pytest.mark.parametrize("op", SHAPE_OPS, ids=lambda o: o.id)
def test_glsl_matches_numpy_on_a_grid(op, variant, tmp_path):
    params = {} if variant == "defaults" else _varied_params(op, seed=len(op.id))
    root = ir.Node(op.id, params, _children(op))
    field = probe_field(root, tmp_path, extent=EXTENT)
    gpu, ref = field["gpu"], field["numpy"]
    error = np.abs(gpu["distance"] - ref["distance"])
    # Where two children tie, float32 and float64 may pick different materials: a few pixels.
    material_agrees = (gpu["material"] == ref["material"]).mean()
    color_agrees = (np.abs(gpu["red"] - ref["red"]) < 1e-3).mean()
    if error.max() > TOLERANCE or material_agrees < 0.99 or color_agrees < 0.99:
        evidence = {"gpu": gpu["distance"], "numpy": ref["distance"], "error": error}
        save_failure(f"glsl_{op.id}_{variant}", evidence, ir.to_dict(root))
    assert np.isfinite(gpu["distance"]).all()
    assert error.max() <= TOLERANCE, f"max |GLSL - numpy| = {error.max():.2e}"
    assert material_agrees >= 0.99
    assert color_agrees >= 0.99  # the blended base colour, red channel


def test_a_repetition_by_a_hair_agrees_on_which_axes_repeat(tmp_path):
    # 1e-6 as float32 lies just under float64's 1e-6 and just over the shader's float32 1e-6:
    # the packed copy count and the shader must still agree (else seams along y).
    spacing = (float(np.float32(1e-6)), 1.1, 0.0)
    root = node("repeat", node("sphere", radius=0.4), spacing=spacing)
    field = probe_field(root, tmp_path, extent=EXTENT)
    error = np.abs(field["gpu"]["distance"] - field["numpy"]["distance"])
    assert error.max() <= TOLERANCE


def _ring(count: int, radius: float, z: float, shape, colour=None):
    """`count` copies of `shape` on a ring, each with its own Material of `colour` (or none)."""
    bodies = []
    for i in range(count):
        a = 2 * np.pi * i / count
        body = node("material", shape, base_color=colour(i)) if colour else shape
        location = (radius * np.cos(a), radius * np.sin(a), z)
        bodies.append(node("transform", body, location=location))
    return bodies


@pytest.mark.parametrize("fold", [True, False], ids=["folded", "read"])
@pytest.mark.parametrize("join_mode", [0, 1], ids=["union", "smooth"])
def test_many_materials_blended_match_numpy(join_mode, fold, tmp_path):
    # The material pass sums its Materials by weight, read from the block by one call in a
    # loop (or folded, one call of literals each: codegen.emitter._Emitter.materialize): nested
    # blends of three Materials and a body with none
    # (the default takes the rest), patterns that differ, a Join whose group's instances have
    # their own Materials or inherit the Join's, and a repetition of two blended Materials.
    red = node("material", node("sphere", radius=0.45), base_color=(1, 0, 0))
    green = node(
        "material",
        node("transform", node("box", half_size=(0.3, 0.3, 0.3)), location=(0.45, 0.0, 0.0)),
        base_color=(0.2, 1, 0),
        pattern=1,
        color_2=(0.7, 0.1, 0.5),
        pattern_scale=0.2,
    )
    blue = node(
        "material",
        node("transform", node("torus"), location=(0.0, 0.5, 0.2), scale=(0.5, 0.5, 0.5)),
        base_color=(0.1, 0.3, 1),
        pattern=2,
    )
    plain = node("transform", node("sphere", radius=0.25), location=(-0.2, -0.5, 0.1))
    blend = node(
        "smooth_union",
        node("smooth_union", red, green, k=0.3),
        node("smooth_union", blue, plain, k=0.25),
        k=0.2,
    )
    ball = node("sphere", radius=0.12)
    own = _ring(20, 1.2, 0.0, ball, lambda i: (0.05 * i, 0.5, 1 - 0.05 * i))
    inherited = _ring(20, 1.2, 0.2, ball)
    ring = node(
        "material",
        node("join", *own, *inherited, mode=join_mode, k=0.15),
        base_color=(0.9, 0.8, 0.1),
    )
    pair = node(
        "smooth_union",
        node("material", node("sphere", radius=0.12), base_color=(0.6, 0, 0.6)),
        node(
            "material",
            node("transform", node("box", half_size=(0.1, 0.1, 0.1)), location=(0.1, 0, 0)),
            base_color=(0, 0.6, 0.6),
        ),
        k=0.1,
    )
    rows = node("transform", node("repeat", pair, spacing=(0.5, 0.5, 0.0)), location=(0, 0, -1.1))
    root = node("union", node("union", blend, ring), rows)
    field = probe_field(root, tmp_path, extent=EXTENT, fold=fold)
    gpu, ref = field["gpu"], field["numpy"]
    material_agrees = (gpu["material"] == ref["material"]).mean()
    color_agrees = (np.abs(gpu["red"] - ref["red"]) < 1e-3).mean()
    if material_agrees < 0.99 or color_agrees < 0.99:
        evidence = {"gpu": gpu["red"], "numpy": ref["red"], "id_gpu": gpu["material"]}
        save_failure(f"glsl_many_materials_{join_mode}_{fold}", evidence, ir.to_dict(root))
    assert len(np.unique(ref["material"])) >= 8  # the probe sees most of the Materials
    assert material_agrees >= 0.99
    assert color_agrees >= 0.99
