"""Quality of the LOD operator and anti-aliasing against a supersampled reference: a face-on
Menger sponge (10 iterations, where LOD tends to close the small holes), rendered with 64
samples and no LOD as the reference, then with each combination of samples and LOD scale.
Prints a table and writes bench/lod_aa.json: PSNR (dB, linear radiance clipped to [0, 1]) and
the mean brightness bias (mean / reference mean - 1). Usage: measure_lod_aa.py [--size N]"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from addon_loader import ROOT, load_addon  # noqa: E402


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--output", type=Path, default=ROOT / "bench" / "lod_aa.json")
    args = parser.parse_args(argv)
    load_addon().register()
    from spheretracer.sdf_engine.ir import node
    from support import new_scene, render_passes

    # factor 1: p is one pixel's angle times the LOD scale, so each row's scale is p in pixels
    sponge = node(
        "material",
        node("lod", node("menger", half_size=1.0, iterations=10), factor=1.0),
        base_color=(0.85, 0.8, 0.75),
        roughness=0.8,
    )
    scene = new_scene(
        sponge,
        size=(args.size, args.size),
        camera_location=(0.0, -4.0, 0.0),
        camera_rotation=(1.5707963, 0.0, 0.0),
    )
    scene.camera.data.lens = 70.0  # the sponge's face fills most of the frame
    scene.objects["Sun"].rotation_euler = (1.2, 0.0, 0.35)  # light from the camera's side
    folder = Path(tempfile.mkdtemp())

    def render(samples: int, lod_scale: float) -> tuple[np.ndarray, float]:
        scene.sdf.samples, scene.sdf.lod_scale = samples, lod_scale
        started = time.perf_counter()
        image = render_passes(scene, folder / "frame.exr")["Combined"][..., :3]
        return np.clip(image, 0.0, 1.0), time.perf_counter() - started

    reference, ref_seconds = render(64, 0.0)
    rows = []
    for lod_scale in (0.0, 0.1, 0.25, 0.5, 1.0):  # p in pixels
        for samples in (1, 4, 16):
            image, seconds = render(samples, lod_scale)
            mse = float(np.mean((image - reference) ** 2))
            rows.append(
                {
                    "samples": samples,
                    "lod_scale": lod_scale,
                    "psnr_db": round(10.0 * np.log10(1.0 / max(mse, 1e-12)), 2),
                    "brightness_bias": round(float(image.mean() / reference.mean() - 1.0), 4),
                    "seconds": round(seconds, 2),
                }
            )
    result = {
        "scene": "face-on Menger sponge, 10 iterations",
        "size": args.size,
        "reference": {"samples": 64, "lod_scale": 0.0, "seconds": round(ref_seconds, 2)},
        "rows": rows,
    }
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(result, indent=1) + "\n")
    print(f"{'samples':>8} {'p (px)':>7} {'PSNR dB':>8} {'bias':>8} {'s':>6}")
    for r in rows:
        print(
            f"{r['samples']:>8} {r['lod_scale']:>7} {r['psnr_db']:>8} "
            f"{r['brightness_bias']:>+8.2%} {r['seconds']:>6}"
        )
    return 0


if __name__ == "__main__":
    status = main(sys.argv[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    # why: bpy 4.5 can hang in its exit-time cleanup after GPU rendering; the work is done
    os._exit(status)
