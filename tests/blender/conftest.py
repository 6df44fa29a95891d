"""Tests that need the real bpy module (pip `bpy`) but no GPU."""

import pytest

pytest.importorskip("bpy", reason="needs the pip bpy module (make test installs it)")


@pytest.fixture(autouse=True)
def _registered(addon):
    return addon
