"""`make bench` (image quality part, issue 17): coverage tracing and the LOD operator against
plain supersampling, on the fractal scenes of bench/scenes.py (the face-on sponge
S5_menger_faceon, S2_menger) and the demo, through the standalone runner.

Each scene at 1, 4 and 16 samples, with Coverage off and on and with the scenes' LOD nodes on
(the engine's LOD scale 1) and off (0), against a reference of 256 samples traced without LOD
and without acceleration (exact hits): PSNR, mean brightness over the reference's, the draw's
milliseconds (the faster of two) and evaluations per pixel (a counting build). Then temporal
flicker: a slow 30-frame dolly towards the face-on sponge, the mean absolute difference
between consecutive frames, for each setting and for a reference of 64 samples.

480x270, not the 960x540 the issue names: the reference alone would take 4 minutes a scene
there, and the whole `make bench` has to stay under 30 minutes.
Writes the "image_quality" section of bench/results.json.
Usage: image_quality.py [--only NAME ...] [--no-flicker]"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT))
from addon_loader import load_addon  # noqa: E402

load_addon()
from spheretracer.sdf_engine import codegen, frame, standalone  # noqa: E402

from bench import scenes  # noqa: E402
from bench.machine import cpu_model, store  # noqa: E402

SIZE = (480, 270)
FLICKER_SIZE = (240, 135)
FLICKER_FRAMES = 30
REFERENCE_SAMPLES = 256
FLICKER_REFERENCE_SAMPLES = 64
COUNTS = (1, 4, 16)


class Drawer:
    """Draws a scene's frames, compiling each program (plain or covered, timed or counting)
    once."""

    def __init__(self, runner, scene):
        self.runner, self.scene, self._compiled = runner, scene, {}

    def compiled(self, coverage: bool, count_evals: bool):
        key = (coverage, count_evals)
        if key not in self._compiled:
            program = codegen.generate(self.scene.root, coverage=coverage)
            self._compiled[key] = self.runner.compile(program, count_evals=count_evals)
        return self._compiled[key]

    def draw(self, f: frame.Frame, coverage: bool, count_evals: bool = False, repeat: int = 1):
        """-> (colour (H, W, 3), the fastest draw's ms, evaluations per pixel or None)."""
        ctx = frame.frame_context(f.camera, f.film, f.settings)
        params = codegen.pack_params(self.scene.root, ctx)
        compiled = self.compiled(coverage, count_evals)
        times = []
        for _ in range(repeat):
            images, ms = self.runner.render_frame(compiled, f, params, ("color", "emission"))
            times.append(ms)
        evals = float(images["emission"][..., 3].mean()) if count_evals else None
        return images["color"][..., :3], min(times), evals


def _settings(scene, **changes) -> frame.Frame:
    return scenes.with_settings(scene, adaptive_threshold=0.0, **changes).frame


def _sized(scene, size):
    film = replace(scene.frame.film, width=size[0], height=size[1])
    return replace(scene, frame=replace(scene.frame, film=film))


def _psnr(image: np.ndarray, reference: np.ndarray) -> float:
    mse = float(np.mean((np.clip(image, 0, 1) - np.clip(reference, 0, 1)) ** 2))
    return 10.0 * math.log10(1.0 / max(mse, 1e-12))


def _reference(drawer, samples: int, scene=None) -> np.ndarray:
    f = _settings(scene or drawer.scene, samples=samples, accelerate=False, lod_scale=0.0)
    return drawer.draw(f, False)[0]


def quality(runner, name: str, scene) -> dict:
    drawer = Drawer(runner, _sized(scene, SIZE))
    started = time.perf_counter()
    reference = _reference(drawer, REFERENCE_SAMPLES)
    rows = {"reference_s": round(time.perf_counter() - started, 1)}
    for lod in (1.0, 0.0):
        for coverage in (False, True):
            for count in COUNTS:
                f = _settings(drawer.scene, samples=count, coverage=coverage, lod_scale=lod)
                drawer.draw(f, coverage)  # (llvmpipe compiles at the first draw)
                image, ms, _ = drawer.draw(f, coverage, repeat=2 if count < 16 else 1)
                _, _, evals = drawer.draw(f, coverage, count_evals=True)
                row = {
                    "psnr_db": round(_psnr(image, reference), 2),
                    "mean_ratio": round(float(image.mean() / reference.mean()), 4),
                    "ms": round(ms, 1),
                    "evals_per_px": round(evals, 1),
                }
                key = f"{'lod' if lod else 'exact'}_{'coverage' if coverage else 'plain'}_{count}"
                rows[key] = row
                print(
                    f"{name:<18} {key:<20} {row['psnr_db']:>7.2f} {row['mean_ratio']:>7.4f} "
                    f"{row['ms']:>7.0f} {row['evals_per_px']:>6.1f}",
                    flush=True,
                )
    return rows


def flicker(runner, scene) -> dict:
    """A dolly from 3.2 to 3.0 units away from the face-on sponge over FLICKER_FRAMES frames:
    the mean absolute difference of consecutive frames (averaged over the frame pairs)."""
    base = _sized(scene, FLICKER_SIZE)
    drawer = Drawer(runner, base)
    matrix = np.asarray(base.frame.camera.matrix_world, float)

    def frames(**changes):
        images = []
        for i in range(FLICKER_FRAMES):
            m = matrix.copy()
            m[1, 3] += 0.2 * i / (FLICKER_FRAMES - 1)  # (the camera looks along +Y)
            cam = replace(base.frame.camera, matrix_world=tuple(tuple(r) for r in m))
            moved = replace(base, frame=replace(base.frame, camera=cam))
            coverage = changes.get("coverage", False)
            images.append(drawer.draw(_settings(moved, **changes), coverage)[0])
        pairs = zip(images, images[1:], strict=False)
        return float(np.mean([np.abs(b - a).mean() for a, b in pairs]))

    out = {"reference": frames(samples=FLICKER_REFERENCE_SAMPLES, accelerate=False, lod_scale=0.0)}
    for lod in (1.0, 0.0):
        for coverage, count in ((False, 1), (False, 4), (True, 1), (True, 4)):
            key = f"{'lod' if lod else 'exact'}_{'coverage' if coverage else 'plain'}_{count}"
            out[key] = frames(samples=count, coverage=coverage, lod_scale=lod)
    out = {key: round(value, 5) for key, value in out.items()}
    print("flicker", out, flush=True)
    return out


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--only", nargs="*", default=None)
    parser.add_argument("--no-flicker", action="store_true")
    args = parser.parse_args(argv)
    runner = standalone.Runner()
    every = {**scenes.scenes(), "demo": scenes.demo_scene()}
    names = ("S5_menger_faceon", "S2_menger", "demo")
    result = {
        "cpu": cpu_model(),
        "renderer": runner.ctx.info.get("GL_RENDERER", "unknown"),  # (moderngl)
        "size": list(SIZE),
        "reference": f"{REFERENCE_SAMPLES} samples, acceleration off, no LOD",
        "scenes": {},
    }
    print(f"{'scene':<18} {'setting':<20} {'dB':>7} {'mean':>7} {'ms':>7} {'evals':>6}")
    for name in args.only or names:
        result["scenes"][name] = quality(runner, name, every[name])
    if not args.no_flicker:
        result["flicker"] = flicker(runner, every["S5_menger_faceon"])
        result["flicker_size"] = list(FLICKER_SIZE)
    if args.only is None and not args.no_flicker:
        store("image_quality", result)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
