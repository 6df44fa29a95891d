"""`make bench` (materials part, issue 30): what Blender materials cost on bodies, side by side
in one run through the standalone runner (bench/speed.py's way of timing a final frame).

- The demo (960x540, 1 sample, Direct, folded as a final render) with its own Material values,
  against the same scene where every Material node carries a Blender material that gives it
  a texture: its colour a Checker in Object space multiplied by a Gradient and overlaid with
  fBM Noise, its roughness from a Voronoi (F1) through Math: 9 shader nodes a body, compiled
  into the material pass, and an image in Box projection multiplied in (11 nodes); and the
  same without the image (the last round's row). (The issue's textured demo also has bump:
  not compiled yet.)
- The compile time of a sphere whose Blender material has 30 nodes, against the same sphere
  with a plain Material node, for the viewport's program (values read from the block) and the
  final render's (values folded).
- A tiled image on a floor to the horizon, a 30-frame dolly at 1 sample: footprint filtering
  (Filter Textures) against plain texel reads, PSNR and flicker against a 64-sample reference.

Writes the "materials" section of bench/results.json. Usage: materials.py [--frames N]"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# why: compile times are measured; Mesa's disk cache would hand back the first compile
os.environ.setdefault("MESA_SHADER_CACHE_DISABLE", "true")
sys.path.insert(0, str(ROOT / "tools"))
sys.path.insert(0, str(ROOT))
from addon_loader import load_addon  # noqa: E402

# Targets (issue 30) measurable with the nodes compiled so far: label -> test on the section.
TARGETS = {
    "textured demo frame <= 1.3x of its own materials (Direct)": lambda r: r["demo"]["ratio"]
    <= 1.3,
    "compile of a 30-node material <= 1.5x of the plain material's (viewport)": lambda r: r[
        "compile"
    ]["viewport_ratio"]
    <= 1.5,
    "horizon: footprint filtering flickers less than plain texel reads (1 sample)": lambda r: r[
        "horizon"
    ]["flicker_ratio"]
    < 1.0,
    "horizon: PSNR against the 64-sample reference >= 3 dB better": lambda r: r["horizon"][
        "psnr_gain_db"
    ]
    >= 3.0,
}


def textured(material, image: bool = True) -> object:
    """The Material node's look as a Blender material's graph, with a texture on it (and an
    image in Box projection multiplied in, unless not `image`: the row the last round had)."""
    from spheretracer.sdf_engine.shading import GNode, Graph, Link
    from spheretracer.sdf_engine.shading.nodes.math import OP

    p = material.params
    base = tuple(p["base_color"])
    dark = tuple(0.45 * c for c in base)
    nodes = (
        GNode("texture_coordinate", (0,)),  # 0
        GNode("checker_texture", (), (None, base, dark, 3.0), (Link(0, 3),)),  # 1
        GNode("gradient_texture", (0,), (), (Link(0, 0),)),  # 2 (Generated, along X)
        GNode("mix_color", (2, 1, 0), (0.35, None, (1.0, 1.0, 1.0)), (None, Link(1), Link(2))),
        GNode(  # 4: fBM noise, 3D, normalised
            "noise_texture",
            (2, 3, 1),
            (None, 0.0, 4.0, 2.0, 0.5, 2.0, 0.0, 1.0, 0.0),
            (Link(0, 3),),
        ),
        GNode("mix_color", (8, 1, 0), (0.3,), (None, Link(3), Link(4, 1))),  # 5 (Overlay)
        GNode("voronoi_texture", (2, 0, 0, 0, 1), (None, 5.0), (Link(0, 3),)),  # 6 (F1)
        GNode("math", (OP["MULTIPLY_ADD"], 1), (None, 0.3, p["roughness"]), (Link(6, 0),)),
        # 8: an image in Box projection (Linear, Blend 0.2), multiplied in
        GNode("image_texture", (0, 1, 0, 0), (None, 0.2, texels_slot()), (Link(0, 3),)),
        GNode("mix_color", (2, 1, 0), (0.5,), (None, Link(5), Link(8))),  # 9 (Multiply)
        GNode(
            "principled_bsdf",
            (),
            (
                None,
                p["metallic"],
                None,
                p["ior"],
                p["specular"],
                p["transmission"],
                tuple(p["emission"]),
                p["emission_strength"],
            ),
            (Link(9 if image else 5), None, Link(7)),
        ),
    )
    return Graph(nodes, ((-1.0,) * 3, (1.0,) * 3), "Textured")


def texels_slot(name: str = "bench texels", size: int = 256) -> float:
    """A test image in the engine's pool (8-bit sRGB, as a photograph): 16 x 16 cells of
    seeded colours, each with a thin dark frame, so detail reaches down to single texels."""
    import numpy as np
    from spheretracer.sdf_engine.shading.images import POOL

    rng = np.random.default_rng(5)
    cells = rng.uniform(0.15, 1.0, (16, 16, 3))
    pixels = np.ones((size, size, 4), np.float32)
    pixels[..., :3] = np.kron(cells, np.ones((size // 16, size // 16, 1)))
    pixels[:: size // 16, :, :3] *= 0.1
    pixels[:, :: size // 16, :3] *= 0.1
    return float(POOL.add((name, size), name, pixels, srgb=True, byte=True))


def with_blender_materials(root, image: bool = True):
    """`root` with every Material node given a textured Blender material (its own values the
    look's colours, so the two scenes show the same bodies)."""
    from spheretracer.sdf_engine import ir

    made = {}
    for n in ir.walk(root):
        inputs = tuple(made[id(c)] for c in n.inputs)
        params = dict(n.params)
        if n.definition.kind.value == "material":
            params["blender_material"] = textured(n, image)
        made[id(n)] = ir.Node(n.op, params, inputs)
    return made[id(root)]


def chain_of(count: int):
    """A Blender material of `count` nodes: a Checker and a Gradient, then Math and Mix nodes
    one after another, into a Principled BSDF."""
    from spheretracer.sdf_engine.shading import GNode, Graph, Link
    from spheretracer.sdf_engine.shading.nodes.math import OP

    nodes = [
        GNode("texture_coordinate", (0,)),
        GNode("checker_texture", (), (None, (0.8, 0.2, 0.1), (0.1, 0.3, 0.8), 4.0), (Link(0, 3),)),
        GNode("gradient_texture", (1,), (), (Link(0, 0),)),
    ]
    ops = (OP["MULTIPLY_ADD"], OP["SINE"], OP["POWER"], OP["SMOOTH_MIN"], OP["WRAP"])
    while len(nodes) < count - 1:
        i = len(nodes)
        if i % 2:
            nodes.append(GNode("math", (ops[i % len(ops)], 1), (None, 0.7, 0.2), (Link(i - 1, 0),)))
        else:
            nodes.append(
                GNode(
                    "mix_color", ((i // 2) % 15, 1, 0), (), (Link(i - 1, 0), Link(1), Link(i - 2))
                )
            )
    last = len(nodes) - 1
    nodes.append(GNode("principled_bsdf", (), (), (Link(1), None, Link(last, 0))))
    graph = Graph(tuple(nodes), ((-1.0,) * 3, (1.0,) * 3), "Chain")
    assert len(graph.nodes) == count, len(graph.nodes)
    return graph


def horizon_floor(size=(320, 180), frames: int = 30):
    """A tiled image on a floor seen to the horizon (Object coordinates scaled so a tile is
    half a metre), and a dolly of `frames` frames towards it: (root, the frames' cameras)."""
    from spheretracer.sdf_engine import ir
    from spheretracer.sdf_engine.shading import GNode, Graph, Link

    from bench.scenes import look_at

    nodes = (
        GNode("texture_coordinate", (0,)),
        GNode(
            "mapping",
            (0,),
            (None, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (2.0, 2.0, 2.0)),
            (Link(0, 3),),
        ),  # fmt: skip
        GNode("image_texture", (0, 0, 0, 0), (None, 0.0, texels_slot()), (Link(1),)),
        GNode("principled_bsdf", (), (None, 0.0, 0.6), (Link(2),)),
    )
    graph = Graph(nodes, ((-1.0,) * 3, (1.0,) * 3), "Tiled floor")
    root = ir.node("material", ir.node("plane"), blender_material=graph)
    cameras = [
        look_at((0.0, -4.0 + 0.04 * k, 0.6), (0.0, 40.0, -0.2), lens=35.0) for k in range(frames)
    ]
    return root, cameras


def horizon(runner, size=(320, 180), frames: int = 30, reference_samples: int = 64) -> dict:
    """Footprint filtering against plain texel reads on horizon_floor, each frame at 1 sample,
    against a reference of `reference_samples` jittered samples of plain reads: the PSNR and
    the flicker (the mean change from frame to frame that the reference's own change does not
    explain)."""
    import numpy as np
    from spheretracer.sdf_engine import codegen, frame

    from bench.scenes import _frame, sun

    root, cameras = horizon_floor(size, frames)
    base = _frame(root, cameras[0], [sun((0.8, 0.0, 0.6))], size, adaptive_threshold=0.0)
    compiled = runner.compile(codegen.generate(root))

    def render(camera, **settings):
        f = replace(base.frame, camera=camera, settings=replace(base.frame.settings, **settings))
        params = codegen.pack_params(root, frame.frame_context(f.camera, f.film, f.settings))
        image, _ = runner.render_frame(compiled, f, params)
        return np.clip(image["color"][..., :3], 0.0, 1.0)  # (as a display shows it)

    shots = {"filtered": [], "plain": [], "reference": []}
    for camera in cameras:
        shots["filtered"].append(render(camera, texture_filter=True))
        shots["plain"].append(render(camera, texture_filter=False))
        shots["reference"].append(render(camera, texture_filter=False, samples=reference_samples))

    def psnr(a, b):
        return float(10.0 * np.log10(1.0 / max(float(np.mean((a - b) ** 2)), 1e-12)))

    out = {"size": list(size), "frames": frames, "reference_samples": reference_samples}
    ref = shots["reference"]
    for name in ("filtered", "plain"):
        own = shots[name]
        psnrs = [psnr(a, b) for a, b in zip(own, ref, strict=True)]
        out[f"{name}_psnr_db"] = round(float(np.mean(psnrs)), 2)
        flicker = [
            np.mean(np.abs((own[k] - own[k - 1]) - (ref[k] - ref[k - 1]))) for k in range(1, frames)
        ]
        out[f"{name}_flicker"] = round(float(np.mean(flicker)), 5)
    out["psnr_gain_db"] = round(out["filtered_psnr_db"] - out["plain_psnr_db"], 2)
    out["flicker_ratio"] = round(out["filtered_flicker"] / max(out["plain_flicker"], 1e-12), 3)
    return out


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=5)
    args = parser.parse_args(argv)
    load_addon()
    from spheretracer.sdf_engine import codegen, frame, ir, standalone

    import bench.scenes as bench_scenes
    from bench.machine import RESULTS, cpu_model, store

    runner = standalone.Runner()

    def folded(scene):
        f = scene.frame
        ctx = frame.frame_context(f.camera, f.film, f.settings)
        return codegen.generate(scene.root, codegen.constant_slots(scene.root, ctx))

    def times(scene, compiled):
        f = scene.frame
        params = codegen.pack_params(scene.root, frame.frame_context(f.camera, f.film, f.settings))
        runner.render_frame(compiled, f, params)  # warm-up
        return [runner.render_frame(compiled, f, params)[1] for _ in range(args.frames)]

    own = bench_scenes.demo_scene(size=(960, 540))
    scenes = {
        "own": own,
        "blender": replace(own, root=with_blender_materials(own.root)),
        "no_image": replace(own, root=with_blender_materials(own.root, image=False)),
    }
    compiled = {name: runner.compile(folded(s)) for name, s in scenes.items()}
    runs = {name: [] for name in scenes}
    for _ in range(2):  # alternated: the machine's load drifts
        for name, scene in scenes.items():
            runs[name] += times(scene, compiled[name])
    demo = {name: statistics.median(ms) for name, ms in runs.items()}
    result = {
        "cpu": cpu_model(),
        "frames": 2 * args.frames,
        "demo": {
            "own_ms_median": round(demo["own"], 1),
            "blender_ms_median": round(demo["blender"], 1),
            "ratio": round(demo["blender"] / demo["own"], 3),
            # (the last round's textured demo, without the image: the same row as before)
            "no_image_ms_median": round(demo["no_image"], 1),
            "no_image_ratio": round(demo["no_image"] / demo["own"], 3),
            "shader_nodes_a_body": len(textured(ir.materials(own.root)[0]).nodes),
            "bodies": len(ir.materials(own.root)),
            "own_compile_ms": round(compiled["own"].compile_ms, 1),
            "blender_compile_ms": round(compiled["blender"].compile_ms, 1),
        },
    }
    sphere = ir.node("sphere")
    plain = ir.node("material", sphere, base_color=(0.8, 0.2, 0.1))
    chain = ir.node("material", sphere, blender_material=chain_of(30))
    programs = {}
    for name, root in (("plain", plain), ("chain", chain)):
        programs[f"{name}_viewport"] = codegen.generate(root)
        programs[f"{name}_final"] = folded(replace(own, root=root))
    samples = {key: [] for key in programs}
    for _ in range(5):  # alternated, each a fresh program object: the machine's load drifts
        for key, program in programs.items():
            samples[key].append(runner.compile(program).compile_ms)
    compile_ms = {key: round(statistics.median(ms), 1) for key, ms in samples.items()}
    result["compile"] = {
        "nodes": 30,
        **compile_ms,
        "viewport_ratio": round(compile_ms["chain_viewport"] / compile_ms["plain_viewport"], 3),
        "final_ratio": round(compile_ms["chain_final"] / compile_ms["plain_final"], 3),
    }
    result["horizon"] = horizon(runner)
    result["targets"] = {label: bool(test(result)) for label, test in TARGETS.items()}
    store("materials", result, RESULTS)
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    status = main(sys.argv[1:])
    sys.stdout.flush()
    os._exit(status)
