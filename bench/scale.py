"""`make bench` (scale part, issue 13): how a scene's cost grows with its number of bodies,
drawn by the viewport's program (every value in the data, 1 sample, 640x360) through the
standalone runner (moderngl, EGL: llvmpipe here, the GPU on a device machine):

- bodies: N separate bodies (Transform > Material > Sphere) under Union nodes, chained as an
  artist links them and balanced, on a floor (below joins.MIN_GROUP they are inline code;
  "8_grouped" forces the 8 into a group, for the group path's own growth);
- instances: Instance on Points of a sphere, smooth-unioned (k = 0.1), on a floor seen from
  above, with the CPU build of the grids (codegen.pack_params) timed apart;
- houses: N bodies that are each a Join of three parts (walls, a roof and a door, two with a
  Material of their own), chained on a floor: instances that hold a Join form a group too;
  then N houses of walls and 16 windows each, whose windows inline so that the houses group.

Both lay the bodies on a square grid of spacing 1 and scale the camera with the square, so
every N has the same framing. Per N: GLSL lines, compile plus first draw less a frame (Mesa's
shader cache off; llvmpipe compiles at the first draw; the faster of COMPILES), the median
frame, evaluations per pixel (a counting build). Writes the "scale" section of
bench/results.json.
Usage: scale.py [--frames N] [--only bodies|instances|houses] [--max N]"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("MESA_SHADER_CACHE_DISABLE", "true")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT))
from addon_loader import load_addon  # noqa: E402

load_addon()
import numpy as np  # noqa: E402
from spheretracer.sdf_engine import codegen, frame, ir, points  # noqa: E402
from spheretracer.sdf_engine.camera import Film  # noqa: E402
from spheretracer.sdf_engine.frame import Frame, Settings  # noqa: E402
from spheretracer.sdf_engine.ir import node  # noqa: E402

from bench.machine import RESULTS, cpu_model, store  # noqa: E402
from bench.scenes import WORLD, house_with_windows, look_at, sun  # noqa: E402

SIZE = (640, 360)
BODIES = (8, 16, 64, 256, 1024)
INSTANCES = (10, 100, 1_000, 10_000, 100_000)
HOUSES = (8, 64, 1024)
RADIUS = 0.35  # of the spacing, 1
# Compiles of each program, the fastest kept: one compile of the very same program moved by
# 20% within a run (instances of 10 and 10,000 generate the same source: 3.9 and 4.3 s, then
# 2.5 and 2.6 s), which the "within 10%" target would read as growth.
COMPILES = 2

# Targets (issue 13), ratios within this run: label -> test on the section.
TARGETS = {
    "1,024 separate bodies render": lambda r: r["bodies"]["chained"]["1024"]["hit_share"] > 0.3,
    "compile of 256 bodies <= 2x of 8": lambda r: _ratio(r, "bodies", "256", "8", "compile_ms")
    <= 2,
    "frame of 1,024 bodies <= 2x of 8": lambda r: _ratio(r, "bodies", "1024", "8", "frame_ms") <= 2,
    "frame of 1,024 bodies <= 2x of 8 grouped": lambda r: _ratio(
        r, "bodies", "1024", "8_grouped", "frame_ms"
    )
    <= 2,
    "frame of 10,000 instances <= 2x of 10": lambda r: _ratio(
        r, "instances", "10000", "10", "frame_ms"
    )
    <= 2,
    "compile of 10,000 instances within 10% of 10": lambda r: abs(
        _ratio(r, "instances", "10000", "10", "compile_ms") - 1
    )
    <= 0.1,
    "build of 100,000 instances <= 200 ms": lambda r: r["instances"]["100000"]["build_ms"] <= 200,
}


def _ratio(r, section, a, b, key):
    rows = r[section]["chained"] if section == "bodies" else r[section]
    return rows[a][key] / rows[b][key]


def _grid(n: int) -> np.ndarray:
    """(n, 2) positions on a square grid of spacing 1 centred on the origin."""
    side = int(np.ceil(np.sqrt(n)))
    i = np.arange(n)
    return np.stack([i % side, i // side], axis=1) - (side - 1) / 2.0


def _floor():
    return node("material", node("plane"), base_color=(0.5, 0.5, 0.52), roughness=0.4)


def bodies(n: int, balanced: bool) -> ir.Node:
    shapes = []
    for i, (x, y) in enumerate(_grid(n)):
        colour = (0.3 + 0.6 * ((i * 7) % 11) / 10, 0.4, 0.9 - 0.6 * ((i * 3) % 7) / 6)
        sphere = node("material", node("sphere", radius=RADIUS), base_color=colour)
        shapes.append(node("transform", sphere, location=(float(x), float(y), RADIUS)))
    if balanced:
        while len(shapes) > 1:
            shapes = [
                node("union", *shapes[i : i + 2]) if i + 1 < len(shapes) else shapes[i]
                for i in range(0, len(shapes), 2)
            ]
        return node("union", _floor(), shapes[0])
    root = node("union", _floor(), shapes[0])
    for s in shapes[1:]:
        root = node("union", root, s)
    return root


def houses(n: int) -> ir.Node:
    shapes = []
    for i, (x, y) in enumerate(_grid(n)):
        walls = node(
            "material", node("box", half_size=(0.25, 0.2, 0.2)), base_color=(0.8, 0.75, 0.7)
        )
        roof = node(
            "material",
            node("round_box", half_size=(0.3, 0.25, 0.06), radius=0.02),
            base_color=(0.3 + 0.6 * ((i * 7) % 11) / 10, 0.2, 0.15),
        )
        door = node(
            "transform", node("box", half_size=(0.06, 0.02, 0.1)), location=(0.0, -0.2, -0.1)
        )
        parts = (walls, node("transform", roof, location=(0.0, 0.0, 0.26)), door)
        shapes.append(
            node("transform", node("join", *parts, mode=0), location=(float(x), float(y), 0.2))
        )
    root = node("union", _floor(), shapes[0])
    for s in shapes[1:]:
        root = node("union", root, s)
    return root


def windowed_houses(n: int) -> ir.Node:
    """N houses of walls and 16 windows each, chained on a floor: each house's windows would
    be a group of their own, so the street groups the houses instead, every house's windows
    inline in it (joins._grouped)."""
    shapes = [house_with_windows((float(x), float(y), 0.2)) for x, y in _grid(n)]
    root = node("union", _floor(), shapes[0])
    for s in shapes[1:]:
        root = node("union", root, s)
    return root


def instances(n: int) -> ir.Node:
    matrices = np.tile(np.eye(4), (n, 1, 1))
    matrices[:, :2, 3] = _grid(n)
    matrices[:, 2, 3] = RADIUS
    placed, _ = points.cleaned(matrices)
    ball = node("material", node("sphere", radius=RADIUS), base_color=(0.8, 0.45, 0.2))
    shape = node("instance_on_points", ball, points=placed, mode=1, k=0.1)
    return node("union", _floor(), shape)


def view(n: int, above: bool) -> Frame:
    half = np.sqrt(n) / 2.0 + 0.5
    eye = (0.0, -0.01, 2.2 * half + 1.0) if above else (0.0, -2.2 * half, 1.6 * half + 1.0)
    return Frame(
        look_at(eye, (0.0, 0.0, 0.0)),
        Film(*SIZE),
        Settings(samples=1, max_distance=8.0 * half + 20.0),  # the far corners in reach
        (sun((0.7, 0.1, -0.6)),),
        WORLD,
    )


def measure(runner, root: ir.Node, f: Frame, frames: int) -> dict:
    f = Frame(f.camera, f.film, f.settings, f.lights, f.world_color, step_scale=1.0)
    ctx = frame.frame_context(f.camera, f.film, f.settings)
    started = time.perf_counter()
    params = codegen.pack_params(root, ctx)
    build_ms = 1e3 * (time.perf_counter() - started)
    compiles = []
    for _ in range(COMPILES):
        started = time.perf_counter()
        program = codegen.generate(root)
        compiled = runner.compile(program)
        runner.render(compiled, frame.pack(f), params, *SIZE)
        compiles.append(1e3 * (time.perf_counter() - started))
    times = [runner.render(compiled, frame.pack(f), params, *SIZE)[1] for _ in range(frames)]
    # why less a frame: the first draw traces a frame too (and llvmpipe compiles at it)
    compiles = [ms - statistics.median(times) for ms in compiles]
    compile_ms = min(compiles)
    counting = runner.compile(program, count_evals=True)
    images, _ = runner.render(counting, frame.pack(f), params, *SIZE, ("emission", "aux"))
    return {
        "glsl_lines": program.source.count("\n"),
        "compile_ms": compile_ms,
        "compile_ms_all": compiles,
        "frame_ms": statistics.median(times),
        "frame_ms_all": times,
        "evals_per_px": float(images["emission"][..., 3].mean()),
        "build_ms": build_ms,
        "data_rows": len(params),
        "hit_share": float((images["aux"][..., 3] > 0.5).mean()),
    }


def main(argv: list[str]) -> int:
    from spheretracer.sdf_engine import standalone

    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=3)
    parser.add_argument("--only", choices=("bodies", "instances", "houses"))
    parser.add_argument("--max", type=int, default=None, help="skip larger counts")
    args = parser.parse_args(argv)
    runner = standalone.Runner()
    result: dict = {
        "gl_renderer": runner.renderer,
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "load_average_before": os.getloadavg()[0],
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "size": list(SIZE),
    }
    keep = lambda n: args.max is None or n <= args.max  # noqa: E731
    if args.only in (None, "bodies"):
        result["bodies"] = {}
        for shape in ("chained", "balanced"):
            result["bodies"][shape] = {}
            for n in filter(keep, BODIES):
                row = measure(runner, bodies(n, shape == "balanced"), view(n, False), args.frames)
                result["bodies"][shape][str(n)] = row
                print(f"bodies {shape} {n}: {_line(row)}", file=sys.stderr)
            # the group path's own growth: the fewest bodies forced into a group
            few = min(BODIES)
            with _grouped_from(2):
                root = bodies(few, shape == "balanced")
                row = measure(runner, root, view(few, False), args.frames)
            result["bodies"][shape][f"{few}_grouped"] = row
            print(f"bodies {shape} {few} grouped: {_line(row)}", file=sys.stderr)
    if args.only in (None, "instances"):
        result["instances"] = {}
        for n in filter(keep, INSTANCES):
            row = measure(runner, instances(n), view(n, True), args.frames)
            # why the fastest of three fresh trees: one build's time moved by 40% between
            # runs (278 and 383 ms for 100,000) on this shared machine
            row["build_ms_first"] = row["build_ms"]
            row["build_ms"] = min(_build_ms(instances(n), view(n, True)) for _ in range(3))
            result["instances"][str(n)] = row
            print(f"instances {n}: {_line(row)}", file=sys.stderr)
    if args.only in (None, "houses"):
        result["houses"] = {}
        for n in filter(keep, HOUSES):
            row = measure(runner, houses(n), view(n, False), args.frames)
            result["houses"][str(n)] = row
            print(f"houses {n}: {_line(row)}", file=sys.stderr)
        for n in filter(keep, HOUSES):
            row = measure(runner, windowed_houses(n), view(n, False), args.frames)
            result["houses"][f"windowed_{n}"] = row
            print(f"houses with 16 windows {n}: {_line(row)}", file=sys.stderr)
    met = {}
    for label, test in TARGETS.items():
        try:
            met[label] = bool(test(result))
        except KeyError:
            pass  # not measured in this run
    result["targets_met"] = met
    if args.only is not None:  # the other parts stay as their last run left them
        kept = json.loads(RESULTS.read_text()).get("scale", {}) if RESULTS.exists() else {}
        result["targets_met"] = {**kept.get("targets_met", {}), **met}
        for other in {"bodies", "instances", "houses"} - {args.only}:
            if other in kept:
                result[other] = kept[other]
                result[f"{other}_date"] = kept.get(f"{other}_date", kept.get("date"))
    store("scale", result)
    for label, ok in met.items():
        print(f"  {'met ' if ok else 'MISS'} {label}")
    return 0


def _build_ms(root: ir.Node, f: Frame) -> float:
    """codegen.pack_params's milliseconds for a tree it has not packed before."""
    ctx = frame.frame_context(f.camera, f.film, f.settings)
    started = time.perf_counter()
    codegen.pack_params(root, ctx)
    return 1e3 * (time.perf_counter() - started)


@contextlib.contextmanager
def _grouped_from(count: int):
    """Groups from `count` instances on (joins.MIN_GROUP) while inside."""
    from spheretracer.sdf_engine import joins

    kept, joins.MIN_GROUP = joins.MIN_GROUP, count
    try:
        yield
    finally:
        joins.MIN_GROUP = kept


def _line(row: dict) -> str:
    return (
        f"{row['glsl_lines']} lines, compile+first {row['compile_ms']:.0f} ms, "
        f"frame {row['frame_ms']:.0f} ms, {row['evals_per_px']:.1f} evals/px, "
        f"build {row['build_ms']:.0f} ms"
    )


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
