"""The built-in demo scene as plain data: the scene IR plus camera, lights and world. The
Blender side (blender/demo.py) turns it into node-editor nodes and objects."""

from __future__ import annotations

from .ir import Node, node


def _at(shape: Node, x: float, y: float, z: float, **transform) -> Node:
    return node("transform", shape, location=(x, y, z), **transform)


def _material(shape: Node, color, **props) -> Node:
    return node("material", shape, base_color=color, **props)


def scene_tree() -> Node:
    """A floor with a carved cube, a smooth blob, a mirror ball, a golden torus and a column."""
    floor = _material(node("plane"), (0.55, 0.55, 0.58), roughness=0.8)
    carved = _material(
        node("difference", node("box", half_size=(0.6, 0.6, 0.6)), node("sphere", radius=0.78)),
        (0.85, 0.32, 0.12),
        roughness=0.45,
    )
    blob = _material(
        node(
            "smooth_union",
            _at(node("sphere", radius=0.55), 0.0, 0.0, 0.3),
            _at(
                node("box", half_size=(0.35, 0.35, 0.35)), 0.55, 0.1, 0.75, rotation=(0.4, 0.3, 0.6)
            ),
            k=0.35,
        ),
        (0.15, 0.45, 0.85),
        roughness=0.3,
    )
    mirror = _material(
        node("sphere", radius=0.7),
        (0.95, 0.95, 0.95),
        metallic=1.0,
        roughness=0.05,
        reflectivity=0.85,
    )
    torus = _material(
        node("torus", major_radius=0.55, minor_radius=0.17),
        (1.0, 0.71, 0.29),
        metallic=1.0,
        roughness=0.25,
        reflectivity=0.4,
    )
    column = _material(node("cylinder", radius=0.28, half_height=0.9), (0.9, 0.9, 0.88))
    bodies = [
        _at(carved, -1.6, 0.4, 0.6, rotation=(0.0, 0.0, 0.5)),
        _at(blob, 0.4, -0.9, 0.3),
        _at(mirror, 1.9, 0.9, 0.7),
        _at(torus, -0.2, 1.7, 0.55, rotation=(1.1, 0.0, 0.3)),
        _at(column, 3.2, -0.6, 0.9),
    ]
    scene = floor
    for body in bodies:
        scene = node("union", scene, body)
    return scene


# fmt: off
CAMERA = {"location": (6.3, -5.6, 3.4), "rotation": (1.2, 0.0, 0.83), "lens": 36.0}
LIGHTS = (
    {"name": "Sun", "type": 'SUN', "energy": 3.5, "color": (1.0, 0.96, 0.9), "angle": 0.09,
     "rotation": (0.75, 0.1, -0.7)},
    {"name": "Fill", "type": 'POINT', "energy": 900.0, "color": (0.55, 0.7, 1.0),
     "shadow_soft_size": 0.6, "location": (-3.5, -4.0, 4.0)},
)
WORLD_COLOR = (0.16, 0.19, 0.25)
RESOLUTION = (1280, 720)
# fmt: on
