"""The light-transport scenes (issue 15), each built once in one bpy scene for both engines:
our node tree for Spheretracer, and meshes of the very same shapes (a plane, boxes, a finely
tessellated sphere) with Principled BSDF materials for Cycles. Switching the render engine
switches which of the two draws; the lights, the world and the camera are shared.

- outdoor: a floor, a red sphere and a white box under a sun of angle 0.1 rad and a grey-blue
  sky colour;
- cornell: a Cornell box (white, red and green walls) lit by an area light under the ceiling;
- glass: a glass sphere on a checker floor with a point light.
"""

from __future__ import annotations

import math

import numpy as np
from spheretracer.sdf_engine.ir import node

SKY = (0.45, 0.55, 0.7)
CHECKER = 0.5  # the glass scene's checker cells, in metres


class Builder:
    """Adds bodies to the scene tree and, as meshes, to the scene."""

    def __init__(self, scene):
        self.scene = scene
        self.bodies = []

    def _material(self, name: str, color, **props):
        import bpy

        material = bpy.data.materials.new(name)
        if material.node_tree is None:  # 4.5: a material made through bpy.data has no nodes
            material.use_nodes = True
        bsdf = material.node_tree.nodes["Principled BSDF"]
        bsdf.inputs["Base Color"].default_value = (*color, 1.0)
        sockets = {
            "roughness": "Roughness",
            "metallic": "Metallic",
            "specular": "Specular IOR Level",
            "transmission": "Transmission Weight",
            "ior": "IOR",
        }
        for key, value in props.items():
            bsdf.inputs[sockets[key]].default_value = value
        return material, bsdf

    def _mesh(self, obj, material) -> None:
        obj.data.materials.append(material)
        for polygon in obj.data.polygons:
            polygon.use_smooth = len(obj.data.polygons) > 6  # the sphere only

    def floor(self, color, checker=None, **props):
        import bpy

        shape = node("plane")
        material, bsdf = self._material("Floor", color, **props)
        if checker is not None:  # world-space cubes of CHECKER metres, as ours
            tree = material.node_tree
            texture = tree.nodes.new("ShaderNodeTexChecker")
            coordinates = tree.nodes.new("ShaderNodeTexCoord")
            tree.links.new(coordinates.outputs["Object"], texture.inputs["Vector"])
            texture.inputs["Scale"].default_value = 1.0 / CHECKER
            # Cycles' Color1 where the cells' parity is odd (with z in an even cell)
            texture.inputs["Color1"].default_value = (*checker, 1.0)
            texture.inputs["Color2"].default_value = (*color, 1.0)
            tree.links.new(texture.outputs["Color"], bsdf.inputs["Base Color"])
            props = {**props, "pattern": 1, "color_2": checker, "pattern_scale": CHECKER}
            props["object_space"] = False
        # why the floor a quarter cell above z = 0: surface points then never straddle a
        # cell boundary in z, which would flip the checker's parity in either engine
        lift = 0.25 * CHECKER if checker is not None else 0.0
        self.bodies.append(
            node(
                "material",
                node("transform", shape, location=(0.0, 0.0, lift)),
                base_color=color,
                **props,
            )
        )
        bpy.ops.mesh.primitive_plane_add(size=400.0, location=(0.0, 0.0, lift))
        self._mesh(bpy.context.object, material)

    def sphere(self, name, centre, radius, color, **props):
        import bpy

        material, _ = self._material(name, color, **props)
        self.bodies.append(
            node(
                "material",
                node("transform", node("sphere", radius=radius), location=centre),
                base_color=color,
                **props,
            )
        )
        bpy.ops.mesh.primitive_uv_sphere_add(
            segments=192, ring_count=96, radius=radius, location=centre
        )
        self._mesh(bpy.context.object, material)

    def box(self, name, centre, half, color, rotation=0.0, **props):
        import bpy

        material, _ = self._material(name, color, **props)
        self.bodies.append(
            node(
                "material",
                node(
                    "transform",
                    node("box", half_size=half),
                    location=centre,
                    rotation=(0.0, 0.0, rotation),
                ),
                base_color=color,
                **props,
            )
        )
        bpy.ops.mesh.primitive_cube_add(size=2.0, location=centre, rotation=(0, 0, rotation))
        bpy.context.object.scale = half
        self._mesh(bpy.context.object, material)

    def finish(self) -> None:
        from spheretracer.node_tree.build import build_tree

        root = node("join", *self.bodies) if len(self.bodies) > 1 else self.bodies[0]
        self.scene.sdf.node_tree = build_tree("Scene", root)


def _camera(scene, location, target, lens=35.0):
    import bpy
    from mathutils import Vector

    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.location = location
    direction = Vector(target) - Vector(location)
    camera.rotation_euler = direction.to_track_quat('-Z', 'Y').to_euler()
    camera.data.lens = lens
    scene.collection.objects.link(camera)
    scene.camera = camera


def _light(scene, kind, location=(0.0, 0.0, 0.0), rotation=(0.0, 0.0, 0.0), **data):
    import bpy

    light = bpy.data.objects.new(kind.title(), bpy.data.lights.new(kind.title(), kind))
    light.location, light.rotation_euler = location, rotation
    for key, value in data.items():
        setattr(light.data, key, value)
    scene.collection.objects.link(light)


def _world(scene, color) -> None:
    import bpy

    scene.world = bpy.data.worlds.new("World")
    scene.world.color = color
    tree = getattr(scene.world, "node_tree", None)
    if tree is None:  # 4.5: a world made through bpy.data has no nodes until asked
        scene.world.use_nodes = True
        tree = scene.world.node_tree
    tree.nodes["Background"].inputs["Color"].default_value = (*color, 1.0)


def outdoor(b: Builder) -> None:
    b.floor((0.8, 0.8, 0.8), roughness=0.5)
    b.sphere("Red", (-0.7, 0.3, 0.6), 0.6, (0.8, 0.05, 0.05), roughness=0.4)
    b.box("White", (0.75, -0.1, 0.45), (0.45, 0.45, 0.45), (0.8, 0.8, 0.8), 0.5, roughness=0.5)
    _camera(b.scene, (0.0, -5.0, 2.2), (0.0, 0.0, 0.45))
    _light(b.scene, 'SUN', rotation=(0.75, 0.2, 0.9), energy=3.0, angle=0.1)
    _world(b.scene, SKY)


def cornell(b: Builder) -> None:
    white, red, green = (0.73, 0.73, 0.73), (0.65, 0.05, 0.05), (0.12, 0.45, 0.15)
    matte = {"roughness": 1.0, "specular": 0.0}
    t = 0.05  # wall thickness
    b.box("Floor", (0.0, 0.0, -t), (1.0 + t, 1.0 + t, t), white, **matte)
    b.box("Ceiling", (0.0, 0.0, 2.0 + t), (1.0 + t, 1.0 + t, t), white, **matte)
    b.box("Back", (0.0, 1.0 + t, 1.0), (1.0 + t, t, 1.0 + t), white, **matte)
    b.box("Left", (-1.0 - t, 0.0, 1.0), (t, 1.0 + t, 1.0 + t), red, **matte)
    b.box("Right", (1.0 + t, 0.0, 1.0), (t, 1.0 + t, 1.0 + t), green, **matte)
    b.box("Tall", (-0.35, 0.3, 0.6), (0.3, 0.3, 0.6), white, 0.3, **matte)
    b.box("Short", (0.4, -0.3, 0.3), (0.3, 0.3, 0.3), white, -0.3, **matte)
    _camera(b.scene, (0.0, -3.9, 1.0), (0.0, 0.0, 1.0), lens=32.0)
    _light(b.scene, 'AREA', location=(0.0, 0.0, 1.98), energy=60.0, size=0.5)
    _world(b.scene, (0.0, 0.0, 0.0))


def glass(b: Builder) -> None:
    b.floor((0.8, 0.8, 0.8), checker=(0.1, 0.1, 0.1), roughness=0.6)
    centre = (0.0, 0.0, 0.25 * CHECKER + 0.6)
    b.sphere("Glass", centre, 0.6, (1.0, 1.0, 1.0), roughness=0.0, transmission=1.0, ior=1.45)
    _camera(b.scene, (0.0, -4.0, 2.0), (0.0, 0.0, 0.5))
    _light(b.scene, 'POINT', location=(1.5, -1.0, 3.0), energy=400.0, shadow_soft_size=0.1)
    _world(b.scene, (0.05, 0.05, 0.05))


SCENES = {"outdoor": outdoor, "cornell": cornell, "glass": glass}


def build(name: str, size=(160, 90)):
    """A factory-fresh file holding scene `name` for both engines, Spheretracer active and
    set to path trace. -> the scene."""
    import bpy
    from spheretracer.sdf_engine.blender.render_engine import ENGINE_ID

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    b = Builder(scene)
    SCENES[name](b)
    b.finish()
    scene.render.engine = ENGINE_ID
    scene.sdf.integrator = 'PATH'
    return scene


def use_cycles(scene, samples: int, seed: int = 0) -> None:
    """Cycles on the CPU with the bounce limits and clamps ours has, a 1-pixel box filter (our
    pixel's jitter), no adaptive sampling, denoising or glossy filter: its plain estimate."""
    scene.render.engine = 'CYCLES'
    c = scene.cycles
    c.device = 'CPU'
    c.samples = samples
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.seed = seed
    c.blur_glossy = 0.0
    c.max_bounces, c.diffuse_bounces, c.glossy_bounces = 12, 4, 4
    c.transmission_bounces = 12
    c.sample_clamp_direct, c.sample_clamp_indirect = 0.0, 10.0
    c.pixel_filter_type = 'BOX'
    c.filter_width = 1.0
    scene.render.use_persistent_data = False


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    """On the display range: colours clipped to [0, 1] (bench/speed.psnr's measure)."""
    mse = float(np.mean((np.clip(a[..., :3], 0, 1) - np.clip(b[..., :3], 0, 1)) ** 2))
    return 10.0 * math.log10(1.0 / max(mse, 1e-12))
