"""The built-in demo scene as plain data: the scene IR plus camera, lights and world. It is the
seed paper's scene: a Menger sponge with 10 iterations under the LOD operator, a twisted and a
bent body, smooth blends and an infinite repetition fading into the distance, on a floor. The
Blender side (blender/demo.py) turns it into node-editor nodes and objects."""

from __future__ import annotations

from .ir import Node, node


def _at(shape: Node, x: float, y: float, z: float, **transform) -> Node:
    return node("transform", shape, location=(x, y, z), **transform)


def _material(shape: Node, color, **props) -> Node:
    return node("material", shape, base_color=color, **props)


def scene_tree() -> Node:
    floor = _material(node("plane"), (0.5, 0.5, 0.52), roughness=0.7)
    sponge = _material(
        node(
            "lod",
            _at(
                node("menger", half_size=1.2, iterations=10),
                0.0,
                0.6,
                1.2,
                rotation=(0.0, 0.0, 0.55),
            ),
        ),
        (0.9, 0.72, 0.5),
        roughness=0.6,
    )
    twisted = _material(
        _at(
            node(
                "twist",
                node("round_box", half_size=(0.32, 0.32, 1.0), radius=0.05),
                rate=1.4,
                radius=0.46,
            ),
            -2.9,
            0.4,
            1.0,
        ),
        (0.1, 0.55, 0.55),
        roughness=0.35,
    )
    bent = _material(
        _at(
            node("bend", node("box", half_size=(1.0, 0.14, 0.14)), rate=0.9, radius=1.05),
            2.9,
            0.2,
            0.45,
        ),
        (0.75, 0.15, 0.12),
        metallic=1.0,
        roughness=0.3,
        reflectivity=0.3,
    )
    blob = _material(
        node(
            "smooth_union",
            node(
                "smooth_union",
                _at(node("sphere", radius=0.45), -1.1, -2.0, 0.45),
                _at(node("sphere", radius=0.32), -0.55, -2.2, 0.75),
                k=0.3,
            ),
            _at(node("sphere", radius=0.28), -1.5, -2.4, 0.95),
            k=0.3,
        ),
        (0.2, 0.35, 0.9),
        roughness=0.25,
    )
    mirror = _material(
        _at(node("sphere", radius=0.55), 1.35, -2.1, 0.55),
        (0.95, 0.95, 0.95),
        metallic=1.0,
        roughness=0.05,
        reflectivity=0.85,
    )
    columns = _material(
        node(
            "lod",
            node(
                "intersection",
                node(
                    "repeat",
                    _at(node("cylinder", radius=0.22, half_height=1.6), 0.0, 0.0, 1.6),
                    spacing=(3.0, 3.0, 0.0),
                ),
                node("plane", normal=(0.0, -1.0, 0.0), offset=-5.5),
            ),
        ),
        (0.8, 0.8, 0.78),
        roughness=0.5,
    )
    scene = node("smooth_union", floor, blob, k=0.35)
    for body in (sponge, twisted, bent, mirror, columns):
        scene = node("union", scene, body)
    return scene


# fmt: off
CAMERA = {"location": (0.0, -8.6, 2.9), "rotation": (1.33, 0.0, 0.0), "lens": 30.0}
LIGHTS = (
    {"name": "Sun", "type": 'SUN', "energy": 3.5, "color": (1.0, 0.95, 0.88), "angle": 0.06,
     "rotation": (0.85, 0.15, -0.65)},
    {"name": "Fill", "type": 'POINT', "energy": 1200.0, "color": (0.55, 0.7, 1.0),
     "shadow_soft_size": 0.8, "location": (-4.0, -6.0, 5.0)},
)
WORLD_COLOR = (0.16, 0.19, 0.25)
RESOLUTION = (1280, 720)
# fmt: on
