"""The bake's sparse sampling and meshing (sdf_engine/bake.py) on the numpy evaluator: the
blocks it samples follow the surface's area, the mesh's volume and position are right, a
triangle budget picks the voxel size, and a cancelled bake returns nothing."""

import numpy as np
import pytest
from spheretracer.sdf_engine import bake
from spheretracer.sdf_engine.ir import node
from spheretracer.sdf_engine.registry import FrameContext

pytest.importorskip("bpy", reason="OpenVDB comes with Blender's Python modules")
CTX = FrameContext()
BALL = node("sphere", radius=1.0)


def _blocks(root, resolution):
    sample = bake.numpy_sampler(root, CTX)
    lo, hi = bake.bake_box(root, CTX)
    region = bake.region_of(lo, hi, bake.voxel_for(lo, hi, resolution))
    return bake.run(bake.near_blocks(sample, region)), region


def test_sampled_blocks_grow_with_the_area_not_the_volume():
    coarse, _ = _blocks(BALL, 64)
    fine, region = _blocks(BALL, 128)
    assert 3.0 < len(fine) / len(coarse) < 5.0  # twice the resolution: ~4x the blocks
    # and every block that the surface crosses is among them
    centres = bake._centres(region, fine, bake.LEAF)
    r = np.linalg.norm(centres, axis=1)
    assert np.all(np.abs(r - 1.0) <= np.sqrt(3) * bake.LEAF * region.voxel)
    every = np.stack(np.meshgrid(*map(np.arange, region.blocks), indexing="ij"), -1).reshape(-1, 3)
    near = np.abs(np.linalg.norm(bake._centres(region, every, bake.LEAF), axis=1) - 1.0)
    crossed = every[near < 0.5 * bake.LEAF * region.voxel]
    assert {tuple(b) for b in crossed} <= {tuple(b) for b in fine}


def test_a_sphere_bakes_to_its_volume_and_radius():
    sample = bake.numpy_sampler(BALL, CTX)
    mesh = bake.run(bake.bake_mesh(sample, BALL, CTX, bake.Request(resolution=48)))
    r = np.linalg.norm(mesh.vertices, axis=1)
    assert np.allclose(r, 1.0, atol=1e-4)
    assert np.allclose(np.sum(mesh.normals * mesh.vertices, axis=1), 1.0, atol=1e-3)
    v = mesh.vertices.astype(np.float64)
    volume = sum(
        np.einsum("ij,ij->", v[f[:, 0]], np.cross(v[f[:, k]], v[f[:, k + 1]])) / 6.0
        for f in mesh.faces
        for k in range(1, f.shape[1] - 1)
    )
    assert volume == pytest.approx(4.0 / 3.0 * np.pi, rel=0.01)  # > 0: faces wind outwards


def test_a_triangle_budget_picks_the_voxel_size():
    sample = bake.numpy_sampler(BALL, CTX)
    for budget in (5_000, 40_000):
        mesh = bake.run(bake.bake_mesh(sample, BALL, CTX, bake.Request(triangle_budget=budget)))
        assert 0.5 * budget < mesh.triangle_count < 2.0 * budget


def test_adaptivity_merges_flat_faces():
    box = node("box", half_size=(0.7, 0.5, 0.3))
    sample = bake.numpy_sampler(box, CTX)
    dense = bake.run(bake.bake_mesh(sample, box, CTX, bake.Request(resolution=64)))
    merged = bake.run(bake.bake_mesh(sample, box, CTX, bake.Request(resolution=64, adaptivity=0.5)))
    assert merged.triangle_count < 0.5 * dense.triangle_count


def test_a_cancelled_bake_returns_nothing():
    sample = bake.numpy_sampler(BALL, CTX)
    steps = bake.bake_mesh(sample, BALL, CTX, bake.Request(resolution=64), cancelled=lambda: True)
    assert bake.run(steps) is None


def test_refusals_say_why():
    sample = bake.numpy_sampler(node("plane"), CTX)
    with pytest.raises(bake.BakeError, match="unbounded"):
        bake.run(bake.bake_mesh(sample, node("plane"), CTX, bake.Request()))
    sample = bake.numpy_sampler(BALL, CTX)
    tiny = bake.Request(voxel=1e-4, memory_limit=1 << 30)
    with pytest.raises(bake.BakeError, match=r"about [\d.]+ GiB, more than the limit of 1.0"):
        bake.run(bake.bake_mesh(sample, BALL, CTX, tiny))
