"""The speed benchmark's fixed scenes (issue 6) as plain data: scene IR, camera, lights and
settings, with no bpy, so the standalone runner draws them on any machine."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from spheretracer.sdf_engine import ir
from spheretracer.sdf_engine.camera import Camera, Film
from spheretracer.sdf_engine.frame import Frame, Light, Settings
from spheretracer.sdf_engine.ir import node
from spheretracer.sdf_engine.ops.domain.transform import euler_xyz_matrix

SIZE = (960, 540)
WORLD = (0.16, 0.19, 0.25)


@dataclass(frozen=True)
class BenchScene:
    root: ir.Node
    frame: Frame


def camera(location, rotation, lens: float = 50.0) -> Camera:
    m = np.eye(4)
    m[:3, :3] = euler_xyz_matrix(*rotation)
    m[:3, 3] = location
    return Camera(tuple(tuple(row) for row in m), lens=lens)


def look_at(location, target, lens: float = 50.0) -> Camera:
    """A camera at `location` looking at `target` with Z up (Blender: it looks down -Z)."""
    eye, at = np.asarray(location, float), np.asarray(target, float)
    back = eye - at
    back /= np.linalg.norm(back)
    right = np.cross((0.0, 0.0, 1.0), back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, up, back, eye
    return Camera(tuple(tuple(row) for row in m), lens=lens)


def sun(rotation, power: float = 3.5, angle: float = 0.08) -> Light:
    direction = euler_xyz_matrix(*rotation) @ np.array((0.0, 0.0, -1.0))
    return Light('SUN', (1.0, 0.95, 0.88), power, direction=tuple(direction), size=angle)


def _material(shape, color, **props):
    return node("material", shape, base_color=color, **props)


def _at(shape, x, y, z, **transform):
    return node("transform", shape, location=(x, y, z), **transform)


def _floor(reflectivity: float = 0.0):
    return _material(node("plane"), (0.5, 0.5, 0.52), roughness=0.4, reflectivity=reflectivity)


def _frame(root, cam, lights, size=SIZE, **settings) -> BenchScene:
    return BenchScene(
        root,
        Frame(
            cam,
            Film(*size),
            Settings(**settings),
            tuple(lights),
            WORLD,
            step_scale=1.0 / ir.lipschitz(root),
        ),
    )


def menger_sponge():
    """The paper's body: a Menger sponge of 10 iterations under the LOD operator."""
    return _material(
        node("lod", _at(node("menger", half_size=1.0, iterations=10), 0.0, 0.0, 1.0)),
        (0.9, 0.72, 0.5),
        roughness=0.6,
    )


def house_with_windows(location, windows: int = 16, mode: int = 0) -> ir.Node:
    """Walls and `windows` windows (each a Transform > Material > Box) in a Join of `mode`,
    moved to `location`: a body whose windows would be a group of their own (bench/scale.py's
    streets of them, tests/gpu/test_join_renders.py)."""
    walls = node("material", node("box", half_size=(0.25, 0.2, 0.2)), base_color=(0.8, 0.75, 0.7))
    pane = node("material", node("box", half_size=(0.03, 0.01, 0.04)), base_color=(0.2, 0.3, 0.6))
    panes = [
        node("transform", pane, location=(-0.2 + 0.4 * k / (windows - 1), -0.2, 0.05 * (k % 2)))
        for k in range(windows)
    ]
    return node("transform", node("join", walls, *panes, mode=mode, k=0.02), location=location)


def s1_primitives() -> BenchScene:
    blob = node(
        "smooth_union",
        _at(node("sphere", radius=0.6), -0.4, 0.0, 0.6),
        _at(node("box", half_size=(0.45, 0.45, 0.45)), 0.4, 0.1, 0.45, rotation=(0, 0, 0.5)),
        k=0.3,
    )
    bodies = node(
        "union",
        _material(blob, (0.2, 0.35, 0.9), roughness=0.3),
        node(
            "union",
            _material(_at(node("torus"), 1.8, 0.6, 0.15), (0.8, 0.3, 0.1)),
            _material(
                node(
                    "smooth_difference",
                    _at(node("capsule"), -1.9, 0.8, 0.7),
                    _at(node("sphere", radius=0.35), -1.9, 0.5, 0.9),
                    k=0.1,
                ),
                (0.2, 0.7, 0.3),
            ),
        ),
    )
    root = node("smooth_union", _floor(), bodies, k=0.2)
    cam = look_at((0.0, -6.0, 2.2), (0.0, 0.3, 0.5))
    return _frame(root, cam, [sun((0.8, 0.2, -0.6))])


def s2_menger(size=SIZE, samples: int = 1) -> BenchScene:
    root = node("union", _floor(reflectivity=0.3), menger_sponge())
    cam = look_at((4.2, -5.4, 3.2), (0.0, 0.0, 0.9))
    return _frame(root, cam, [sun((0.75, 0.2, -0.5))], size, samples=samples, bounces=1)


def s3_mandelbulb() -> BenchScene:
    bulb = _material(_at(node("mandelbulb"), 0.0, 0.0, 1.3), (0.85, 0.5, 0.3), roughness=0.5)
    root = node("union", _floor(), bulb)
    cam = look_at((0.0, -3.4, 2.0), (0.0, 0.0, 1.2))
    return _frame(root, cam, [sun((0.7, 0.3, -0.4))])


def s4_repetition() -> BenchScene:
    column = _at(node("capsule", half_height=1.0, radius=0.25), 0.0, 0.0, 1.0)
    field = _material(node("repeat", column, spacing=(2.5, 2.5, 0.0)), (0.8, 0.8, 0.78))
    root = node("union", _floor(), field)
    cam = camera((1.25, -0.4, 0.6), (math.radians(86.0), 0.0, math.radians(20.0)), lens=35.0)
    return _frame(root, cam, [sun((0.9, 0.1, -0.8))])


def s5_menger_faceon() -> BenchScene:
    root = menger_sponge()
    cam = look_at((0.0, -3.2, 1.0), (0.0, 0.0, 1.0), lens=50.0)
    return _frame(root, cam, [sun((0.6, 0.0, -0.3))])


def demo_scene(size=(480, 270)) -> BenchScene:
    """The built-in demo (sdf_engine/demo.py, what `make demo` renders): its tree, camera,
    lights and world."""
    from spheretracer.sdf_engine import demo

    cam = camera(demo.CAMERA["location"], demo.CAMERA["rotation"], demo.CAMERA["lens"])
    lights = []
    for spec in demo.LIGHTS:
        if spec["type"] == 'SUN':
            lights.append(replace(sun(spec["rotation"], spec["energy"], spec["angle"]),
                                  color=spec["color"]))  # fmt: skip
        else:
            position, radius = spec["location"], spec["shadow_soft_size"]
            lights.append(Light(spec["type"], spec["color"], spec["energy"], position=position,
                                size=radius))  # fmt: skip
    return _frame(demo.scene_tree(), cam, lights, size)


def scenes() -> dict[str, BenchScene]:
    s2 = s2_menger()
    return {
        "S1_primitives": s1_primitives(),
        "S2_menger": s2,
        "S3_mandelbulb": s3_mandelbulb(),
        "S4_repetition": s4_repetition(),
        "S5_menger_faceon": s5_menger_faceon(),
        "S2_menger_1080p": s2_menger((1920, 1080)),
    }


def with_settings(scene: BenchScene, **changes) -> BenchScene:
    """The same scene and frame with some tracing settings changed."""
    settings = replace(scene.frame.settings, **changes)
    return replace(scene, frame=replace(scene.frame, settings=settings))


def final_quality(scene: BenchScene) -> BenchScene:
    """S2_menger_final: the same frame at 4 samples per pixel, everything on."""
    return with_settings(scene, samples=4)


def hart(scene: BenchScene) -> BenchScene:
    """The Hart baseline: the same shader with every acceleration off."""
    return with_settings(scene, accelerate=False)


def ground_truth(scene: BenchScene) -> BenchScene:
    """The quality reference (issue 13): 64 samples in every pixel, acceleration off, a hit
    threshold of 1e-5, and 2,048 steps a ray: at the renderer's 256, 1.1% of S4's pixels ran
    out of steps before they reached the columns near the vanishing point (measured at
    480x270), so the reference was wrong where Hart's own image is."""
    return with_settings(
        scene, samples=64, accelerate=False, epsilon=1e-5, adaptive_threshold=0.0, max_steps=2048
    )
