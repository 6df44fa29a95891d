"""Bake to Mesh and Bake to Volume (Render Properties > Bake, F3, bpy.ops.spheretracer.*): the
scene tree, or the active node's subtree, sampled by the engine's own probe program
(gpu_runtime.PointSampler) and turned into a mesh object or an OpenVDB level set on disk
(sdf_engine/bake.py does the work; this is the Blender side).

The gpu module works in background mode only inside RenderEngine.render (DESIGN.md), so there
a bake runs as the render of a scratch scene (`run_on_gpu`). In a UI session the operator is
modal: a timer advances the bake, the status bar shows its progress, Escape cancels it, and
nothing is added to the file until it has finished."""

from __future__ import annotations

import os
import traceback
from dataclasses import dataclass

import bpy
import numpy as np

from ...node_tree.to_ir import TreeError, convert, convert_node
from .. import bake, codegen, ir
from ..camera import Camera, Film, view_plane
from ..frame import Frame, frame_context
from ..registry import FrameContext
from . import extract, gpu_runtime
from .final import SHADERS  # (one cache a process: a bake's program is kept like a render's)
from .ids import ENGINE_ID
from .properties import BakeProps, settings_of

_JOBS: list = []  # the job the scratch scene's render runs (run_on_gpu)


def take_gpu_job():
    """For RenderEngine.render: the bake waiting for a GPU context, or None (a real render)."""
    return _JOBS.pop() if _JOBS else None


def run_on_gpu(job):
    """job() where the gpu module works: directly in a UI session; in background mode inside
    the render of a scratch scene (a camera and 4x4 pixels; removed afterwards)."""
    if not bpy.app.background:
        return job()
    outcome: dict = {}

    def wrapped():
        try:
            outcome["value"] = job()
        except BaseException as error:  # why: re-raised below, outside the render
            outcome["error"] = error

    scene = bpy.data.scenes.new(".Spheretracer Bake")
    camera = bpy.data.objects.new(".Spheretracer Bake", bpy.data.cameras.new(".Spheretracer Bake"))
    try:
        scene.collection.objects.link(camera)
        scene.camera = camera
        scene.render.engine = ENGINE_ID
        scene.render.resolution_x = scene.render.resolution_y = 4
        _JOBS[:] = [wrapped]
        bpy.ops.render.render(scene=scene.name)
    finally:
        _JOBS.clear()
        data = camera.data
        bpy.data.objects.remove(camera)
        bpy.data.cameras.remove(data)
        bpy.data.scenes.remove(scene)
    if "error" in outcome:
        raise outcome["error"]
    if "value" not in outcome:
        raise bake.BakeError("the GPU is not available here (see the render report)")
    return outcome["value"]


@dataclass
class Setup:
    """What a bake reads from the scene, ready for the GPU."""

    root: ir.Node
    ctx: FrameContext
    frame: Frame
    request: bake.Request
    warnings: list[str]
    name: str

    def sampler(self) -> gpu_runtime.PointSampler:
        """Inside a GPU context: the probe program of the tree, compiled (cached) and bound."""
        slots = gpu_runtime.device_limits().uniform_slots
        program = codegen.generate(self.root, None, probe=True, uniform_slots=slots)
        compiled = SHADERS.get(program)
        return gpu_runtime.PointSampler(
            compiled, self.frame, codegen.pack_params(self.root, self.ctx)
        )


def _camera_box(camera: Camera, film: Film, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """The box around the camera's view up to `reach` (clip end at most)."""
    xmin, xmax, ymin, ymax = view_plane(camera, film)
    far = min(camera.clip_end, reach)
    if camera.type == 'PANO':  # (a panorama may look every way)
        corners = [(x, y, z) for x in (-far, far) for y in (-far, far) for z in (-far, far)]
    elif camera.type == 'ORTHO':
        corners = [(x, y, -z) for x in (xmin, xmax) for y in (ymin, ymax) for z in (0.0, far)]
    else:
        corners = [(0.0, 0.0, 0.0)] + [
            (x * far, y * far, -far) for x in (xmin, xmax) for y in (ymin, ymax)
        ]
    m = np.asarray(camera.matrix_world)
    world = np.asarray(corners) @ m[:3, :3].T + m[:3, 3]
    return world.min(axis=0), world.max(axis=0)


UNBOUNDED_REACH = 20.0  # metres of the camera's view an unbounded field is baked to


def setup(context, props) -> Setup:
    """Reads the tree (or the node's subtree), the camera's LOD context and the bake settings.
    Raises TreeError, extract.SceneError or bake.BakeError with the message for the report."""
    scene = context.scene
    depsgraph = context.evaluated_depsgraph_get()
    tree = scene.sdf.node_tree
    scene_context = extract.scene_context_of(depsgraph)
    if props.source == 'NODE':
        node = tree.nodes.get(props.node) if tree is not None and props.node else None
        node = node or (tree.nodes.active if tree is not None else None)
        conversion = convert_node(tree, node, scene_context)
        name = node.name
    else:
        conversion = convert(tree, scene_context)
        name = tree.name
    settings = settings_of(scene)
    film = extract.film_of(scene)
    camera = extract.camera_of(depsgraph) if scene.camera is not None else None
    ctx = frame_context(camera, film, settings) if camera else FrameContext()
    frame = Frame(camera or Camera(tuple(map(tuple, np.eye(4)))), film, settings)
    warnings = list(conversion.warnings)
    limit = (tuple(props.box_min), tuple(props.box_max)) if props.use_box else None
    if limit is None:
        try:
            bake.bake_box(conversion.root, ctx)
        except bake.BakeError:
            if camera is None:
                raise bake.BakeError(
                    "the field is unbounded (an infinite plane or repetition) and the scene "
                    "has no camera: set a box (Bake > Limit to Box)"
                ) from None
            limit = _camera_box(camera, film, UNBOUNDED_REACH)
            warnings.append(
                f"the field is unbounded: baked inside the camera's view up to "
                f"{UNBOUNDED_REACH:g} m (Bake > Limit to Box sets another box)"
            )
    request = bake.Request(
        voxel=props.voxel_size if props.resolution_mode == 'VOXEL' else 0.0,
        triangle_budget=props.triangle_budget if props.resolution_mode == 'TRIANGLES' else 0,
        adaptivity=props.adaptivity,
        memory_limit=int(props.memory_limit * 2**30),
        limit=limit,
    )
    return Setup(conversion.root, ctx, frame, request, warnings, name)


# Scene data ------------------------------------------------------------------------------------
def _material(name: str, material: ir.Node | None):
    """A Principled material like the Material node, its base colour read from the mesh's
    "Color" attribute (the baked base colour, which blends and Point Color vary)."""
    mat = bpy.data.materials.new(name)
    if bpy.app.version < (5, 0, 0):  # (5.0 always uses nodes and deprecates the switch)
        mat.use_nodes = True
    nodes = mat.node_tree.nodes
    bsdf = next(n for n in nodes if n.type == 'BSDF_PRINCIPLED')
    attribute = nodes.new("ShaderNodeAttribute")
    attribute.attribute_name = "Color"
    attribute.location = (bsdf.location.x - 240, bsdf.location.y)
    mat.node_tree.links.new(attribute.outputs["Color"], bsdf.inputs["Base Color"])
    params = material.params if material is not None else {}
    color = params.get("base_color", (0.8, 0.8, 0.8))
    mat.diffuse_color = (*color[:3], 1.0)  # the Solid viewport's
    for key, socket in (("metallic", "Metallic"), ("roughness", "Roughness")):
        if key in params and isinstance(params[key], int | float):
            bsdf.inputs[socket].default_value = params[key]
    emission = params.get("emission")
    if emission is not None and "Emission Color" in bsdf.inputs and max(emission[:3]) > 0.0:
        bsdf.inputs["Emission Color"].default_value = (*emission[:3], 1.0)
        bsdf.inputs["Emission Strength"].default_value = 1.0
    return mat


def _blender_material(node: ir.Node | None, root: ir.Node, warnings: list[str]):
    """(the Blender material a Material node shades with, its Generated box), or None where it
    has none (or the material is gone)."""
    graph = node.params.get("blender_material") if node is not None else None
    material = bpy.data.materials.get(graph.name) if graph is not None else None
    if material is None:
        return None
    if _under_domain(root, node):
        warnings.append(
            f"material \"{material.name}\" is shaded in a moved or deformed space (a node "
            "such as Transform above its Material node): the baked mesh's Generated and "
            "Object coordinates are the world's, so its texture may sit elsewhere"
        )
    return material, graph.generated


def _under_domain(root: ir.Node, target: ir.Node) -> bool:
    """Whether a domain op (Transform, Twist...) lies between the root and `target`."""
    stack = [(root, False)]
    while stack:
        n, moved = stack.pop()
        if n is target:
            return moved
        moved = moved or n.definition.kind.value == "domain"
        stack += [(c, moved) for c in n.inputs]
    return False


def _coordinates(mesh, baked: bake.Mesh, boxes: dict, corners, sizes, warnings) -> None:
    """The coordinates the engine shaded the bodies' Blender materials with, on the mesh: its
    texture space the body's box (Generated, as the engine maps it to [0, 1]^3) and a UV map
    of each face's Generated XY (bodies' UV)."""
    boxes_seen = {tuple(map(tuple, b)) for b in boxes.values()}
    (lo, hi) = next(iter(boxes.values()))
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    if len(boxes_seen) > 1:
        warnings.append(
            "the baked bodies' Blender materials span different boxes; the mesh has one "
            "texture space, the first's (their UV maps are each body's own)"
        )
    mesh.use_auto_texspace = False
    mesh.texspace_location = tuple((lo + hi) / 2.0)
    mesh.texspace_size = tuple(np.maximum((hi - lo) / 2.0, 1e-9))
    face_of_corner = np.repeat(np.arange(len(sizes)), sizes.astype(np.int64))
    corner_slot = baked.face_ids[face_of_corner]
    uv = np.zeros((len(corners), 2))
    points = baked.vertices[corners.astype(np.int64)]
    for slot, (b_lo, b_hi) in boxes.items():
        b_lo, b_hi = np.asarray(b_lo, np.float64), np.asarray(b_hi, np.float64)
        on = corner_slot == slot
        uv[on] = ((points[on] - b_lo) / np.maximum(b_hi - b_lo, 1e-20))[:, :2]
    layer = mesh.uv_layers.new(name="UVMap")
    layer.data.foreach_set("uv", uv.astype(np.float32).ravel())


def mesh_object(context, name: str, baked: bake.Mesh, root: ir.Node, warnings=None):
    """A mesh object in the active collection: smooth shaded, the base colour as the "Color"
    point attribute, material slot i for material index i (the IndexMA pass's): the Material
    node's Blender material itself where it has one, with the coordinates the engine shaded it
    with (_coordinates). Written through the attribute API (why: 10x faster than
    MeshVertex.co and MeshLoop at millions). `warnings` gets what the mesh cannot keep."""
    warnings = [] if warnings is None else warnings
    mesh = bpy.data.meshes.new(name)
    faces = baked.faces
    sizes = np.concatenate([np.full(len(f), f.shape[1]) for f in faces]) if faces else np.zeros(0)
    mesh.vertices.add(len(baked.vertices))
    mesh.loops.add(int(sizes.sum()))
    mesh.polygons.add(len(sizes))
    attributes = mesh.attributes
    attributes["position"].data.foreach_set("vector", baked.vertices.astype(np.float32).ravel())
    corners = np.concatenate([f.ravel() for f in faces]) if faces else np.zeros(0)
    attributes[".corner_vert"].data.foreach_set("value", corners.astype(np.int32))
    starts = np.r_[0, np.cumsum(sizes)[:-1]] if len(sizes) else sizes
    mesh.polygons.foreach_set("loop_start", starts.astype(np.int32))
    materials = ir.materials(root)
    top = int(baked.face_ids.max()) if len(baked.face_ids) else 0
    boxes = {}  # slot -> the Generated box its Blender material was shaded with
    for i in range(max(top, len(materials)) + 1):
        node = materials[i - 1] if 0 < i <= len(materials) else None
        own = _blender_material(node, root, warnings)
        if own is not None:
            boxes[i] = own[1]
        mesh.materials.append(
            own[0] if own else _material(f"{name} {'Default' if i == 0 else i}", node)
        )
    index = attributes.new("material_index", 'INT', 'FACE')
    index.data.foreach_set("value", baked.face_ids.astype(np.int32))
    if boxes:
        _coordinates(mesh, baked, boxes, corners, sizes, warnings)
    colors = mesh.color_attributes.new("Color", 'FLOAT_COLOR', 'POINT')
    rgba = np.concatenate([baked.colors, np.ones((len(baked.colors), 1))], axis=1)
    colors.data.foreach_set("color", rgba.astype(np.float32).ravel())
    mesh.color_attributes.active_color = colors
    mesh.update(calc_edges=True)
    mesh.shade_smooth()
    obj = bpy.data.objects.new(name, mesh)
    context.collection.objects.link(obj)
    return obj


def volume_object(context, name: str, filepath: str, frames: tuple[int, int] | None):
    """A Volume object reading the .vdb file (or the numbered sequence from its first)."""
    volume = bpy.data.volumes.new(name)
    volume.filepath = bpy.path.relpath(filepath) if bpy.data.filepath else filepath
    if frames is not None:
        volume.is_sequence = True
        volume.frame_start = frames[0]
        volume.frame_duration = frames[1] - frames[0] + 1
    obj = bpy.data.objects.new(name, volume)
    context.collection.objects.link(obj)
    return obj


# Operators -------------------------------------------------------------------------------------
class _BakeOperator(BakeProps):
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return context.scene is not None and context.scene.sdf.node_tree is not None

    def _fill_from_scene(self, context) -> None:
        stored = context.scene.sdf.bake
        for name in _names(type(self)):
            if not self.properties.is_property_set(name) and hasattr(stored, name):
                setattr(self, name, getattr(stored, name))

    def _report_warnings(self, warnings) -> None:
        for warning in warnings:
            self.report({'WARNING'}, f"Spheretracer: {warning}")

    def _fail(self, error: Exception) -> set:
        self.report({'ERROR'}, f"Spheretracer: {error}")
        return {'CANCELLED'}

    # The modal path (a UI session): the bake steps on a timer, Escape cancels.
    def invoke(self, context, event):
        self._fill_from_scene(context)
        try:
            self._setup = setup(context, self)
            self._steps = self.steps(self._setup, self._setup.sampler())
        except (TreeError, extract.SceneError, bake.BakeError, gpu_runtime.ShaderError) as error:
            return self._fail(error)
        self._report_warnings(self._setup.warnings)
        self._timer = context.window_manager.event_timer_add(0.01, window=context.window)
        context.window_manager.modal_handler_add(self)
        context.window_manager.progress_begin(0, 100)
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        if event.type == 'ESC':
            self._finish(context, "Bake cancelled")
            return {'CANCELLED'}
        if event.type != 'TIMER':
            return {'PASS_THROUGH'}
        try:
            done, what = next(self._steps)
        except StopIteration as stop:
            self._finish(context, "")
            return self.apply(context, self._setup, stop.value)
        except (bake.BakeError, gpu_runtime.ShaderError) as error:
            self._finish(context, "")
            return self._fail(error)
        except Exception as error:  # why: the timer and the status text must go in any case
            traceback.print_exc()
            self._finish(context, "")
            return self._fail(f"internal error, please report it: {type(error).__name__}: {error}")
        context.window_manager.progress_update(int(100 * done))
        context.workspace.status_text_set(f"Spheretracer: {what} ({100 * done:.0f}%), Esc cancels")
        return {'RUNNING_MODAL'}

    def _finish(self, context, text: str) -> None:
        context.window_manager.event_timer_remove(self._timer)
        context.window_manager.progress_end()
        context.workspace.status_text_set(None)
        if text:
            self.report({'INFO'}, f"Spheretracer: {text}")

    # The blocking path (Python, `blender -b`): the same steps in one go on the GPU.
    def execute(self, context):
        self._fill_from_scene(context)
        try:
            prepared = setup(context, self)
            self._report_warnings(prepared.warnings)
            result = run_on_gpu(lambda: bake.run(self.steps(prepared, prepared.sampler()), _echo))
        except (TreeError, extract.SceneError, bake.BakeError, gpu_runtime.ShaderError) as error:
            return self._fail(error)
        except Exception as error:  # why: a bake must report, never leave a half-made object
            traceback.print_exc()
            return self._fail(f"internal error, please report it: {type(error).__name__}: {error}")
        return self.apply(context, prepared, result)


def _names(cls) -> list[str]:
    names = []
    for klass in reversed(cls.__mro__):
        names += [n for n in getattr(klass, "__annotations__", {}) if n not in names]
    return names


_ECHOED: list = [None]


def _echo(done: float, what: str) -> None:
    """Progress on the console of a background bake, a line per step and tenth."""
    line = (what, int(10 * done))
    if bpy.app.background and line != _ECHOED[0]:
        _ECHOED[0] = line
        print(f"Spheretracer bake: {what} {100 * done:.0f}%", flush=True)


class SPHERETRACER_OT_bake_mesh(_BakeOperator, bpy.types.Operator):
    """Turn the Spheretracer scene (or the active node's subtree) into a mesh object, with the
    base colour as a colour attribute and a material slot per Material node (its Blender
    material, where it has one)"""

    bl_idname = "spheretracer.bake_mesh"
    bl_label = "Bake to Mesh"

    def steps(self, prepared: Setup, sampler):
        return bake.bake_mesh(sampler, prepared.root, prepared.ctx, prepared.request)

    def apply(self, context, prepared: Setup, baked) -> set:
        if baked is None or not baked.faces:
            return self._fail(bake.BakeError("the bake found no surface inside the box"))
        notes: list[str] = []
        obj = mesh_object(context, f"{prepared.name} Baked", baked, prepared.root, notes)
        for note in notes:
            self.report({'WARNING'}, f"Spheretracer: {note}")
        for other in context.view_layer.objects.selected:
            other.select_set(False)
        obj.select_set(True)
        context.view_layer.objects.active = obj
        self.report(
            {'INFO'},
            f"Spheretracer: baked \"{obj.name}\": {len(baked.vertices)} vertices, "
            f"{baked.triangle_count} triangles",
        )
        return {'FINISHED'}


class SPHERETRACER_OT_bake_volume(_BakeOperator, bpy.types.Operator):
    """Write the Spheretracer scene (or the active node's subtree) as an OpenVDB level set and
    add a Volume object that reads it (a frame range writes a numbered sequence)"""

    bl_idname = "spheretracer.bake_volume"
    bl_label = "Bake to Volume"

    filepath: bpy.props.StringProperty(name="File", subtype='FILE_PATH')
    use_frame_range: bpy.props.BoolProperty(name="Frame Range")

    def steps(self, prepared: Setup, sampler):
        return bake.bake_level_set(sampler, prepared.root, prepared.ctx, prepared.request)

    def execute(self, context):
        self._fill_from_scene(context)
        path = bpy.path.abspath(self.filepath or "//bake/volume.vdb")
        if not path.lower().endswith(".vdb"):
            path += ".vdb"
        if not os.path.isabs(path):
            return self._fail(bake.BakeError("save the file first, or give an absolute path"))
        scene = context.scene
        frames = (scene.frame_start, scene.frame_end) if self.use_frame_range else None
        current = scene.frame_current
        try:
            vdb = bake.openvdb_module()
            os.makedirs(os.path.dirname(path), exist_ok=True)
            written = []
            for f in range(frames[0], frames[1] + 1) if frames else [None]:
                if f is not None:
                    scene.frame_set(f)
                prepared = setup(context, self)
                if not written:
                    self._report_warnings(prepared.warnings)
                grid, _ = run_on_gpu(lambda p=prepared: bake.run(self.steps(p, p.sampler()), _echo))
                target = path if f is None else f"{path[:-4]}_{f:04d}.vdb"
                vdb.write(target, [grid])
                written.append(target)
        except (TreeError, extract.SceneError, bake.BakeError, gpu_runtime.ShaderError) as error:
            return self._fail(error)
        except OSError as error:
            return self._fail(bake.BakeError(f"cannot write {path}: {error.strerror}"))
        finally:
            if frames and scene.frame_current != current:
                scene.frame_set(current)
        obj = volume_object(context, f"{prepared.name} Volume", written[0], frames)
        self.report({'INFO'}, f"Spheretracer: wrote {len(written)} .vdb file(s), \"{obj.name}\"")
        return {'FINISHED'}

    def invoke(self, context, event):  # (a sequence of frames is one blocking job per frame)
        return self.execute(context)


class SDF_PT_render_bake(bpy.types.Panel):
    bl_label = "Bake"
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "render"
    bl_options = {'DEFAULT_CLOSED'}
    COMPAT_ENGINES = {ENGINE_ID}

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        stored = context.scene.sdf.bake
        layout.prop(stored, "source")
        layout.prop(stored, "resolution_mode")
        layout.prop(
            stored, "voxel_size" if stored.resolution_mode == 'VOXEL' else "triangle_budget"
        )
        layout.prop(stored, "adaptivity")
        layout.prop(stored, "memory_limit")
        layout.prop(stored, "use_box")
        if stored.use_box:
            layout.prop(stored, "box_min")
            layout.prop(stored, "box_max")
        layout.operator(SPHERETRACER_OT_bake_mesh.bl_idname, icon='MESH_DATA')
        layout.separator()
        layout.prop(stored, "filepath")
        layout.prop(stored, "use_frame_range")
        layout.operator(SPHERETRACER_OT_bake_volume.bl_idname, icon='VOLUME_DATA')


def _draw_render_menu(self, context):
    """Topbar > Render: where F3 finds the bakes (it searches menus)."""
    if context.engine == ENGINE_ID:
        self.layout.separator()
        self.layout.operator(SPHERETRACER_OT_bake_mesh.bl_idname, icon='MESH_DATA')
        self.layout.operator(SPHERETRACER_OT_bake_volume.bl_idname, icon='VOLUME_DATA')


CLASSES = (SPHERETRACER_OT_bake_mesh, SPHERETRACER_OT_bake_volume, SDF_PT_render_bake)


def register() -> None:
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.TOPBAR_MT_render.append(_draw_render_menu)


def unregister() -> None:
    bpy.types.TOPBAR_MT_render.remove(_draw_render_menu)
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
