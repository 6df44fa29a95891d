"""`make bench` (conversion part, issue 29): what a frame costs on the CPU before the GPU draws,
for the demo and for N separate bodies (bench/scale.py's chained Transform > Material > Sphere
on a floor) built as node trees in bpy: the node tree's conversion to the IR
(node_tree.to_ir.convert, as every final frame and every viewport edit runs it), then the
frame's preparation of that IR (Lipschitz bound, folded constants, packed values, the program's
source). Per tree the median of TRIALS, each on a fresh conversion (a new IR, so no cache of a
previous frame's tree helps), and the first preparation apart (its caches are cold). Writes the
"convert" section of bench/results.json.
Usage: convert.py [--bodies N ...]"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT))
from addon_loader import load_addon  # noqa: E402

TRIALS = 5
BODIES = (64, 256)

# Targets (issue 29), ratios within this run: label -> test on the section.
TARGETS = {
    # linear is 4x; reading socket.links scanned every link of the tree, which made it 16x
    "conversion of 256 bodies <= 6x of 64": lambda r: r["bodies"]["256"]["convert_ms"]
    <= 6 * r["bodies"]["64"]["convert_ms"],
}


def _ms(seconds: float) -> float:
    return round(seconds * 1000, 2)


def measure(tree) -> dict:
    from spheretracer.node_tree.to_ir import convert
    from spheretracer.sdf_engine import codegen, ir

    converts, preps = [], []
    for _ in range(TRIALS):
        started = time.perf_counter()
        root = convert(tree).root
        converted = time.perf_counter()
        ctx = codegen.FrameContext()
        ir.lipschitz(root)
        constants = codegen.constant_slots(root, ctx)
        codegen.pack_params(root, ctx)
        codegen.generate(root, constants, uniform_slots=codegen.PORTABLE_UNIFORM_SLOTS)
        converts.append(converted - started)
        preps.append(time.perf_counter() - converted)
    return {
        "nodes": len(tree.nodes),
        "convert_ms": _ms(statistics.median(converts)),
        "first_prepare_ms": _ms(preps[0]),
        "prepare_ms": _ms(statistics.median(preps[1:])),
    }


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--bodies", type=int, nargs="*", default=list(BODIES))
    args = parser.parse_args(argv)
    addon = load_addon()
    import bpy

    addon.register()
    from spheretracer.node_tree.build import build_tree
    from spheretracer.sdf_engine import demo

    from bench.machine import RESULTS, cpu_model, store
    from bench.scale import bodies

    result = {"cpu": cpu_model(), "trials": TRIALS, "bodies": {}}
    trees = [("demo", demo.scene_tree())] + [(str(n), bodies(n, False)) for n in args.bodies]
    for name, root in trees:
        started = time.perf_counter()
        tree = build_tree(f"Convert {name}", root)
        row = {"build_s": round(time.perf_counter() - started, 2), **measure(tree)}
        bpy.data.node_groups.remove(tree)  # (a tree's edits scan the others: keep builds apart)
        if name == "demo":
            result["demo"] = row
        else:
            result["bodies"][name] = row
        print(f"{name}: {row}", flush=True)
    if all(str(n) in result["bodies"] for n in BODIES):
        result["targets"] = {label: bool(test(result)) for label, test in TARGETS.items()}
    store("convert", result, RESULTS)
    print(json.dumps(result.get("targets", {}), indent=2))
    return 0


if __name__ == "__main__":
    status = main(sys.argv[1:])
    sys.stdout.flush()
    os._exit(status)  # (bpy 4.5 can hang in its exit-time cleanup)
