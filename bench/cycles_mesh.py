"""The cycles_mesh baseline (issue 6): what a Blender user does today for S2_menger. A level-4
Menger sponge as a mesh (20^4 cubes, 1.92M triangles, built with numpy) on the same floor under
the same sun and camera, rendered by Cycles on the CPU at 16 samples, 960x540. Run by
bench/speed.py in a fresh interpreter; prints one JSON line."""

from __future__ import annotations

import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT))
from addon_loader import load_addon  # noqa: E402

load_addon()
from bench import scenes as bench_scenes  # noqa: E402

LEVEL = 4
FRAMES = 3  # why not 5: each frame takes tens of seconds; the median of 3 is stable enough


def menger_cubes(level: int) -> tuple[np.ndarray, float]:
    """Centres of the sub-cubes of a Menger sponge of half size 1, and their half size."""
    offsets = np.array(
        [
            (x, y, z)
            for x in (-1, 0, 1)
            for y in (-1, 0, 1)
            for z in (-1, 0, 1)
            if (x == 0) + (y == 0) + (z == 0) <= 1
        ],
        dtype=np.float64,
    )  # the 20 of 27 that stay
    centres, size = np.zeros((1, 3)), 1.0
    for _ in range(level):
        size /= 3.0
        centres = (centres[:, None, :] + 2.0 * size * offsets[None]).reshape(-1, 3)
    return centres, size


def cube_mesh(centres: np.ndarray, half: float) -> tuple[np.ndarray, np.ndarray]:
    corners = np.array([(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    quads = np.array(
        [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    )
    verts = (centres[:, None, :] + half * corners[None]).reshape(-1, 3)
    faces = (quads[None] + 8 * np.arange(len(centres))[:, None, None]).reshape(-1, 4)
    return verts, faces


def camera_and_sun(scene, frame) -> None:
    """A bench frame's camera and its first light (a sun) as Blender objects in `scene`."""
    import bpy
    from mathutils import Matrix, Vector

    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.matrix_world = Matrix(frame.camera.matrix_world)
    camera.data.lens = frame.camera.lens
    scene.collection.objects.link(camera)
    scene.camera = camera
    light = frame.lights[0]
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", 'SUN'))
    sun.data.energy, sun.data.angle = light.power, light.size
    direction = Vector(-np.asarray(light.direction))
    sun.rotation_euler = direction.to_track_quat('Z', 'Y').to_euler()  # it shines down -Z
    scene.collection.objects.link(sun)


def menger_object(scene):
    """The level-LEVEL sponge as a mesh object in `scene`, where S2's sponge stands."""
    import bpy

    centres, half = menger_cubes(LEVEL)
    verts, faces = cube_mesh(centres + (0.0, 0.0, 1.0), half)
    mesh = bpy.data.meshes.new("Menger")
    mesh.vertices.add(len(verts))
    mesh.vertices.foreach_set("co", verts.astype(np.float32).ravel())
    mesh.loops.add(faces.size)
    mesh.loops.foreach_set("vertex_index", faces.astype(np.int32).ravel())
    mesh.polygons.add(len(faces))
    mesh.polygons.foreach_set("loop_start", (4 * np.arange(len(faces))).astype(np.int32))
    mesh.update()
    sponge = bpy.data.objects.new("Menger", mesh)
    scene.collection.objects.link(sponge)
    return sponge


def main() -> int:
    import bpy

    scene_data = bench_scenes.s2_menger()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = 'CYCLES'
    scene.cycles.device = 'CPU'
    scene.cycles.samples = 16
    scene.cycles.use_denoising = False
    scene.cycles.max_bounces = 2  # one reflection, as S2
    scene.render.resolution_x, scene.render.resolution_y = bench_scenes.SIZE
    scene.render.resolution_percentage = 100

    built = time.perf_counter()
    sponge = menger_object(scene)
    build_s = time.perf_counter() - built
    bpy.ops.mesh.primitive_plane_add(size=200.0)

    camera_and_sun(scene, scene_data.frame)
    scene.render.filepath = str(ROOT / "out" / "bench" / "cycles_mesh.png")

    times = []
    for _ in range(FRAMES):
        started = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        times.append(1e3 * (time.perf_counter() - started))
    print(
        json.dumps(
            {
                "ms_median": statistics.median(times),
                "ms_all": times,
                "triangles": 2 * len(sponge.data.polygons),  # quads
                "samples": scene.cycles.samples,
                "size": list(bench_scenes.SIZE),
                "mesh_build_s": build_s,
                "threads": os.cpu_count(),
            }
        )
    )
    sys.stdout.flush()
    os._exit(0)  # why: bpy 4.5 can hang at exit; the result is printed


if __name__ == "__main__":
    main()
