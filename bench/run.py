"""`make bench`: a viewport session as an artist has it. The demo scene in a 1280x720 viewport:
120 frames orbiting the camera, a slider drag, adding and linking a node, then waiting for the
image to converge. It drives the real viewport session (sdf_engine/blender/viewport.py) from
explicit matrices into an offscreen framebuffer inside RenderEngine.render(), since pip bpy has
no window. Writes the "viewport" section of bench/results.json (other sections are kept) and
prints a table.

Mesa's on-disk shader cache is off unless --shader-cache: a shader compiled by an earlier run
would otherwise make the topology edit look free. Usage: run.py [--frames N] [--size WxH]"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT))
from bench.machine import cpu_model, store  # noqa: E402

# The targets on llvmpipe, 2 cores, 1280x720 (issue 5): metric -> (as text, test).
TARGETS = {
    "fps_effective": (">= 30", lambda v: v >= 30),
    "value_edit_recompiles": ("== 0", lambda v: v == 0),
    "topology_edit_ms": ("<= 200", lambda v: v <= 200),
    "converge_s": ("<= 3", lambda v: v <= 3),
}


def simulate(engine, size: tuple[int, int], frames: int) -> dict:
    """The session, inside a GPU context; -> the measurements."""
    import bpy
    import gpu
    from mathutils import Euler, Matrix
    from spheretracer.node_tree.nodes import node_idname
    from spheretracer.sdf_engine import demo
    from spheretracer.sdf_engine.blender import display, final, viewport
    from spheretracer.sdf_engine.blender.view import View, _rows

    scene = bpy.context.scene
    depsgraph = bpy.context.evaluated_depsgraph_get()
    projection = _rows(
        scene.camera.evaluated_get(depsgraph).calc_matrix_camera(depsgraph, x=size[0], y=size[1])
    )
    start = (
        Matrix.Translation(demo.CAMERA["location"])
        @ Euler(demo.CAMERA["rotation"]).to_matrix().to_4x4()
    )

    def orbit(angle: float) -> View:
        """The demo camera turned about the world Z axis by `angle`."""
        world = Matrix.Rotation(angle, 4, 'Z') @ start
        return View(_rows(world.inverted()), projection, *size)

    load_before = os.getloadavg()[0]  # other work on the machine slows llvmpipe
    session = viewport.ViewportSession(engine)
    cache = final.SHADERS
    target = display.Offscreen(*size)

    def draw(view) -> tuple[bool, float]:
        started = time.perf_counter()
        more = viewport.draw_offscreen(session, view, target, scene)
        return more, time.perf_counter() - started

    def sync() -> None:
        session.sync(bpy.context.evaluated_depsgraph_get())

    started = time.perf_counter()
    sync()
    draw(orbit(0.0))
    first_compile = time.perf_counter() - started

    # 1. Orbit: a quarter turn in `frames` frames, each a new view.
    times, scales = [], []
    started = time.perf_counter()
    for i in range(frames):
        _, seconds = draw(orbit(0.5 * math.pi * (i + 1) / frames))
        times.append(seconds)
        scales.append(session.scale)
    orbit_s = time.perf_counter() - started
    view = orbit(0.5 * math.pi)

    # 2. A slider drag: the mirror ball's radius, a new value every frame.
    tree = scene.sdf.node_tree
    ball = next(n for n in tree.nodes if n.bl_idname == node_idname("sphere"))
    radius = ball.inputs["radius"].default_value
    compiles = cache.compiles
    started = time.perf_counter()
    for i in range(30):
        ball.inputs["radius"].default_value = radius * (1.0 + 0.3 * math.sin(i / 5.0))
        sync()
        draw(view)
    edit_s = time.perf_counter() - started
    value_edit_recompiles = cache.compiles - compiles

    # 3. A topology edit: a Round node inserted before the Scene Output.
    output = tree.nodes["Scene Output"]
    started = time.perf_counter()
    rounded = tree.nodes.new(node_idname("round"))
    tree.links.new(output.inputs[0].links[0].from_socket, rounded.inputs["shape"])
    tree.links.new(rounded.outputs["shape"], output.inputs[0])
    sync()
    new_key, old_key = session.pending.key, session.drawn_key
    topology_frames = 0
    while session.drawn_key != new_key:
        draw(view)
        topology_frames += 1
    topology_edit_ms = 1000.0 * (time.perf_counter() - started)
    assert session.drawn_key != old_key

    # 4. Idle: progressive refinement until the last sample.
    started = time.perf_counter()
    converge_frames = 1
    while draw(view)[0]:
        converge_frames += 1
    converge_s = time.perf_counter() - started

    times_ms = sorted(1000.0 * t for t in times)
    return {
        "fps_effective": frames / orbit_s,
        "value_edit_recompiles": value_edit_recompiles,
        "topology_edit_ms": topology_edit_ms,
        "converge_s": converge_s,
        "gl_renderer": gpu.platform.renderer_get(),
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "size": list(size),
        "orbit_frames": frames,
        "orbit_frame_ms_median": statistics.median(times_ms),
        "orbit_frame_ms_p95": times_ms[int(0.95 * (len(times_ms) - 1))],
        "orbit_preview_scale_median": statistics.median(scales),
        "edit_fps": 30 / edit_s,
        "topology_edit_frames": topology_frames,
        "converge_frames": converge_frames,
        "viewport_samples": session.scene.samples,
        "first_compile_s": first_compile,
        "mesa_shader_cache": os.environ.get("MESA_SHADER_CACHE_DISABLE") != "true",
        "load_average_before": load_before,
    }


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--shader-cache", action="store_true", help="keep Mesa's disk cache")
    parser.add_argument("--output", type=Path, default=ROOT / "bench" / "results.json")
    args = parser.parse_args(argv)
    if not args.shader_cache:
        os.environ["MESA_SHADER_CACHE_DISABLE"] = "true"  # why: read when GL starts, below
    size = tuple(int(v) for v in args.size.split("x"))

    from addon_loader import load_addon

    addon = load_addon()
    import bpy

    addon.register()
    from spheretracer.sdf_engine.blender.demo import setup_demo_scene

    outcome: dict = {}

    class SDFBenchEngine(bpy.types.RenderEngine):
        """Gives the simulation a GPU context: render() is where pip bpy has one."""

        bl_idname = "SDF_VIEWPORT_BENCH"
        bl_label = "Viewport benchmark"
        bl_use_gpu_context = True

        def render(self, depsgraph):
            try:
                outcome["result"] = simulate(self, size, args.frames)
            except Exception as error:  # reported after Blender's render call returns
                outcome["error"] = error

    bpy.utils.register_class(SDFBenchEngine)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    setup_demo_scene(scene)
    scene.render.engine = SDFBenchEngine.bl_idname
    scene.render.resolution_x = scene.render.resolution_y = 4  # the host render: nothing
    bpy.ops.render.render()
    if "error" in outcome:
        raise outcome["error"]
    result = outcome["result"]

    result["targets_met"] = {name: met(result[name]) for name, (_, met) in TARGETS.items()}
    store("viewport", result, args.output)

    print(f"\nViewport session, {size[0]}x{size[1]}, {result['gl_renderer']}, {result['cpu']}")
    print(f"{'metric':24s} {'value':>10s}  {'target':8s} met")
    for name, (target, _) in TARGETS.items():
        met = "yes" if result["targets_met"][name] else "no"
        print(f"{name:24s} {result[name]:>10.4g}  {target:8s} {met}")
    print(
        f"(orbit frames: median {result['orbit_frame_ms_median']:.0f} ms at 1/"
        f"{result['orbit_preview_scale_median']:.3g} resolution; slider drag "
        f"{result['edit_fps']:.1f} fps; {result['viewport_samples']} samples in "
        f"{result['converge_frames']} frames; load before {result['load_average_before']:.2f})"
    )
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    status = main(sys.argv[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)  # why: bpy 4.5 can hang in its exit-time cleanup after GPU rendering
