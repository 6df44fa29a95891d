"""`make demo`: builds the built-in demo scene through the add-on's node API, renders it with
bpy.ops.render.render() and writes out/demo.png, out/demo.exr (multilayer, scene-linear, with
passes) and out/demo.blend. Usage: render_demo.py [--output DIR] [--percentage N]"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from addon_loader import load_addon  # noqa: E402


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--output", type=Path, default=Path("out"))
    parser.add_argument("--percentage", type=int, default=100)
    args = parser.parse_args(argv)
    out = args.output.resolve()
    out.mkdir(parents=True, exist_ok=True)

    addon = load_addon()
    import bpy

    addon.register()
    from spheretracer.sdf_engine.blender.demo import setup_demo_scene
    from spheretracer.sdf_engine.blender.image_formats import use_multilayer_exr, use_png
    from spheretracer.sdf_engine.blender.passes import PASSES, owner_and_name

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    setup_demo_scene(scene)
    scene.render.resolution_percentage = args.percentage
    layer = scene.view_layers[0]
    for spec in PASSES:  # every pass the engine writes goes into demo.exr
        if spec.flag is not None:
            owner, name = owner_and_name(layer, spec.flag)
            setattr(owner, name, True)

    started = time.perf_counter()
    bpy.ops.render.render()
    seconds = time.perf_counter() - started

    result = bpy.data.images["Render Result"]
    settings = scene.render.image_settings
    use_png(settings)
    result.save_render(str(out / "demo.png"), scene=scene)
    use_multilayer_exr(settings)
    result.save_render(str(out / "demo.exr"), scene=scene)
    # The saved file renders to PNGs beside itself: blender -b out/demo.blend -f 1
    use_png(settings)
    scene.render.filepath = "//render/demo_"
    bpy.context.preferences.filepaths.save_version = 0  # why: no demo.blend1 beside it
    bpy.ops.wm.save_as_mainfile(filepath=str(out / "demo.blend"))

    width = scene.render.resolution_x * args.percentage // 100
    height = scene.render.resolution_y * args.percentage // 100
    print(f"Spheretracer demo: {width}x{height} rendered in {seconds:.2f} s")
    for name in ("demo.png", "demo.exr", "demo.blend"):
        print(f"  {out / name}")
    return 0


if __name__ == "__main__":
    status = main(sys.argv[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    # why: bpy 4.5 can hang in its exit-time cleanup after GPU rendering; the work is done
    os._exit(status)
