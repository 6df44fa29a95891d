"""Packs the repository into an installable Blender extension zip, honouring the manifest's
[build] paths_exclude_pattern (gitignore-style: a leading "/" anchors at the root, a trailing
"/" matches directories only, "*" globs within one name). Usage: package.py --output dist"""

from __future__ import annotations

import argparse
import fnmatch
import os
import sys
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _matches(rel_parts: tuple[str, ...], is_dir: bool, pattern: str) -> bool:
    anchored = pattern.startswith("/")
    dir_only = pattern.endswith("/")
    body = pattern.strip("/")
    if dir_only and not is_dir:
        return False
    if anchored or "/" in body:
        return fnmatch.fnmatchcase("/".join(rel_parts), body)
    return fnmatch.fnmatchcase(rel_parts[-1], body)


def included_files(root: Path, patterns: list[str]) -> list[Path]:
    files = []
    for dirpath, dirnames, filenames in os.walk(root):
        rel = Path(dirpath).relative_to(root).parts
        dirnames[:] = sorted(
            d for d in dirnames if not any(_matches(rel + (d,), True, p) for p in patterns)
        )
        for name in sorted(filenames):
            if not any(_matches(rel + (name,), False, p) for p in patterns):
                files.append(Path(dirpath, name))
    return files


def build(output: Path, root: Path = ROOT) -> Path:
    manifest = tomllib.loads((root / "blender_manifest.toml").read_text(encoding="utf-8"))
    patterns = manifest.get("build", {}).get("paths_exclude_pattern", [])
    output.mkdir(parents=True, exist_ok=True)
    target = output / f"{manifest['id']}-{manifest['version']}.zip"
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in included_files(root, patterns):
            archive.write(path, path.relative_to(root).as_posix())
    return target


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--output", type=Path, default=ROOT / "dist")
    args = parser.parse_args(argv)
    print(build(args.output))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
