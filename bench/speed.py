"""`make bench` (speed part, issue 6): the fixed scenes of bench/scenes.py drawn by the
generated shader through the standalone runner (moderngl, EGL: llvmpipe here, the GPU on a
device machine), as a final render compiles it (values folded in; the viewport's unfolded
program is timed beside it), each beside its baselines in the same run:

- hart: the same program with every acceleration off (Render Properties > Performance >
  Acceleration), its time, evaluations, and the PSNR of the accelerated image against it;
- handwritten (S2): bench/handwritten/s2_menger.glsl in place of the generated scene code;
- cycles_mesh (S2, needs bpy): a level-4 Menger mesh rendered by Cycles on the CPU;
- cold_start_s (needs bpy): a fresh process that opens the demo .blend and renders a file.

Evaluations per pixel come from a counting build of the same shader. Writes the "speed"
section of bench/results.json (other sections are kept) and prints a table.
Usage: speed.py [--frames N] [--only NAME ...] [--no-bpy]"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

# why: a shader compiled by an earlier run must not make compile_ms look free
os.environ.setdefault("MESA_SHADER_CACHE_DISABLE", "true")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT))
from addon_loader import load_addon  # noqa: E402

load_addon()
import numpy as np  # noqa: E402
from spheretracer.sdf_engine import bounds, codegen, frame, shader  # noqa: E402

from bench import scenes as bench_scenes  # noqa: E402
from bench.machine import cpu_model, store  # noqa: E402

HANDWRITTEN = ROOT / "bench" / "handwritten" / "s2_menger.glsl"

# Targets (issue 6), ratios measured in this run: metric -> (as text, test on the results).
TARGETS = {
    "S2_menger evals <= 0.65 hart": lambda r: r["S2_menger"]["evals_ratio"] <= 0.65,
    "S4_repetition evals <= 0.65 hart": lambda r: r["S4_repetition"]["evals_ratio"] <= 0.65,
    # issue 13: quality against ground truth, at 4 samples (it replaced "PSNR vs Hart >= 45 dB")
    "S2_menger 4 spp psnr vs reference >= hart's - 0.5 dB": lambda r: _within(r, "S2_menger"),
    "S4_repetition 4 spp psnr vs reference >= hart's - 0.5 dB": lambda r: _within(
        r, "S4_repetition"
    ),
    "S2_menger ms <= 1.10 handwritten": lambda r: r["S2_menger"]["handwritten"]["ratio"] <= 1.10,
    "S2_menger_1080p <= 1000 ms": lambda r: r["S2_menger_1080p"]["ms_median"] <= 1000,
    "S2_menger_final >= 10x faster than cycles_mesh": lambda r: r["cycles_mesh"]["speedup"] >= 10,
    "cold_start_s <= 4": lambda r: r["cold_start"]["cold_start_s"] <= 4,
}


REFERENCE_SCENES = ("S2_menger", "S4_repetition")


def _within(r: dict, name: str) -> bool:
    q = r[name]["reference"]
    return q["accelerated_psnr_db"] >= q["hart_psnr_db"] - 0.5


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    """On the display range: colours clipped to [0, 1], as the eye sees a frame."""
    mse = float(np.mean((np.clip(a[..., :3], 0, 1) - np.clip(b[..., :3], 0, 1)) ** 2))
    return 10.0 * np.log10(1.0 / max(mse, 1e-12))


class Bench:
    def __init__(self, frames: int):
        from spheretracer.sdf_engine import standalone

        self.runner = standalone.Runner()
        self.frames = frames

    def blocks(self, scene):
        f = scene.frame
        ctx = frame.frame_context(f.camera, f.film, f.settings)
        return frame.pack(f), codegen.pack_params(scene.root, ctx)

    def timed(self, compiled, scene, params=None) -> tuple[np.ndarray, list[float]]:
        """As a final render draws the frame (adaptive sampling where it has samples)."""
        _, packed = self.blocks(scene)
        params = packed if params is None else params
        image, _ = self.runner.render_frame(compiled, scene.frame, params)  # warm-up
        times = [
            self.runner.render_frame(compiled, scene.frame, params)[1] for _ in range(self.frames)
        ]
        return image["color"], times

    def evals(self, counting, scene, params=None) -> np.ndarray:
        _, packed = self.blocks(scene)
        params = packed if params is None else params
        images, _ = self.runner.render_frame(counting, scene.frame, params, outputs=("emission",))
        return images["emission"][..., 3]

    def program(self, scene, fold: bool = True):
        """The final render's program (values folded in), or the viewport's (fold=False)."""
        f = scene.frame
        ctx = frame.frame_context(f.camera, f.film, f.settings)
        return codegen.generate(
            scene.root, codegen.constant_slots(scene.root, ctx) if fold else None
        )

    def scene(self, name: str, scene) -> dict:
        program = self.program(scene)
        compiled = self.runner.compile(program)
        counting = self.runner.compile(program, count_evals=True)
        image, times = self.timed(compiled, scene)
        evals = self.evals(counting, scene)
        hart = bench_scenes.hart(scene)
        hart_image, hart_times = self.timed(compiled, hart)
        hart_evals = self.evals(counting, hart)
        unfolded = self.runner.compile(self.program(scene, fold=False))
        _, unfolded_times = self.timed(unfolded, scene)
        # the engine before acceleration and folding: for the before/after ratio
        _, before_times = self.timed(unfolded, hart)
        result = {
            "size": [scene.frame.film.width, scene.frame.film.height],
            "samples": scene.frame.settings.samples,
            "ms_median": statistics.median(times),
            "ms_all": times,
            "compile_ms": compiled.compile_ms,
            # the viewport's program, every value read from the parameter block
            "unfolded": {
                "ms_median": statistics.median(unfolded_times),
                "compile_ms": unfolded.compile_ms,
                "hart_ms_median": statistics.median(before_times),
            },
            "after_over_before": statistics.median(times) / statistics.median(before_times),
            "evals_mean": float(evals.mean()),
            "evals_p95": float(np.percentile(evals, 95)),
            "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "hart": {
                "ms_median": statistics.median(hart_times),
                "evals_mean": float(hart_evals.mean()),
                "evals_p95": float(np.percentile(hart_evals, 95)),
            },
            "evals_ratio": float(evals.mean() / hart_evals.mean()),
            "ms_ratio": statistics.median(times) / statistics.median(hart_times),
            "psnr_db": psnr(image, hart_image),
        }
        if name == "S2_menger":
            result["handwritten"] = self.handwritten(scene, compiled, image)
        if name in REFERENCE_SCENES:
            result["reference"] = self.reference(name, scene, compiled, counting)
        _save_png(image, ROOT / "out" / "bench" / f"{name}.png")
        return result

    def reference(self, name: str, scene, compiled, counting) -> dict:
        """Quality against ground truth (bench_scenes.ground_truth: 64 samples, no
        acceleration, hit threshold 1e-5, 2,048 steps): the accelerated final render and the
        Hart tracer, both at 4 samples, their PSNR against it and their evaluations per pixel."""
        truth, _ = self.runner.render_frame(compiled, bench_scenes.ground_truth(scene).frame,
                                            self.blocks(scene)[1])  # fmt: skip
        out = {"samples": 4, "reference_samples": 64}
        fast = bench_scenes.final_quality(scene)
        for label, variant in (("accelerated", fast), ("hart", bench_scenes.hart(fast))):
            image, times = self.timed(compiled, variant)
            out[f"{label}_psnr_db"] = psnr(image, truth["color"])
            out[f"{label}_ms_median"] = statistics.median(times)
            out[f"{label}_evals_mean"] = float(self.evals(counting, variant).mean())
        _save_png(truth["color"], ROOT / "out" / "bench" / f"{name}_reference.png")
        return out

    def handwritten(self, scene, generated, generated_image) -> dict:
        """Frames of the generated and the handwritten program alternate, so that the noise of
        a shared machine falls on both alike."""
        ctx = frame.frame_context(scene.frame.camera, scene.frame.film, scene.frame.settings)
        root_box = bounds.pack(scene.root, ctx)[-bounds.SLOTS :]  # slots 0-2: the scene's box
        source = shader.assemble_scene(
            HANDWRITTEN.read_text(encoding="utf-8"),
            len(root_box),
            local_params=self.runner.local_params,
        )
        hand = self.runner.compile_source(source)
        block, params = self.blocks(scene)
        w, h = scene.frame.film.width, scene.frame.film.height
        image, _ = self.runner.render(hand, block, root_box, w, h)
        times: dict[str, list[float]] = {"hand": [], "generated": []}
        for _ in range(2 * self.frames):  # why twice: a ratio of two noisy timings
            times["generated"].append(self.runner.render(generated, block, params, w, h)[1])
            times["hand"].append(self.runner.render(hand, block, root_box, w, h)[1])
        hand_ms, generated_ms = (
            statistics.median(times["hand"]),
            statistics.median(times["generated"]),
        )
        # the median of each pair's ratio: a pair ran back to back, under the same load
        pairs = [g / m for g, m in zip(times["generated"], times["hand"], strict=True)]
        return {
            "ms_median": hand_ms,
            "ms_all": times["hand"],
            "generated_ms_median": generated_ms,
            "compile_ms": hand.compile_ms,
            "ratio": statistics.median(pairs),
            "psnr_db_vs_generated": psnr(generated_image, image["color"]),
        }


def _save_png(image: np.ndarray, path: Path) -> None:
    import OpenImageIO as oiio

    path.parent.mkdir(parents=True, exist_ok=True)
    rgb = np.flipud(np.clip(image[..., :3], 0, 1))
    srgb = np.where(rgb <= 0.0031308, 12.92 * rgb, 1.055 * rgb ** (1 / 2.4) - 0.055)
    out = oiio.ImageOutput.create(str(path))
    out.open(str(path), oiio.ImageSpec(rgb.shape[1], rgb.shape[0], 3, "uint8"))
    out.write_image((srgb * 255 + 0.5).astype(np.uint8))
    out.close()


def run_python(script: str, *args: str, timeout: float = 1800) -> dict:
    """A bpy job in a fresh interpreter (Cycles, cold start); it prints one JSON line last."""
    done = subprocess.run(
        [sys.executable, str(ROOT / "bench" / script), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
    )
    if done.returncode != 0:
        raise RuntimeError(f"{script} failed:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=5)
    parser.add_argument("--only", nargs="*", default=None)
    parser.add_argument("--no-bpy", action="store_true", help="skip Cycles and the cold start")
    args = parser.parse_args(argv)
    load_before = os.getloadavg()[0]
    bench = Bench(args.frames)
    results: dict = {
        "gl_renderer": bench.runner.renderer,
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "load_average_before": load_before,
        "date": time.strftime("%Y-%m-%d %H:%M"),
    }
    scenes = bench_scenes.scenes()
    for name, scene in scenes.items():
        if args.only and name not in args.only:
            continue
        results[name] = bench.scene(name, scene)
        print(f"{name}: {results[name]['ms_median']:.0f} ms", file=sys.stderr)
    if not args.only or "S2_menger_final" in args.only:
        final = bench_scenes.final_quality(scenes["S2_menger"])
        compiled = bench.runner.compile(bench.program(final))
        image, times = bench.timed(compiled, final)
        results["S2_menger_final"] = {"ms_median": statistics.median(times), "ms_all": times}
        _save_png(image, ROOT / "out" / "bench" / "S2_menger_final.png")
    if not args.no_bpy and not args.only:
        cycles = run_python("cycles_mesh.py")
        cycles["speedup"] = cycles["ms_median"] / results["S2_menger_final"]["ms_median"]
        results["cycles_mesh"] = cycles
        results["cold_start"] = run_python("cold_start.py")
    met = {}
    for label, test in TARGETS.items():
        try:
            met[label] = bool(test(results))
        except KeyError:
            pass  # not measured in this run
    results["targets_met"] = met
    store("speed", results)
    print_table(results)
    return 0


def print_table(r: dict) -> None:
    print(f"renderer: {r['gl_renderer']} | cpu: {r['cpu']} x {r['cpu_count']}")
    print(
        f"{'scene':18s} {'ms':>8s} {'hart ms':>8s} {'evals':>7s} {'hart':>7s} {'ratio':>6s} "
        f"{'p95':>6s} {'psnr':>6s} {'compile':>8s} {'unfolded':>8s}"
    )
    for name, s in r.items():
        if isinstance(s, dict) and "hart" in s:
            print(
                f"{name:18s} {s['ms_median']:8.0f} {s['hart']['ms_median']:8.0f} "
                f"{s['evals_mean']:7.1f} {s['hart']['evals_mean']:7.1f} {s['evals_ratio']:6.3f} "
                f"{s['evals_p95']:6.0f} {s['psnr_db']:6.1f} {s['compile_ms']:8.0f} "
                f"{s['unfolded']['ms_median']:8.0f}"
            )
    if "handwritten" in r.get("S2_menger", {}):
        hw = r["S2_menger"]["handwritten"]
        print(
            f"S2 handwritten: {hw['ms_median']:.0f} ms, generated / handwritten {hw['ratio']:.3f}"
        )
    if "S2_menger_final" in r:
        print(f"S2_menger_final (4 spp): {r['S2_menger_final']['ms_median']:.0f} ms")
    if "cycles_mesh" in r:
        c = r["cycles_mesh"]
        print(
            f"cycles_mesh: {c['ms_median']:.0f} ms ({c['triangles']} triangles, "
            f"{c['samples']} samples), S2_menger_final {c['speedup']:.1f}x faster"
        )
    if "cold_start" in r:
        print(f"cold_start_s: {r['cold_start']['cold_start_s']:.2f}")
    for label, ok in r["targets_met"].items():
        print(f"  {'met ' if ok else 'MISS'} {label}")


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
