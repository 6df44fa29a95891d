"""Sets up the built-in demo scene in a Blender scene: node tree, camera, lights, world."""

from __future__ import annotations

import bpy

from ...node_tree.build import build_tree
from .. import demo
from .ids import ENGINE_ID


def setup_demo_scene(scene) -> None:
    scene.render.engine = ENGINE_ID
    scene.sdf.node_tree = build_tree("Spheretracer Demo", demo.scene_tree())
    scene.render.resolution_x, scene.render.resolution_y = demo.RESOLUTION
    scene.render.resolution_percentage = 100

    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.location = demo.CAMERA["location"]
    camera.rotation_euler = demo.CAMERA["rotation"]
    camera.data.lens = demo.CAMERA["lens"]
    scene.collection.objects.link(camera)
    scene.camera = camera

    for spec in demo.LIGHTS:
        data = bpy.data.lights.new(spec["name"], spec["type"])
        obj = bpy.data.objects.new(spec["name"], data)
        for key, value in spec.items():
            if key in ("location", "rotation"):
                setattr(obj, "rotation_euler" if key == "rotation" else key, value)
            elif key not in ("name", "type"):
                setattr(data, key, value)
        scene.collection.objects.link(obj)

    world = bpy.data.worlds.new("Spheretracer World")
    world.color = demo.WORLD_COLOR
    if world.node_tree is not None:  # 5.0 gives new worlds a Background node
        world.node_tree.nodes["Background"].inputs["Color"].default_value = (*demo.WORLD_COLOR, 1)
    scene.world = world
