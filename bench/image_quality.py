"""`make bench` (image quality part, issue 17, first version): coverage tracing against plain
supersampling. The fixed scenes of bench/scenes.py (S1_primitives, S2_menger, the face-on
sponge S5_menger_faceon) at 960x540 through the standalone runner, at 1 and 4 samples with
Coverage off and on, against a reference of 64 samples traced with acceleration off (exact
hits; the scenes' own LOD nodes kept): PSNR, mean brightness over the reference's, the draw's
milliseconds (the fastest of two) and evaluations per pixel (a counting build).

Not yet the issue's whole protocol: no 256-sample reference without LOD, no 16 samples, no
demo scene, no flicker. Writes the "image_quality" section of bench/results.json.
Usage: image_quality.py [--only NAME ...]"""

from __future__ import annotations

import argparse
import math
import sys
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

SCENES = ("S1_primitives", "S2_menger", "S5_menger_faceon")
REFERENCE_SAMPLES = 64
COUNTS = (1, 4)


def _draw(runner, scene, coverage: bool, count_evals: bool = False, **settings):
    """-> (colour (H, W, 3), ms of the second draw, evaluations per pixel or None)."""
    f = scenes.with_settings(scene, adaptive_threshold=0.0, coverage=coverage, **settings).frame
    program = codegen.generate(scene.root, coverage=coverage)
    compiled = runner.compile(program, count_evals=count_evals)
    ctx = frame.frame_context(f.camera, f.film, f.settings)
    args = (compiled, f, codegen.pack_params(scene.root, ctx), ("color", "emission"))
    runner.render_frame(*args)  # (llvmpipe compiles at the first draw)
    images, ms = runner.render_frame(*args)
    evals = float(images["emission"][..., 3].mean()) if count_evals else None
    return images["color"][..., :3], ms, evals


def _psnr(image: np.ndarray, reference: np.ndarray) -> float:
    mse = float(np.mean((np.clip(image, 0, 1) - np.clip(reference, 0, 1)) ** 2))
    return 10.0 * math.log10(1.0 / max(mse, 1e-12))


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--only", nargs="*", default=None)
    args = parser.parse_args(argv)
    runner = standalone.Runner()
    all_scenes = scenes.scenes()
    result = {
        "cpu": cpu_model(),
        "renderer": runner.ctx.info.get("GL_RENDERER", "unknown"),  # (moderngl)
        "reference": f"{REFERENCE_SAMPLES} samples, acceleration off, the scenes' LOD kept",
        "scenes": {},
    }
    print(f"{'scene':<18} {'tracing':<9} {'spp':>4} {'dB':>7} {'mean':>7} {'ms':>7} {'evals':>6}")
    for name in args.only or SCENES:
        scene = all_scenes[name]
        reference, _, _ = _draw(runner, scene, False, samples=REFERENCE_SAMPLES, accelerate=False)
        rows = {}
        for coverage in (False, True):
            for count in COUNTS:
                image, ms, _ = _draw(runner, scene, coverage, samples=count)
                _, _, evals = _draw(runner, scene, coverage, True, samples=count)
                row = {
                    "psnr_db": round(_psnr(image, reference), 2),
                    "mean_ratio": round(float(image.mean() / reference.mean()), 4),
                    "ms": round(ms, 1),
                    "evals_per_px": round(evals, 1),
                }
                kind = "coverage" if coverage else "plain"
                rows[f"{kind}_{count}"] = row
                print(
                    f"{name:<18} {kind:<9} {count:>4} {row['psnr_db']:>7.2f} "
                    f"{row['mean_ratio']:>7.4f} {row['ms']:>7.0f} {row['evals_per_px']:>6.1f}"
                )
        result["scenes"][name] = rows
    if args.only is None:
        store("image_quality", result)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
