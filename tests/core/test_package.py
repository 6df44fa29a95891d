"""`make package` builds a zip Blender installs: manifest at the root, exclusions honoured."""

import tomllib
import zipfile

from package import build
from support import ROOT


def test_the_manifest_declares_what_blender_requires():
    manifest = tomllib.loads((ROOT / "blender_manifest.toml").read_text())
    assert manifest["schema_version"] == "1.0.0"
    assert manifest["type"] == "add-on"
    assert manifest["license"] == ["SPDX:GPL-3.0-or-later"]
    for key in ("id", "name", "tagline", "maintainer", "version", "blender_version_min"):
        assert manifest[key]


def test_the_zip_holds_the_add_on_and_none_of_the_development_files(tmp_path):
    names = set(zipfile.ZipFile(build(tmp_path)).namelist())
    assert {
        "blender_manifest.toml",
        "__init__.py",
        "sdf_engine/glsl/main.glsl",
        "node_tree/nodes.py",
        "sdf_engine/ops/primitives/sphere.py",
    } <= names
    for name in names:
        assert not name.startswith(("tests/", "tools/", ".git", ".ci/", ".venv/", "out/"))
        assert "__pycache__" not in name and name != "Makefile"
