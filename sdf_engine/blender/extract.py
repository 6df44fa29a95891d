"""Depsgraph -> plain data for the core: camera, film, lights, world. Problems the user must fix
raise `SceneError`; things we approximate become warnings for the render report."""

from __future__ import annotations

import math
from warnings import catch_warnings, simplefilter

import numpy as np

from .. import points
from ..camera import Camera, Film, Panorama, Stereo
from ..frame import MAX_LIGHTS, Light
from ..registry import SceneContext


class SceneError(Exception):
    pass


def tree_of(depsgraph):
    """The scene's node tree as the depsgraph evaluated it (None: none chosen): its animated
    values at the depsgraph's time. Why not the original: a render's depsgraph (motion blur's
    shutter times) does not write its animation back to it."""
    tree = depsgraph.scene.sdf.node_tree
    return tree.evaluated_get(depsgraph) if tree is not None else None


def scene_context_of(depsgraph, used: set[str] | None = None) -> SceneContext:
    """Time and evaluated object matrices for Input nodes (animation and drivers applied).
    `used` collects the names of the objects the tree reads (see undrawn_warning)."""
    scene = depsgraph.scene_eval
    fps = scene.render.fps / scene.render.fps_base
    used = set() if used is None else used

    def object_matrix(obj) -> tuple[float, ...]:
        used.add(obj.name)
        evaluated = obj.evaluated_get(depsgraph)
        return tuple(v for row in evaluated.matrix_world for v in row)

    def object_points(obj):
        used.add(obj.name)
        return points_of(obj, depsgraph)

    def object_grid(obj, resolution: int):
        used.add(obj.name)
        return grid_of(obj, depsgraph, resolution)

    return SceneContext(
        scene.frame_current + scene.frame_subframe,
        fps,
        object_matrix,
        object_points,
        object_grid,
    )


_GRIDS: dict[tuple, object] = {}  # (mesh content hash, resolution) -> grids.Grid, a few kept
KEEP_GRIDS = 8


def grid_of(obj, depsgraph, resolution: int):
    """grids.Placed of an evaluated mesh object (modifiers applied): the grid of its mesh in
    its own space, built once per mesh content and resolution (moving the object reuses it),
    and its world matrix. Raises ValueError for a mesh without faces or with NaN vertices."""
    import hashlib

    from .. import grids

    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        mesh.calc_loop_triangles()
        vertices = np.zeros(len(mesh.vertices) * 3, dtype=np.float32)
        mesh.vertices.foreach_get("co", vertices)
        triangles = np.zeros(len(mesh.loop_triangles) * 3, dtype=np.int32)
        mesh.loop_triangles.foreach_get("vertices", triangles)
    finally:
        evaluated.to_mesh_clear()
    key = (hashlib.sha1(vertices.tobytes() + triangles.tobytes()).hexdigest(), int(resolution))
    grid = _GRIDS.pop(key, None) or grids.from_triangles(vertices, triangles, resolution)
    _GRIDS[key] = grid
    while len(_GRIDS) > KEEP_GRIDS:
        _GRIDS.pop(next(iter(_GRIDS)))
    matrix = tuple(float(v) for row in evaluated.matrix_world for v in row)
    return grids.Placed(grid, matrix)


# Object types with geometry Cycles would draw and this engine does not (it draws its tree).
GEOMETRY_TYPES = {'MESH', 'CURVE', 'SURFACE', 'FONT', 'META', 'VOLUME', 'CURVES', 'POINTCLOUD'}


def undrawn_warning(depsgraph, used: set[str]) -> str | None:
    """A line for the report when the render holds visible geometry objects that the tree
    does not read (as points or a transform): otherwise they would vanish without a word."""
    names = sorted(
        obj.name
        for obj in depsgraph.objects
        if obj.type in GEOMETRY_TYPES and obj.name not in used  # (the render's: visible ones)
    )
    if not names:
        return None
    shown = ", ".join(f'"{n}"' for n in names[:3]) + (" ..." if len(names) > 3 else "")
    return (
        f"{len(names)} mesh, curve, text or volume object(s) are not drawn ({shown}): this "
        "engine renders its node tree only; bring a mesh in with a Mesh Object node, or bake "
        "the tree to a mesh (Render Properties > Bake) for Cycles or EEVEE"
    )


def points_of(obj, depsgraph):
    """The points of an evaluated object, in world space, for Instance on Points: the
    instances its Geometry Nodes (or instancing) make, else its particles (alive ones), else
    its mesh's vertices or its point cloud's points, with their "rotation" (quaternion or
    Euler) and "scale" attributes and the colour attribute. -> (points.Points, notes)."""
    evaluated = obj.evaluated_get(depsgraph)
    world = np.array(evaluated.matrix_world, dtype=np.float64)
    original = obj.original
    instances = [
        np.array(i.matrix_world, dtype=np.float64)
        for i in depsgraph.object_instances
        if i.is_instance and i.parent is not None and i.parent.original == original
    ]
    # why: a curve or text object is drawn as one instance of its own geometry, where it is
    if obj.type not in {'MESH', 'POINTCLOUD'} and len(instances) == 1:
        if np.allclose(instances[0], world):
            instances = []
    if instances:
        return points.cleaned(np.array(instances))
    for system in getattr(evaluated, "particle_systems", ()):
        particles = system.particles
        n = len(particles)
        if n == 0:
            continue
        location, rotation = np.zeros(3 * n), np.zeros(4 * n)
        size, state = np.zeros(n), np.zeros(n, dtype=np.int32)
        particles.foreach_get("location", location)
        particles.foreach_get("rotation", rotation)
        particles.foreach_get("size", size)
        particles.foreach_get("alive_state", state)
        alive = state == 3  # 'ALIVE'; the unborn and the dead are not shown
        matrices = _compose(
            location.reshape(-1, 3), _quaternion(rotation.reshape(-1, 4)), size[:, None]
        )
        return points.cleaned(matrices[alive])  # particles live in world space
    data = evaluated.data
    attributes = getattr(data, "attributes", None)
    if obj.type not in {'MESH', 'POINTCLOUD'} or attributes is None:
        raise ValueError(f"\"{obj.name}\" has no points: use a mesh, a point cloud, an instancer "
                         "or a particle system")  # fmt: skip
    n = len(data.vertices) if obj.type == 'MESH' else len(data.points)
    if n == 0 or attributes.get("position") is None:
        return points.EMPTY, []
    position = _attribute(attributes, "position", n, 3)
    rotation = np.tile(np.eye(3), (n, 1, 1))
    found = attributes.get("rotation")
    if found is not None and found.domain == 'POINT':
        if found.data_type == 'QUATERNION':
            rotation = _quaternion(_attribute(attributes, "rotation", n, 4))
        elif found.data_type == 'FLOAT_VECTOR':
            rotation = _euler(_attribute(attributes, "rotation", n, 3))
    scale = np.ones((n, 3))
    found = attributes.get("scale")
    if found is not None and found.domain == 'POINT':
        width = 3 if found.data_type == 'FLOAT_VECTOR' else 1
        if found.data_type in {'FLOAT', 'FLOAT_VECTOR'}:
            scale = np.broadcast_to(_attribute(attributes, "scale", n, width), (n, 3))
    local = _compose(position, rotation, scale)
    return points.cleaned(world[None] @ local, _colors(data, n))


def _attribute(attributes, name: str, n: int, width: int) -> np.ndarray:
    attribute = attributes[name]
    key = {1: "value", 3: "vector", 4: "value"}[width]
    if attribute.data_type in {'FLOAT_COLOR', 'BYTE_COLOR'}:
        key = "color"
    buffer = np.zeros(n * width, dtype=np.float32)
    attribute.data.foreach_get(key, buffer)
    return buffer.reshape(n, width).astype(np.float64)


def _colors(data, n: int):
    """The point-domain colour attribute: the active one, else one named "color"."""
    candidates = []
    active = getattr(getattr(data, "color_attributes", None), "active_color", None)
    if active is not None:
        candidates.append(active.name)
    candidates.append("color")
    for name in candidates:
        found = data.attributes.get(name)
        if found is not None and found.domain == 'POINT':
            if found.data_type in {'FLOAT_COLOR', 'BYTE_COLOR'}:
                return _attribute(data.attributes, name, n, 4)[:, :3]
            if found.data_type == 'FLOAT_VECTOR':
                return _attribute(data.attributes, name, n, 3)
    return None


def _compose(location, rotation, scale) -> np.ndarray:
    """(N, 4, 4) from (N, 3) locations, (N, 3, 3) rotations and (N, 3) or (N, 1) scales."""
    m = np.zeros((len(location), 4, 4))
    m[:, :3, :3] = rotation * np.asarray(scale)[:, None, :]
    m[:, :3, 3] = location
    m[:, 3, 3] = 1.0
    return m


def _quaternion(q: np.ndarray) -> np.ndarray:
    """(N, 4) quaternions w, x, y, z (Blender's order) -> (N, 3, 3) rotations."""
    q = q / np.maximum(np.linalg.norm(q, axis=1, keepdims=True), 1e-30)
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], 1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], 1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], 1),
        ],
        axis=1,
    )


def _euler(e: np.ndarray) -> np.ndarray:
    """(N, 3) XYZ Euler angles -> (N, 3, 3) rotations, R = Rz Ry Rx (Blender's default)."""
    cx, cy, cz = np.cos(e).T
    sx, sy, sz = np.sin(e).T
    return np.stack(
        [
            np.stack([cy * cz, sx * sy * cz - cx * sz, cx * sy * cz + sx * sz], 1),
            np.stack([cy * sz, sx * sy * sz + cx * cz, cx * sy * sz - sx * cz], 1),
            np.stack([-sy, sx * cy, cx * cy], 1),
        ],
        axis=1,
    )


def film_of(scene) -> Film:
    r = scene.render
    width = int(r.resolution_x * r.resolution_percentage / 100)
    height = int(r.resolution_y * r.resolution_percentage / 100)
    if width < 1 or height < 1:
        raise SceneError(f"the frame is {width}x{height} pixels; set a resolution above zero")
    return Film(width, height, r.pixel_aspect_x, r.pixel_aspect_y)


def camera_of(depsgraph, engine=None) -> Camera:
    """The render's camera. With `engine`, the camera of the view being rendered, as Blender's
    multiview sets it (RenderEngine.active_view_set): the view's own camera object (Multi-View)
    or the stereo eye's matrix and shift (Stereo 3D); a spherical stereo eye offsets each ray
    instead (`Camera.stereo`)."""
    scene = depsgraph.scene_eval
    original = (engine.camera_override if engine is not None else None) or scene.camera
    if original is None:
        raise SceneError("the scene has no active camera (Scene Properties > Camera)")
    obj = original.evaluated_get(depsgraph)
    if obj.type != 'CAMERA':
        raise SceneError(f"the active camera \"{obj.name}\" is a {obj.type.lower()}, not a camera")
    data = obj.data
    matrix, shift_x, stereo = obj.matrix_world, data.shift_x, None
    if engine is not None and scene.render.use_multiview:
        spherical = engine.use_spherical_stereo(original)
        matrix = engine.camera_model_matrix(original, use_spherical_stereo=spherical)
        shift_x = engine.camera_shift_x(original, use_spherical_stereo=spherical)
        if spherical and data.type == 'PANO':
            stereo = _spherical_eye(data.stereo, engine.active_view_get())
    dof = data.dof
    radius, focus = 0.0, 10.0
    if dof.use_dof and data.type in ('PERSP', 'PANO'):
        # Cycles' thin lens: the aperture's radius is half the focal length over the f-stop
        radius = 0.5 * data.lens * 1e-3 / max(dof.aperture_fstop, 1e-6)
        focus = dof.focus_distance
        if dof.focus_object is not None:
            target = dof.focus_object.evaluated_get(depsgraph).matrix_world.translation
            view = -matrix.col[2].xyz.normalized()
            focus = abs(view.dot(target - matrix.translation))
        focus = max(focus, 1e-4)
    return Camera(
        matrix_world=tuple(tuple(row) for row in matrix),
        type=data.type,
        lens=data.lens,
        sensor_width=data.sensor_width,
        sensor_height=data.sensor_height,
        sensor_fit=data.sensor_fit,
        shift_x=shift_x,
        shift_y=data.shift_y,
        ortho_scale=data.ortho_scale,
        clip_start=data.clip_start,
        clip_end=data.clip_end,
        aperture_radius=radius,
        focus_distance=focus,
        aperture_blades=dof.aperture_blades,
        aperture_rotation=dof.aperture_rotation,
        aperture_ratio=dof.aperture_ratio,
        panorama=_panorama_of(data),
        stereo=stereo,
    )


def _panorama_of(data) -> Panorama:
    return Panorama(
        type=data.panorama_type,
        longitude=(data.longitude_min, data.longitude_max),
        latitude=(data.latitude_min, data.latitude_max),
        fisheye_fov=data.fisheye_fov,
        fisheye_lens=data.fisheye_lens,
        polynomial=tuple(getattr(data, f"fisheye_polynomial_k{i}") for i in range(5)),
        cylinder_u=(data.central_cylindrical_range_u_min, data.central_cylindrical_range_u_max),
        cylinder_v=(data.central_cylindrical_range_v_min, data.central_cylindrical_range_v_max),
        cylinder_radius=data.central_cylindrical_radius,
    )


def _spherical_eye(stereo, view: str) -> Stereo:
    """Camera > Stereoscopy of a spherical stereo eye ('left' or 'right'): the interocular
    distance split about the pivot, the convergence plane unless Parallel, the pole merge."""
    distance = stereo.interocular_distance
    left, right = {'LEFT': (0.0, distance), 'RIGHT': (-distance, 0.0)}.get(
        stereo.pivot, (-0.5 * distance, 0.5 * distance)
    )
    merge = (math.pi, math.pi)
    if stereo.use_pole_merge:
        merge = (stereo.pole_merge_angle_from, stereo.pole_merge_angle_to)
    return Stereo(
        offset=right if view == "right" else left,
        convergence=0.0 if stereo.convergence_mode == 'PARALLEL' else stereo.convergence_distance,
        pole_merge=merge,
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
        half_size = (0.0, 0.0)
        if kind == 'AREA':  # Direct: lit from its centre, one-sided; the extent sets the penumbra
            square = data.shape in ('SQUARE', 'DISK')
            half_size = (0.5 * data.size, 0.5 * (data.size if square else data.size_y))
            scale = m.to_scale()  # why: an area light's object scale stretches it
            half_size = (half_size[0] * abs(scale[0]), half_size[1] * abs(scale[1]))
            size = max(half_size)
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
                half_size=half_size,
                axis_x=tuple(m.col[0].xyz.normalized()),
                round=kind == 'AREA' and data.shape in ('DISK', 'ELLIPSE'),
                visible_camera=getattr(obj, "visible_camera", False),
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
