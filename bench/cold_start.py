"""cold_start_s (issue 6): a fresh process opens the demo .blend and renders it headless to a
file, timed from before the process starts to the file on disk, as a render farm runs a job.
The child is plain pip bpy with the add-on registered, as tests and pipelines drive it. Run by
bench/speed.py; prints one JSON line. With --child it is that child."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "out" / "demo.blend"


def child(blend: str, output: str) -> None:
    sys.path.insert(0, str(ROOT / "tools"))
    import bpy
    from addon_loader import load_addon

    load_addon().register()
    bpy.ops.wm.open_mainfile(filepath=blend)
    bpy.context.scene.render.filepath = output
    bpy.context.scene.render.image_settings.file_format = 'PNG'
    bpy.ops.render.render(write_still=True)
    sys.stdout.flush()
    os._exit(0)  # why: bpy 4.5 can hang at exit after GPU rendering


def timed_run(blend: Path, shader_cache: bool) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        output = Path(tmp) / "frame.png"
        env = dict(os.environ)
        if not shader_cache:
            env["MESA_SHADER_CACHE_DISABLE"] = "true"
        else:
            env.pop("MESA_SHADER_CACHE_DISABLE", None)
        started = time.perf_counter()
        subprocess.run(
            [sys.executable, __file__, "--child", str(blend), str(output)],
            check=True,
            capture_output=True,
            env=env,
        )
        seconds = time.perf_counter() - started
        if not output.exists():
            raise RuntimeError("the cold-start render wrote no file")
        return seconds


def main() -> None:
    if not DEMO.exists():  # `make demo` writes it
        subprocess.run([sys.executable, str(ROOT / "tools" / "render_demo.py")], check=True)
    import_s = _bpy_import_seconds()
    cold = timed_run(DEMO, shader_cache=False)
    timed_run(DEMO, shader_cache=True)  # fills Mesa's on-disk cache
    warm = timed_run(DEMO, shader_cache=True)
    print(
        json.dumps(
            {
                "cold_start_s": cold,
                "with_mesa_shader_cache_s": warm,
                "import_bpy_s": import_s,
                "file": "out/demo.blend (1280x720, its own samples)",
            }
        )
    )


def _bpy_import_seconds() -> float:
    started = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import bpy, os; os._exit(0)"], check=True)
    return time.perf_counter() - started


if __name__ == "__main__":
    if sys.argv[1:2] == ["--child"]:
        child(sys.argv[2], sys.argv[3])
    else:
        main()
