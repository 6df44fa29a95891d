"""`make bench` (light transport part, issue 15): three scenes that mesh exactly
(bench/light_scenes.py), each rendered by Cycles on the CPU as the reference, with enough samples
that its own noise is below the target (checked against a render with twice the samples and
another seed), then by Spheretracer's Path Tracing at 16, 64, 256 and 1,024 samples, by Cycles
at the same counts, and by Direct. For each: PSNR against the reference, mean brightness and
seconds (wall clock of bpy.ops.render.render, shader compiles excluded by a warm-up render).

References are cached in bench/cache/ under a hash of what makes them (this file's scenes,
the Blender version, the size and the samples). Writes the "light_transport" section of
bench/results.json. Usage:
light_transport.py [--scenes outdoor ...] [--size W H] [--quick] [--images DIR] [--rejudge]"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT))
from addon_loader import load_addon  # noqa: E402

ADDON = load_addon()

CACHE = ROOT / "bench" / "cache"
COUNTS = (16, 64, 256, 1024)
REFERENCE_SAMPLES = 2048
SIZE = (96, 54)


IMAGES: list[Path] = []  # --images: where each render also goes as a PNG, to look at


def save_png(image: np.ndarray, path: Path) -> None:
    import OpenImageIO as oiio

    srgb = np.clip(image[::-1, :, :3], 0.0, 1.0) ** (1.0 / 2.2)
    oiio.ImageBuf(np.ascontiguousarray((srgb * 255 + 0.5).astype(np.uint8))).write(str(path))


def render(scene, path: Path) -> tuple[np.ndarray, float]:
    """-> (linear RGBA (H, W, 4), seconds) of one render through bpy.ops.render.render()."""
    import bpy
    import OpenImageIO as oiio
    from spheretracer.sdf_engine.blender.image_formats import use_multilayer_exr

    use_multilayer_exr(scene.render.image_settings)
    scene.render.filepath = str(path)
    scene.render.use_file_extension = False
    started = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    seconds = time.perf_counter() - started
    image = oiio.ImageBuf(str(path))
    spec = image.spec()
    names = list(spec.channelnames)
    pixels = image.get_pixels(oiio.FLOAT).reshape(spec.height, spec.width, -1)
    channels = [names.index(f"{layer}.Combined.{c}") for c in "RGBA" for layer in _layers(names)]
    pixels = pixels[..., channels]
    if IMAGES:
        save_png(pixels, IMAGES[0] / (path.stem + ".png"))
    return pixels, seconds


def _layers(names: list[str]) -> list[str]:
    for name in names:
        if name.endswith(".Combined.R"):
            return [name[: -len(".Combined.R")]]
    raise ValueError(f"no Combined pass among {names}")


def _key(name: str, size, samples: int, seed: int) -> str:
    import bpy

    text = (ROOT / "bench" / "light_scenes.py").read_bytes() + Path(__file__).read_bytes()
    text += repr((name, tuple(size), samples, seed, bpy.app.version_string)).encode()
    return hashlib.sha1(text).hexdigest()[:16]


def cycles_reference(name: str, size, samples: int, seed: int, work: Path) -> np.ndarray:
    """A Cycles render, from the cache when its inputs hash the same."""
    from bench import light_scenes

    CACHE.mkdir(exist_ok=True)
    cached = CACHE / f"{name}-{_key(name, size, samples, seed)}.npy"
    if cached.exists():
        return np.load(cached)
    scene = light_scenes.build(name, size)
    light_scenes.use_cycles(scene, samples, seed)
    image, _ = render(scene, work / f"{name}-reference-{samples}.exr")
    np.save(cached, image)
    return image


def run_scene(name: str, size, work: Path, quick: bool) -> dict:
    from bench import light_scenes
    from bench.light_scenes import psnr

    reference_samples = REFERENCE_SAMPLES // (8 if quick else 1)
    reference = cycles_reference(name, size, reference_samples, 0, work)
    check = cycles_reference(name, size, 2 * reference_samples, 1, work)
    mean = float(reference[..., :3].mean())
    out = {
        "reference": {
            "samples": reference_samples,
            "psnr_against_twice_the_samples_db": round(psnr(reference, check), 2),
            "mean": round(mean, 5),
        },
        "path": {},
        "cycles": {},
    }
    counts = COUNTS[:2] if quick else COUNTS

    def measure(image, seconds):
        return {
            "psnr_db": round(psnr(image, reference), 2),
            "mean_ratio": round(float(image[..., :3].mean()) / max(mean, 1e-9), 4),
            "seconds": round(seconds, 3),
        }

    scene = light_scenes.build(name, size)
    scene.sdf.noise_threshold = 0.0  # every pixel every sample, as Cycles here
    scene.sdf.samples = 1
    render(scene, work / f"{name}-warm.exr")  # the shader compiles here, not in the timings
    for n in counts:
        scene.sdf.samples = n
        out["path"][str(n)] = measure(*render(scene, work / f"{name}-path-{n}.exr"))
        print(f"{name} path {n}: {out['path'][str(n)]}", file=sys.stderr)
    scene.sdf.integrator = 'DIRECT'
    scene.sdf.samples = 16
    render(scene, work / f"{name}-warm-direct.exr")
    out["direct"] = measure(*render(scene, work / f"{name}-direct.exr"))
    print(f"{name} direct: {out['direct']}", file=sys.stderr)
    for n in counts:
        scene = light_scenes.build(name, size)
        light_scenes.use_cycles(scene, n, 2)
        out["cycles"][str(n)] = measure(*render(scene, work / f"{name}-cycles-{n}.exr"))
        print(f"{name} cycles {n}: {out['cycles'][str(n)]}", file=sys.stderr)
    return out


EQUAL_ERROR_DB = 35.0  # the error both engines are timed to: the convergence target


def seconds_to(points: dict, db: float = EQUAL_ERROR_DB) -> float | None:
    """When an engine's renders reach `db`: interpolated between its sample counts, in log
    time and linear PSNR (each doubling of samples gains about the same dB). None where its
    largest count falls short."""
    ordered = sorted((v["seconds"], v["psnr_db"]) for v in points.values())
    for (s0, p0), (s1, p1) in zip(ordered, ordered[1:], strict=False):
        if p0 <= db <= p1 and p1 > p0:
            f = (db - p0) / (p1 - p0)
            return float(np.exp(np.log(s0) + f * (np.log(s1) - np.log(s0))))
    if ordered and ordered[0][1] >= db:
        return ordered[0][0]  # (at most this)
    return None


def equal_error_speedup(ours: dict, theirs: dict) -> float | None:
    """Cycles' time to EQUAL_ERROR_DB over ours: above 1, ours gets there first."""
    mine, cycles = seconds_to(ours), seconds_to(theirs)
    return round(cycles / mine, 2) if mine and cycles else None


MENGER_SIZE = (160, 90)
MENGER_COUNTS = (4, 16, 64)
MENGER_REFERENCE = 256
MENGER_NOISE_DB = 30.0  # the noise level both engines are timed to, each against itself


def menger_scene(engine: str):
    """S2_menger (bench/scenes.py) as a bpy scene: our 10-iteration sponge on its reflective
    floor, or for Cycles the level-4 mesh of bench/cycles_mesh.py (1.92 M triangles) on a
    plane, under the same camera, sun and world, path traced with the same bounces."""
    import bpy
    from spheretracer.node_tree.build import build_tree
    from spheretracer.sdf_engine.blender.render_engine import ENGINE_ID

    from bench import cycles_mesh, light_scenes
    from bench import scenes as bench_scenes

    data = bench_scenes.s2_menger(MENGER_SIZE)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = MENGER_SIZE
    scene.render.resolution_percentage = 100
    cycles_mesh.camera_and_sun(scene, data.frame)
    light_scenes._world(scene, data.frame.world_color)
    if engine == 'CYCLES':
        cycles_mesh.menger_object(scene)
        bpy.ops.mesh.primitive_plane_add(size=200.0)
        light_scenes.use_cycles(scene, 1)
    else:
        scene.sdf.node_tree = build_tree("Scene", data.root)
        scene.render.engine = ENGINE_ID
        scene.sdf.integrator = 'PATH'
        scene.sdf.noise_threshold = 0.0
    return scene


def run_menger(work: Path) -> dict:
    """Samples and seconds each engine needs for its own noise to fall to MENGER_NOISE_DB
    (PSNR of N samples against the same engine at MENGER_REFERENCE): Cycles renders a
    coarser sponge, so each is judged against itself."""
    from bench.light_scenes import psnr

    out = {"size": list(MENGER_SIZE), "reference_samples": MENGER_REFERENCE}
    for engine in ('SPHERETRACER', 'CYCLES'):
        scene = menger_scene(engine)
        settings = scene.cycles if engine == 'CYCLES' else scene.sdf
        at = {}  # samples -> (image, seconds)
        for n in (1, MENGER_REFERENCE, *MENGER_COUNTS):  # 1: the compile, or Cycles' BVH
            settings.samples = n
            at[n] = render(scene, work / f"menger-{engine}-{n}.exr")
        reference = at[MENGER_REFERENCE][0]
        points = {}
        for n in MENGER_COUNTS:
            image, seconds = at[n]
            points[str(n)] = {"psnr_db": round(psnr(image, reference), 2), "seconds": seconds}
        out[engine.lower()] = points
        print(f"menger {engine}: {points}", file=sys.stderr)
    ours = seconds_to(out["spheretracer"], MENGER_NOISE_DB)
    theirs = seconds_to(out["cycles"], MENGER_NOISE_DB)
    out["seconds_to_noise"] = {"spheretracer": ours, "cycles": theirs}
    out["speedup"] = round(theirs / ours, 2) if ours and theirs else None
    return out


TARGETS = {
    ">= 35 dB at 1,024 samples on each scene": lambda r: all(
        s["path"].get("1024", {}).get("psnr_db", 0) >= 35 for s in r["scenes"].values()
    ),
    "mean brightness within 2% at 1,024 samples": lambda r: all(
        abs(s["path"].get("1024", {}).get("mean_ratio", 0) - 1) <= 0.02
        for s in r["scenes"].values()
    ),
    ">= 3x faster than Cycles at equal error (35 dB, outdoor)": lambda r: (
        r["scenes"]["outdoor"]["speedup_at_equal_error"] or 0
    )
    >= 3,
    ">= 10x faster than Cycles on S2_menger to the same noise": lambda r: (
        r["menger"]["speedup"] or 0
    )
    >= 10,
}


def judged(result: dict) -> dict:
    """The speed-ups and the targets, from the measured points (--rejudge: anew, from the
    stored section)."""
    for scene in result["scenes"].values():
        scene["speedup_at_equal_error"] = equal_error_speedup(scene["path"], scene["cycles"])
        scene["seconds_to_35_db"] = {
            "path": seconds_to(scene["path"]),
            "cycles": seconds_to(scene["cycles"]),
        }
    met = {}
    for label, test in TARGETS.items():
        try:
            met[label] = bool(test(result))
        except KeyError:
            met[label] = None
    result["targets_met"] = met
    return result


def main(argv: list[str]) -> int:
    import tempfile

    from bench.light_scenes import SCENES
    from bench.machine import RESULTS, cpu_model, store

    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--scenes", nargs="+", choices=sorted(SCENES) + ["menger"], default=[*SCENES, "menger"]
    )
    parser.add_argument("--size", nargs=2, type=int, default=SIZE)
    parser.add_argument("--quick", action="store_true", help="fewer samples, for a look")
    parser.add_argument("--images", type=Path, help="also write every render here as a PNG")
    parser.add_argument(
        "--rejudge", action="store_true", help="recompute speed-ups and targets, no renders"
    )
    args = parser.parse_args(argv)
    if args.images:
        args.images.mkdir(parents=True, exist_ok=True)
        IMAGES.append(args.images)
    ADDON.register()
    last = {}
    if RESULTS.exists():  # one scene alone keeps the others from the last run
        last = json.loads(RESULTS.read_text()).get("light_transport", {})
    result = {
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "load_average_before": os.getloadavg()[0],
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "size": list(args.size),
        "scenes": dict(last.get("scenes", {})),
        **({"menger": last["menger"]} if "menger" in last else {}),
    }
    if args.rejudge:
        stored = json.loads(RESULTS.read_text())["light_transport"]
        store("light_transport", judged(stored))
        print(json.dumps(stored["targets_met"], indent=1))
        return 0
    with tempfile.TemporaryDirectory() as work:
        for name in args.scenes:
            if name == "menger":
                result["menger"] = run_menger(Path(work))
            else:
                result["scenes"][name] = run_scene(name, args.size, Path(work), args.quick)
    judged(result)
    if not args.quick:
        store("light_transport", result)
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
