"""Tests that render: the GPU context exists only inside RenderEngine.render(), so they go
through bpy.ops.render.render() on llvmpipe (or a real GPU). They run in CI, never skip."""

import pytest

pytest.importorskip("bpy", reason="needs the pip bpy module (make test installs it)")


@pytest.fixture(autouse=True)
def _registered(addon):
    return addon
