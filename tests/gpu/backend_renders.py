"""Renders the demo scene and the speed benchmark's scenes (bench/scenes.py) on one GPU
backend, in a process of its own (the backend is chosen once per process, before the first
GPU context: tools/gpu_backend.py), to multilayer EXRs: tests/gpu/test_vulkan.py runs it once
on OpenGL and once on Vulkan and compares the images. Prints one JSON line last: the backend
each render ran on, as the gpu module reports it, and the seconds per scene.
Usage: backend_renders.py opengl|vulkan OUT_DIR [--size W H] [--demo-percentage N]"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT / "tools"), str(ROOT), str(ROOT / "tests")]
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="spheretracer-user-"))

# (S2_menger_1080p is S2 at another size)
BENCH_SCENES = ("S1_primitives", "S2_menger", "S3_mandelbulb", "S4_repetition", "S5_menger_faceon")


def bench_scene(data, size):
    """A bench scene (plain data) as a bpy scene: its tree, camera, sun, world and the
    tracing settings it sets."""
    import bpy
    from mathutils import Matrix, Vector
    from spheretracer.node_tree.build import build_tree
    from spheretracer.sdf_engine.blender.render_engine import ENGINE_ID
    from support import set_world_color

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = ENGINE_ID
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.sdf.node_tree = build_tree("Scene", data.root)
    frame = data.frame
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.matrix_world = Matrix(frame.camera.matrix_world)
    camera.data.lens = frame.camera.lens
    scene.collection.objects.link(camera)
    scene.camera = camera
    for k, light in enumerate(frame.lights):
        assert light.type == 'SUN', "the bench scenes are lit by suns"
        sun = bpy.data.objects.new(f"Sun{k}", bpy.data.lights.new(f"Sun{k}", 'SUN'))
        sun.data.energy, sun.data.angle, sun.data.color = light.power, light.size, light.color
        towards_sun = Vector([-c for c in light.direction])
        sun.rotation_euler = towards_sun.to_track_quat('Z', 'Y').to_euler()  # it shines down -Z
        scene.collection.objects.link(sun)
    scene.world = bpy.data.worlds.new("World")
    set_world_color(scene, frame.world_color)
    scene.sdf.samples = frame.settings.samples
    scene.sdf.bounces = frame.settings.bounces
    return scene


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("backend")
    parser.add_argument("out", type=Path)
    parser.add_argument("--size", type=int, nargs=2, default=(160, 90))
    parser.add_argument("--demo-percentage", type=int, default=50)
    parser.add_argument("--only", nargs="*", default=None)
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    import gpu_backend

    gpu_backend.select_backend(args.backend)
    from addon_loader import load_addon

    addon = load_addon()
    import bpy

    addon.register()
    import gpu
    from spheretracer.sdf_engine.blender.demo import setup_demo_scene
    from support import render_passes, run_in_gpu_context

    from bench import scenes as bench_scenes

    def demo():
        bpy.ops.wm.read_factory_settings(use_empty=True)
        scene = bpy.context.scene
        setup_demo_scene(scene)
        scene.render.resolution_percentage = args.demo_percentage
        return scene

    makers = {"demo": demo}
    for name in BENCH_SCENES:
        makers[name] = lambda name=name: bench_scene(getattr(bench_scenes, name.lower())(),
                                                     args.size)  # fmt: skip
    seconds = {}
    for name, make in makers.items():
        if args.only and name not in args.only:
            continue
        scene = make()
        layer = scene.view_layers[0]
        layer.use_pass_z = layer.use_pass_normal = True  # evidence: where a difference lies
        started = time.perf_counter()
        render_passes(scene, args.out / f"{name}.exr")
        seconds[name] = round(time.perf_counter() - started, 2)
    # the backend the renders ran on: a GPU context exists only inside a render
    backend, renderer = run_in_gpu_context(
        [lambda: (gpu.platform.backend_type_get(), gpu.platform.renderer_get())]
    )[0]
    print(json.dumps({"backend": backend, "renderer": renderer, "seconds": seconds}))
    return 0


if __name__ == "__main__":
    import traceback

    try:
        status = main(sys.argv[1:])
    except BaseException:  # why: a normal exit could hang in bpy 4.5 (below), hiding the error
        traceback.print_exc()
        status = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)  # why: bpy 4.5 can hang in its exit-time cleanup after GPU rendering
