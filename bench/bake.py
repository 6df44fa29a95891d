"""`make bench` (bake part, issue 14): the demo's Menger sponge (10 iterations, under its LOD
node, as the camera sees it) baked to a mesh by `bpy.ops.spheretracer.bake_mesh` (the GPU
probe, sparse blocks, OpenVDB) at 256^3 and 1024^3 effective resolution (voxels along the
sponge's edge), against the baseline: the same field sampled densely by the numpy evaluator
and meshed by scikit-image's marching_cubes at 256^3 and 512^3.

Each case runs in a process of its own, so its peak RSS (VmHWM) is its own. Writes the "bake"
section of bench/results.json; also the Mesh Object node's grid build (a torus of 100k
triangles at 256^3). Usage: bake.py [--only ours|grid|dense] [--max N]
(one case alone: bake.py --case ours|grid|dense N)"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT))

OURS = (256, 512, 1024)
DENSE = (256, 512)
EDGE = 2.4  # the demo sponge's edge (half_size 1.2)
SLAB = 8  # z slices of the dense grid evaluated at once (memory)

TARGETS = {
    "1024^3 in <= 60 s": lambda r: "refused" not in r["ours"]["1024"]
    and r["ours"]["1024"]["seconds"] <= 60,
    "1024^3 in <= 2 GB peak RSS": lambda r: "refused" not in r["ours"]["1024"]
    and r["ours"]["1024"]["peak_rss_mb"] <= 2048,
    ">= 5x faster than the dense baseline at 512^3": lambda r: r["dense"]["512"]["seconds"]
    >= 5 * r["ours"]["512"]["seconds"],
    "Mesh Object grid of 100k triangles at 256^3 in <= 2 s": lambda r: r["mesh_grid_256"]["seconds"]
    <= 2,
}


def _peak_rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def _demo_scene():
    from addon_loader import load_addon

    addon = load_addon()
    import bpy

    addon.register()
    from spheretracer.sdf_engine.blender.demo import setup_demo_scene

    bpy.ops.wm.read_factory_settings(use_empty=True)
    setup_demo_scene(bpy.context.scene)
    tree = bpy.context.scene.sdf.node_tree
    # the sponge's LOD node: the one whose subtree holds the Menger node
    lod = next(n for n in tree.nodes if getattr(n, "sdf_op", "") == "lod" and _holds(n, "menger"))
    return bpy, tree, lod


def _holds(node, op: str) -> bool:
    stack = [node]
    while stack:
        n = stack.pop()
        if getattr(n, "sdf_op", "") == op:
            return True
        stack += [link.from_node for s in n.inputs for link in s.links]
    return False


def case_ours(n: int, adaptivity: float = 0.0, limit: float = 8.0) -> dict:
    bpy, tree, lod = _demo_scene()
    tree.nodes.active = lod
    before = set(bpy.data.objects)
    started = time.perf_counter()
    try:  # (a bake beyond the memory limit is refused with its estimate, before sampling)
        result = bpy.ops.spheretracer.bake_mesh(
            source='NODE', voxel_size=EDGE / n, adaptivity=adaptivity, memory_limit=limit
        )
    except RuntimeError as error:
        return {"refused": str(error), "seconds": time.perf_counter() - started}
    seconds = time.perf_counter() - started
    assert result == {'FINISHED'}, result
    (obj,) = set(bpy.data.objects) - before
    mesh = obj.data
    return {
        "seconds": seconds,
        "peak_rss_mb": _peak_rss_mb(),
        "triangles": 2 * len(mesh.polygons),  # (OpenVDB's mesh of a level set: quads)
        "vertices": len(mesh.vertices),
    }


def case_dense(n: int) -> dict:
    from addon_loader import load_addon

    load_addon()
    import bpy  # noqa: F401  (the same field context as ours: the demo camera's LOD)
    import numpy as np
    from mathutils import Euler, Matrix
    from skimage.measure import marching_cubes
    from spheretracer.sdf_engine import demo, evaluate
    from spheretracer.sdf_engine.camera import Camera, Film
    from spheretracer.sdf_engine.frame import Settings, frame_context

    cam = demo.CAMERA
    matrix = Matrix.Translation(cam["location"]) @ Euler(cam["rotation"]).to_matrix().to_4x4()
    camera = Camera(tuple(map(tuple, matrix)), lens=cam["lens"])
    ctx = frame_context(camera, Film(*demo.RESOLUTION), Settings())
    tree = demo.scene_tree()
    sponge = next(
        n for n in _walk(tree) if n.op == "lod" and any(m.op == "menger" for m in _walk(n))
    )
    started = time.perf_counter()
    from spheretracer.sdf_engine import bake

    lo, hi = bake.bake_box(sponge, ctx)
    h = EDGE / n
    axes = [np.arange(a, b + h, h) for a, b in zip(lo, hi, strict=False)]
    volume = np.empty([len(a) for a in axes], dtype=np.float32)
    xx, yy = np.meshgrid(axes[0], axes[1], indexing="ij")
    for k in range(0, len(axes[2]), SLAB):
        zs = axes[2][k : k + SLAB]
        p = np.stack([*np.broadcast_arrays(xx[..., None], yy[..., None], zs)], axis=-1)
        volume[:, :, k : k + SLAB] = evaluate.distance(sponge, p.reshape(-1, 3), ctx).reshape(
            p.shape[:3]
        )
    sampled = time.perf_counter() - started
    vertices, faces, _, _ = marching_cubes(volume, 0.0, spacing=(h, h, h))
    return {
        "seconds": time.perf_counter() - started,
        "sampling_seconds": sampled,
        "peak_rss_mb": _peak_rss_mb(),
        "triangles": int(len(faces)),
        "vertices": int(len(vertices)),
    }


def case_grid(n: int) -> dict:
    """The Mesh Object node's grid of a torus of about 100k triangles at n voxels along its
    longest side, from the evaluated object (extract.grid_of: mesh read, OpenVDB, bound)."""
    from addon_loader import load_addon

    addon = load_addon()
    import bpy

    addon.register()
    from spheretracer.sdf_engine.blender import extract

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.mesh.primitive_torus_add(major_segments=256, minor_segments=200)  # (256 at most)
    obj = bpy.context.active_object
    depsgraph = bpy.context.evaluated_depsgraph_get()
    times = []
    for _ in range(3):  # the median of three builds, the grid cache emptied before each
        extract._GRIDS.clear()
        started = time.perf_counter()
        placed = extract.grid_of(obj, depsgraph, n)
        times.append(time.perf_counter() - started)
    return {
        "seconds": sorted(times)[1],
        "all_seconds": times,
        "triangles": sum(len(p.vertices) - 2 for p in obj.data.polygons),
        "voxels": list(placed.grid.values.shape),
        "peak_rss_mb": _peak_rss_mb(),
    }


def _walk(n):
    stack = [n]
    while stack:
        m = stack.pop()
        yield m
        stack += list(m.inputs)


def _run_case(kind: str, n: int, *more: float) -> dict:
    out = subprocess.run(
        [sys.executable, __file__, "--case", kind, str(n), *map(str, more)],
        capture_output=True,
        text=True,
        check=False,
    )
    lines = [line for line in out.stdout.splitlines() if line.startswith("{")]
    if out.returncode != 0 or not lines:
        return {"error": (out.stderr or out.stdout)[-2000:]}
    return json.loads(lines[-1])


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--case", nargs="+", metavar="KIND N [ADAPTIVITY]")
    parser.add_argument("--only", choices=("ours", "grid", "dense"))
    parser.add_argument("--max", type=int)
    args = parser.parse_args(argv)
    if args.case:
        kind, n, *rest = args.case
        case = {"ours": case_ours, "dense": case_dense, "grid": case_grid}[kind]
        print(json.dumps(case(int(n), *map(float, rest))), flush=True)
        return 0
    from bench.machine import RESULTS, cpu_model, store

    # one part alone (--only) keeps the section's other parts from the last run
    kept = json.loads(RESULTS.read_text()).get("bake", {}) if args.only and RESULTS.exists() else {}
    result = {
        "ours": {},
        "dense": {},
        **kept,
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "load_average_before": os.getloadavg()[0],
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "edge": EDGE,
    }
    keep = lambda n: args.max is None or n <= args.max  # noqa: E731
    if args.only in (None, "ours"):
        for n in filter(keep, OURS):
            result["ours"][str(n)] = _run_case("ours", n)
            print(f"ours {n}^3: {result['ours'][str(n)]}", file=sys.stderr)
    if args.only in (None, "grid"):
        result["mesh_grid_256"] = _run_case("grid", 256)
        print(f"mesh grid 256^3: {result['mesh_grid_256']}", file=sys.stderr)
    if args.only in (None, "dense"):
        for n in filter(keep, DENSE):
            result["dense"][str(n)] = _run_case("dense", n)
            print(f"dense {n}^3: {result['dense'][str(n)]}", file=sys.stderr)
    met = {}
    for label, test in TARGETS.items():
        try:
            met[label] = bool(test(result))
        except (KeyError, TypeError):
            met[label] = None  # not measured in this run
    result["targets_met"] = met
    store("bake", result)
    print(json.dumps(met, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
