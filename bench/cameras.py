"""`make bench` (cameras part, issue 16): the demo scene through its own camera, perspective at
1280x720, equirectangular (the whole sphere around the same point) at 4096x2048 and the
perspective's view through the equirectangular mapping at 1280x720, each rendered by
bpy.ops.render.render() into memory (plain samples: Coverage Off). The cost per pixel of
each, in one process, alternating, the fastest of `--repeat` renders (the shader is compiled
once, by a warm-up render: the camera is frame data, so all cameras share it), and the steps a
primary ray takes.

Writes the "cameras" section of bench/results.json. Usage:
cameras.py [--repeat N] [--scale F] (F scales both frames, for a quick look)"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT))
from addon_loader import load_addon  # noqa: E402

ADDON = load_addon()
from bench.machine import cpu_model, store  # noqa: E402

CAMERAS = {  # name -> (camera type, panorama type, frame size)
    "perspective": ('PERSP', None, (1280, 720)),
    "equirectangular": ('PANO', 'EQUIRECTANGULAR', (4096, 2048)),
    # the perspective's own view through the equirectangular mapping: the same content, so
    # the ratio is the mapping's own cost (a whole sphere is mostly sky and floor)
    "equirectangular_same_view": ('PANO', 'EQUIRECTANGULAR', (1280, 720)),
}
TARGET = 1.5  # equirectangular cost per pixel at most this many times the perspective one's


def _setup(scene, name: str, scale: float) -> int:
    kind, panorama, (width, height) = CAMERAS[name]
    scene.camera.data.type = kind
    if panorama:
        data = scene.camera.data
        data.panorama_type = panorama
        half_x, half_y = (0.5, 0.5 * height / width) if name.endswith("same_view") else (0, 0)
        if half_x:  # the perspective lens' angles: its sensor spans the width
            half_x *= data.sensor_width / data.lens
            half_y *= data.sensor_width / data.lens
            data.longitude_min, data.longitude_max = -math.atan(half_x), math.atan(half_x)
            data.latitude_min, data.latitude_max = -math.atan(half_y), math.atan(half_y)
        else:
            data.longitude_min, data.longitude_max = -math.pi, math.pi
            data.latitude_min, data.latitude_max = -0.5 * math.pi, 0.5 * math.pi
    scene.render.resolution_x = max(1, round(width * scale))
    scene.render.resolution_y = max(1, round(height * scale))
    scene.render.resolution_percentage = 100
    return scene.render.resolution_x * scene.render.resolution_y


def _render(bpy) -> float:
    started = time.perf_counter()
    bpy.ops.render.render()
    return time.perf_counter() - started


def _steps(bpy, scene) -> float:
    """Mean steps of a primary ray (the Steps pass), from the render just made."""
    result = bpy.data.images["Render Result"]
    path = Path(bpy.app.tempdir) / "cameras_steps.exr"
    from spheretracer.sdf_engine.blender.image_formats import use_multilayer_exr

    use_multilayer_exr(scene.render.image_settings)
    result.save_render(str(path), scene=scene)
    sys.path.insert(0, str(ROOT / "tests"))
    from support import read_exr

    return float(read_exr(path)["Steps"][..., 0].mean())


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--scale", type=float, default=1.0)
    args = parser.parse_args(argv)
    ADDON.register()
    import bpy
    from spheretracer.sdf_engine.blender.demo import setup_demo_scene

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    setup_demo_scene(scene)
    # plain samples, as in every run before Coverage's Auto (the demo's sponge is under a LOD
    # node): this part compares cameras, and coverage's cost is image_quality's to measure
    scene.sdf.coverage = 'OFF'
    scene.view_layers[0].sdf.use_pass_steps = True
    _setup(scene, "perspective", 0.1)
    _render(bpy)  # the warm-up: the shader's compile
    seconds = {name: [] for name in CAMERAS}
    pixels, steps, sizes = {}, {}, {}
    for _ in range(args.repeat):
        for name in CAMERAS:
            pixels[name] = _setup(scene, name, args.scale)
            sizes[name] = [scene.render.resolution_x, scene.render.resolution_y]
            seconds[name].append(_render(bpy))
            steps[name] = _steps(bpy, scene)
    result = {"cpu": cpu_model(), "gpu": _renderer(bpy), "cases": {}}
    for name in CAMERAS:
        best = min(seconds[name])
        result["cases"][name] = {
            "size": sizes[name],
            "seconds": round(best, 3),
            "us_per_pixel": round(1e6 * best / pixels[name], 4),
            "steps_per_ray": round(steps[name], 2),
        }
    cases = result["cases"]
    ratio = cases["equirectangular"]["us_per_pixel"] / cases["perspective"]["us_per_pixel"]
    result["equirectangular_per_pixel_vs_perspective"] = round(ratio, 3)
    same = cases["equirectangular_same_view"]["us_per_pixel"] / cases["perspective"]["us_per_pixel"]
    result["same_view_per_pixel_vs_perspective"] = round(same, 3)
    result["targets"] = {f"cost per pixel <= {TARGET}x the perspective's": bool(ratio <= TARGET)}
    if args.scale == 1.0:
        store("cameras", result)
    print(f"{'camera':<26} {'size':>11} {'s':>7} {'us/px':>8} {'steps':>7}")
    for name, case in cases.items():
        size = "x".join(map(str, case["size"]))
        print(
            f"{name:<26} {size:>11} {case['seconds']:>7.2f} {case['us_per_pixel']:>8.3f} "
            f"{case['steps_per_ray']:>7.1f}"
        )
    print(f"equirectangular per pixel / perspective: {ratio:.2f} (target <= {TARGET})")
    print(f"the same view through the equirectangular mapping / perspective: {same:.2f}")
    return 0


def _renderer(bpy) -> str:
    try:
        import gpu

        return gpu.platform.renderer_get()
    except Exception:  # (outside a GPU context in background mode)
        return "unknown"


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
