"""Depsgraph -> plain data for the core: camera, film, lights, world. Problems the user must fix
raise `SceneError`; things we approximate become warnings for the render report."""

from __future__ import annotations

import math
from warnings import catch_warnings, simplefilter

from ..camera import Camera, Film
from ..frame import MAX_LIGHTS, Light
from ..registry import SceneContext


class SceneError(Exception):
    pass


def scene_context_of(depsgraph) -> SceneContext:
    """Time and evaluated object matrices for Input nodes (animation and drivers applied)."""
    scene = depsgraph.scene
    fps = scene.render.fps / scene.render.fps_base

    def object_matrix(obj) -> tuple[float, ...]:
        evaluated = obj.evaluated_get(depsgraph)
        return tuple(v for row in evaluated.matrix_world for v in row)

    return SceneContext(scene.frame_current + scene.frame_subframe, fps, object_matrix)


def film_of(scene) -> Film:
    r = scene.render
    width = int(r.resolution_x * r.resolution_percentage / 100)
    height = int(r.resolution_y * r.resolution_percentage / 100)
    if width < 1 or height < 1:
        raise SceneError(f"the frame is {width}x{height} pixels; set a resolution above zero")
    return Film(width, height, r.pixel_aspect_x, r.pixel_aspect_y)


def camera_of(depsgraph) -> Camera:
    scene = depsgraph.scene
    if scene.camera is None:
        raise SceneError("the scene has no active camera (Scene Properties > Camera)")
    obj = scene.camera.evaluated_get(depsgraph)
    if obj.type != 'CAMERA':
        raise SceneError(f"the active camera \"{obj.name}\" is a {obj.type.lower()}, not a camera")
    data = obj.data
    if data.type not in ('PERSP', 'ORTHO'):
        kind = {'PANO': "panoramic"}.get(data.type, data.type.lower())
        raise SceneError(
            f"camera \"{obj.name}\": {kind} cameras are not supported; "
            "use Perspective or Orthographic"
        )
    return Camera(
        matrix_world=tuple(tuple(row) for row in obj.matrix_world),
        type=data.type,
        lens=data.lens,
        sensor_width=data.sensor_width,
        sensor_height=data.sensor_height,
        sensor_fit=data.sensor_fit,
        shift_x=data.shift_x,
        shift_y=data.shift_y,
        ortho_scale=data.ortho_scale,
        clip_start=data.clip_start,
        clip_end=data.clip_end,
    )


def lights_of(depsgraph, warnings: list[str]) -> tuple[Light, ...]:
    lights = []
    for instance in depsgraph.object_instances:
        obj = instance.object
        if obj.type != 'LIGHT':
            continue
        data = obj.data
        m = instance.matrix_world
        kind = data.type
        if kind == 'AREA':  # lit from its centre, one-sided; its extent sets the penumbra
            square = data.shape in ('SQUARE', 'DISK')
            size = 0.5 * max(data.size, data.size if square else data.size_y)
        else:
            size = data.angle if kind == 'SUN' else getattr(data, "shadow_soft_size", 0.0)
        lights.append(
            Light(
                type=kind,
                color=tuple(data.color),
                power=data.energy,
                position=tuple(m.translation),
                direction=tuple(-m.col[2].xyz),
                size=size,
                spot_size=getattr(data, "spot_size", math.pi),
                spot_blend=getattr(data, "spot_blend", 0.15),
            )
        )
    if len(lights) > MAX_LIGHTS:
        warnings.append(f"{len(lights)} lights: only the first {MAX_LIGHTS} are traced")
    return tuple(lights)


def world_output_source(world):
    """(uses nodes, the node linked into the active World Output's Surface or None)."""
    with catch_warnings():
        simplefilter("ignore", DeprecationWarning)  # 5.0 deprecates use_nodes (always on)
        uses_nodes = getattr(world, "use_nodes", True)
    tree = world.node_tree if uses_nodes else None
    if tree is None:
        return False, None
    for node in tree.nodes:
        if node.type == 'OUTPUT_WORLD' and node.is_active_output:
            surface = node.inputs["Surface"]
            return True, (surface.links[0].from_node if surface.is_linked else None)
    return True, None


def zenith_color_of(scene):
    """The sky gradient's zenith colour, or None for a plain background."""
    world = scene.world
    if world is None or not world.sdf.sky_gradient:
        return None
    return tuple(world.sdf.zenith_color)


def world_color_of(scene, warnings: list[str]) -> tuple[float, float, float]:
    """The World's background radiance: its Background node's colour times strength where the
    world uses nodes and nothing is linked into them, else the world's viewport colour."""
    world = scene.world
    if world is None:
        return (0.0, 0.0, 0.0)
    uses_nodes, source = world_output_source(world)
    if not uses_nodes:
        return tuple(world.color)
    if source is None:
        return (0.0, 0.0, 0.0)  # a world whose output has nothing linked emits nothing
    if source.type == 'BACKGROUND':
        color, strength = source.inputs["Color"], source.inputs["Strength"]
        if not color.is_linked and not strength.is_linked:
            return tuple(c * strength.default_value for c in color.default_value[:3])
    warnings.append(
        f"world \"{world.name}\": only a plain Background colour is supported; "
        "using the world's viewport colour"
    )
    return tuple(world.color)
