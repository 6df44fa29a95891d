"""The generated shader outside Blender (sdf_engine/standalone.py, moderngl over EGL), as the
benchmark runs it on machines without bpy: it draws the scene, and the private copy of the
parameter block that CPU rasterizers get changes nothing but the speed."""

import numpy as np
import pytest
from spheretracer.sdf_engine import codegen, frame, ir, shader
from spheretracer.sdf_engine.camera import Camera, Film
from spheretracer.sdf_engine.frame import Frame, Light, Settings
from spheretracer.sdf_engine.ir import node

moderngl = pytest.importorskip("moderngl")


def _frame(root) -> Frame:
    # the camera at (0, -6, 1.5) looking along +Y (Blender cameras look down their -Z)
    m = ((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, -1.0, -6.0), (0.0, 1.0, 0.0, 1.5), (0.0, 0.0, 0.0, 1.0))
    sun = Light('SUN', (1.0, 1.0, 1.0), 3.0, direction=(0.3, 0.5, -0.8), size=0.1)
    return Frame(
        Camera(m), Film(96, 54), Settings(), (sun,), (0.2, 0.2, 0.25),
        step_scale=1.0 / ir.lipschitz(root),
    )  # fmt: skip


def test_the_parameter_copy_draws_the_same_picture():
    from spheretracer.sdf_engine import standalone

    root = node(
        "union",
        node("material", node("plane"), base_color=(0.5, 0.5, 0.5)),
        node("twist", node("transform", node("box"), location=(0.0, 0.0, 1.0)), rate=0.8),
    )
    f = _frame(root)
    ctx = frame.frame_context(f.camera, f.film, f.settings)
    program = codegen.generate(root)
    runner = standalone.Runner()
    images = {}
    for local in (False, True):
        compiled = runner.compile_source(shader.assemble(program, local_params=local))
        block, params = frame.pack(f), codegen.pack_params(root, ctx)
        out, _ = runner.render(compiled, block, params, f.film.width, f.film.height)
        images[local] = out["color"]
    colour = images[False][..., :3]
    assert colour.std() > 0.05 and colour.max() > 0.2  # a lit picture, not a flat colour
    np.testing.assert_allclose(images[True], images[False], atol=1e-5)
