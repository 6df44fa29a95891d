"""Baking: the field sampled near its surface only, into an OpenVDB level set, and meshed.

Blocks of LEAF^3 voxels (OpenVDB's leaf nodes) are found top-down: a block is split only where
its centre's distance says the surface may cross it (the field is L-Lipschitz, so |f(c)| >
L (r + band) rules the block out), so the samples grow with the surface's area, not the box's
volume. The leaf blocks' voxels then go into a FloatGrid chunk by chunk, and the grid's sign
is flood-filled. Meshing is OpenVDB's volume-to-mesh; its vertices are projected onto the
surface along the gradient, and the material and base colour are sampled at the vertices and
the faces' centres, so the mesh wears the render's colours and IndexMA.

The sampler is any function from points to Samples: the GPU probe program in Blender
(blender/gpu_runtime.PointSampler, the same code that renders), numpy_sampler for tests.
Pure numpy + openvdb (bundled with Blender's Python; `vdb.openvdb_module()`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Generator
from dataclasses import dataclass

import numpy as np

from . import bounds, evaluate, ir
from .registry import FrameContext
from .vdb import BakeError, openvdb_module

LEAF = 8  # voxels along a block's side: one OpenVDB leaf node
BAND = 3.0  # the level set's half width in voxels (OpenVDB's LEVEL_SET_HALF_WIDTH)
CHUNK = 8  # leaf blocks along a chunk's side: the dense array handed to OpenVDB at once
BATCH = 1 << 20  # points a sampler call: one draw of the probe
TOP_CELLS = 16  # the coarsest level has about this many blocks along the longest side
# Peak memory a triangle of the result costs: the grid's band, the mesher's arrays, the
# projection's and the Blender mesh's (bench/bake.py: peak RSS less Blender's own, per triangle)
BYTES_PER_TRIANGLE = 190
ESTIMATE_RESOLUTION = 48  # voxels along the longest side of the estimating pass (a mesh)


@dataclass(frozen=True)
class Samples:
    distance: np.ndarray  # (N,) float32
    id: np.ndarray | None = None  # (N,) int32: the material index (IndexMA's), with surface
    color: np.ndarray | None = None  # (N, 3) base colour, with surface
    gradient: np.ndarray | None = None  # (N, 3) unit, with a gradient step


# (points (N, 3), gradient_step=0.0, surface=False) -> Samples: the distance always, the
# gradient and the surface (material index and base colour) where asked for (why: most of
# the samples need the distance alone, and each more costs a read-back or an evaluation)
Sampler = Callable[..., Samples]
Progress = Generator[tuple[float, str], None, object]  # yields (done 0..1, what), returns


def numpy_sampler(root: ir.Node, ctx: FrameContext | None = None) -> Sampler:
    """The numpy evaluator's field (evaluate.py), the oracle of the GPU sampler."""

    def sample(points: np.ndarray, gradient_step: float = 0.0, surface: bool = False):
        p = np.asarray(points, dtype=np.float64)
        d = evaluate.distance(root, p, ctx)
        ids = color = gradient = None
        if surface:
            found = evaluate.surface(root, p, ctx)
            ids = found["id"].astype(np.int32)
            color = np.asarray(found["base_color"], dtype=np.float32)
        if gradient_step > 0.0:
            g = np.stack(
                [
                    evaluate.distance(root, p + e, ctx) - evaluate.distance(root, p - e, ctx)
                    for e in np.eye(3) * gradient_step
                ],
                axis=-1,
            )
            gradient = g / np.maximum(np.linalg.norm(g, axis=-1, keepdims=True), 1e-30)
        return Samples(d.astype(np.float32), ids, color, gradient)

    return sample


@dataclass(frozen=True)
class Region:
    """The voxels baked: voxel (i, j, k) sits at origin + (i, j, k) * voxel, i < shape."""

    origin: tuple[float, float, float]
    voxel: float
    shape: tuple[int, int, int]

    @property
    def blocks(self) -> tuple[int, int, int]:
        return tuple(-(-s // LEAF) for s in self.shape)

    def transform_matrix(self) -> list[list[float]]:
        """OpenVDB's index-to-world matrix (row vectors: the translation is the last row)."""
        h = self.voxel
        return [[h, 0, 0, 0], [0, h, 0, 0], [0, 0, h, 0], [*self.origin, 1.0]]


def bake_box(
    root: ir.Node, ctx: FrameContext, limit: tuple | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) that holds the surface: the tree's bound (bounds.py), within `limit` (lo, hi)
    where given. An unbounded field without a limit is a BakeError."""
    b = bounds.all_bounds(root, ctx)[id(root)]
    lo, hi = np.asarray(b.lo, dtype=np.float64), np.asarray(b.hi, dtype=np.float64)
    if limit is not None:
        lo, hi = np.maximum(lo, limit[0]), np.minimum(hi, limit[1])
    if np.any(hi - lo >= bounds.BIG / 2):
        raise BakeError("the field is unbounded (an infinite plane or repetition): set a box")
    if np.any(hi <= lo):
        raise BakeError("nothing to bake: the box holds no part of the field's bound")
    return lo, hi


def region_of(lo, hi, voxel: float) -> Region:
    """The voxels that cover (lo, hi) with BAND + 1 voxels to spare, so the band closes."""
    pad = (BAND + 1.0) * voxel
    lo, hi = np.asarray(lo) - pad, np.asarray(hi) + pad
    shape = tuple(int(v) for v in np.maximum(np.ceil((hi - lo) / voxel), 1).astype(np.int64) + 1)
    return Region(tuple(float(v) for v in lo), float(voxel), shape)


def voxel_for(lo, hi, resolution: int) -> float:
    """The voxel size that gives `resolution` voxels along the box's longest side."""
    return float(np.max(np.asarray(hi) - np.asarray(lo))) / max(int(resolution), 1)


def _centres(region: Region, blocks: np.ndarray, size: int) -> np.ndarray:
    return np.asarray(region.origin) + (blocks * size + (size - 1) / 2.0) * region.voxel


def near_blocks(
    sample: Sampler, region: Region, lipschitz: float = 1.0
) -> Generator[tuple[float, str], None, np.ndarray]:
    """-> (K, 3) int64 leaf block coordinates (in units of LEAF voxels) whose voxels may lie
    within BAND voxels of the surface, found top-down."""
    levels = max(0, math.ceil(math.log2(max(max(region.blocks) / TOP_CELLS, 1.0))))
    size = LEAF << levels
    counts = [-(-s // size) for s in region.shape]
    blocks = np.stack(np.meshgrid(*map(np.arange, counts), indexing="ij"), -1).reshape(-1, 3)
    children = np.stack(np.meshgrid(*[np.arange(2)] * 3, indexing="ij"), -1).reshape(-1, 3)
    for level in range(levels + 1):
        radius = (size - 1) / 2.0 * math.sqrt(3.0) * region.voxel
        reach = lipschitz * (radius + BAND * region.voxel) * (1.0 + 1e-4)
        keep = np.zeros(len(blocks), dtype=bool)
        for at in range(0, len(blocks), BATCH):
            part = blocks[at : at + BATCH]
            keep[at : at + BATCH] = np.abs(sample(_centres(region, part, size)).distance) <= reach
            yield 0.1 * (level + at / max(len(blocks), 1)) / (levels + 1), "Finding the surface"
        blocks = blocks[keep]
        if size == LEAF:
            break
        size //= 2
        blocks = (blocks[:, None, :] * 2 + children[None]).reshape(-1, 3)
        blocks = blocks[np.all(blocks * size < np.asarray(region.shape), axis=1)]
    return blocks


def estimate(counts: tuple[int, int], voxels: tuple[float, float], voxel: float):
    """(bytes, triangles) a bake at `voxel` would take, from the triangle counts of two coarse
    meshes (voxel sizes `voxels`, the second half the first): triangles grow as voxel^-a, a = 2
    for a smooth surface and more for a fractal, whose area grows as detail resolves."""
    t0, t1 = max(counts[0], 1), max(counts[1], 1)
    growth = min(max(math.log(t1 / t0) / math.log(voxels[0] / voxels[1]), 2.0), 3.0)
    triangles = t1 * (voxels[1] / voxel) ** growth
    return int(triangles * BYTES_PER_TRIANGLE), int(triangles)


def _triangles(sample: Sampler, region: Region, lipschitz: float) -> int:
    """How many triangles a bake of `region` makes (a coarse one, for estimate())."""
    blocks = run(near_blocks(sample, region, lipschitz))
    grid = run(level_set(sample, region, blocks))
    return sum(len(f) * (f.shape[1] - 2) for f in grid.convertToPolygons(0.0, 0.0)[1:])


def level_set(
    sample: Sampler, region: Region, blocks: np.ndarray, cancelled=lambda: False
) -> Generator[tuple[float, str], None, object]:
    """-> a FloatGrid level set (distance in world units, clamped to +-BAND voxels) of the
    field over `blocks`, the sign flood-filled, named "distance"."""
    vdb = openvdb_module()
    background = BAND * region.voxel
    grid = vdb.FloatGrid(background)
    grid.transform = vdb.createLinearTransform(region.transform_matrix())
    grid.gridClass = vdb.GridClass.LEVEL_SET
    grid.name = "distance"
    if len(blocks) == 0:
        return grid
    chunk_of = blocks // CHUNK
    order = np.lexsort((chunk_of[:, 2], chunk_of[:, 1], chunk_of[:, 0]))
    blocks, chunk_of = blocks[order], chunk_of[order]
    starts = np.flatnonzero(np.r_[True, np.any(chunk_of[1:] != chunk_of[:-1], axis=1)])
    ends = np.r_[starts[1:], len(blocks)]
    # a block's voxels relative to its first, in world units (float32: what the GPU takes)
    offsets = np.stack(np.meshgrid(*[np.arange(LEAF)] * 3, indexing="ij"), -1).reshape(-1, 3)
    offsets = (offsets * region.voxel).astype(np.float32)
    origin = np.asarray(region.origin)
    per_batch = max(1, BATCH // LEAF**3)
    pending: list[int] = []  # chunk numbers whose blocks are in the next batch

    def flush(chunks: list[int]):
        first, last = starts[chunks[0]], ends[chunks[-1]]
        corners = (origin + blocks[first:last] * LEAF * region.voxel).astype(np.float32)
        points = (corners[:, None, :] + offsets[None]).reshape(-1, 3)
        values = sample(points).distance.reshape(-1, LEAF, LEAF, LEAF)
        np.clip(values, -background, background, out=values)
        for c in chunks:
            corner = chunk_of[starts[c]] * CHUNK * LEAF
            # the chunk as (block x, voxel x, block y, voxel y, block z, voxel z): its blocks
            # go in with one indexed assignment
            dense = np.full((CHUNK, LEAF) * 3, background, dtype=np.float32)
            at = (blocks[starts[c] : ends[c]] - chunk_of[starts[c]] * CHUNK).T
            dense[at[0], :, at[1], :, at[2], :] = values[starts[c] - first : ends[c] - first]
            grid.copyFromArray(dense.reshape((CHUNK * LEAF,) * 3), tuple(int(v) for v in corner))

    for c in range(len(starts)):  # chunks into batches of at most BATCH points
        if pending and ends[c] - starts[pending[0]] > per_batch:
            flush(pending)
            pending = []
            if cancelled():
                return None
            yield 0.1 + 0.6 * starts[c] / len(blocks), "Sampling the field"
        pending.append(c)
    if pending:
        flush(pending)
    if cancelled():
        return None
    grid.signedFloodFill()
    return grid


@dataclass
class Mesh:
    vertices: np.ndarray  # (V, 3) float32, on the surface (projected along the gradient)
    normals: np.ndarray  # (V, 3) the field's unit gradient there
    colors: np.ndarray  # (V, 3) base colour at each vertex
    faces: list[np.ndarray]  # (T, 3) triangles and (Q, 4) quads, indices into vertices
    face_ids: np.ndarray  # (T + Q,) material index at each face's centre

    @property
    def triangle_count(self) -> int:
        return sum(len(f) * (f.shape[1] - 2) for f in self.faces)


PROJECTIONS = 2  # Newton steps onto the surface: the second leaves float32's error


def to_mesh(
    sample: Sampler, grid, region: Region, adaptivity: float = 0.0
) -> Generator[tuple[float, str], None, Mesh]:
    """OpenVDB's mesh of the zero level set, its vertices moved onto the field's surface
    along the gradient (at most one voxel each time: a vertex never jumps to another sheet)."""
    p, triangles, quads = grid.convertToPolygons(0.0, float(adaptivity))
    del grid  # (the caller let go of it: its band is as large as the mesh)
    yield 0.8, "Meshing"
    h = region.voxel
    for step in range(PROJECTIONS):  # the last also samples the colours (it moves a hair)
        at_vertices = _batched(sample, p, 0.25 * h, surface=step == PROJECTIONS - 1)
        p -= np.clip(at_vertices.distance, -h, h)[:, None] * at_vertices.gradient
        yield 0.8 + 0.05 * (step + 1), "Projecting onto the surface"
    # (reversed: OpenVDB winds its faces inwards; Blender and the volume test want outwards)
    faces = [np.ascontiguousarray(f[:, ::-1], dtype=np.int32) for f in (triangles, quads) if len(f)]
    del triangles, quads
    face_ids = np.concatenate([_face_ids(sample, p, f) for f in faces]) if faces else np.zeros(0)
    yield 0.95, "Sampling colours"
    return Mesh(p, at_vertices.gradient, at_vertices.color, faces, face_ids.astype(np.int32))


def _face_ids(sample: Sampler, p: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The material index at each face's centre, a batch at a time (why: p[faces] of 25 M
    faces would be a gigabyte)."""
    ids = []
    for at in range(0, len(faces), BATCH):
        f = faces[at : at + BATCH]
        centre = sum(p[f[:, k]] for k in range(f.shape[1])) / f.shape[1]
        ids.append(sample(centre, surface=True).id)
    return np.concatenate(ids)


def _batched(sample: Sampler, points: np.ndarray, gradient_step: float, surface: bool) -> Samples:
    """sample() over any number of points, BATCH at a time, into float32 arrays."""
    n = len(points)
    distance = np.zeros(n, np.float32)
    ids = np.zeros(n, np.int32) if surface else None
    color = np.zeros((n, 3), np.float32) if surface else None
    gradient = np.zeros((n, 3), np.float32) if gradient_step > 0.0 else None
    for at in range(0, n, BATCH):
        s = sample(points[at : at + BATCH], gradient_step, surface)
        part = slice(at, at + len(s.distance))
        distance[part] = s.distance
        if surface:
            ids[part], color[part] = s.id, s.color
        if gradient is not None:
            gradient[part] = s.gradient
    return Samples(distance, ids, color, gradient)


@dataclass(frozen=True)
class Request:
    """What to bake: voxels along the box's longest side, or a triangle budget that picks
    them; adaptivity (0..1, OpenVDB's); the most memory the bake may take."""

    resolution: int = 128
    voxel: float = 0.0  # > 0: the voxel size outright, instead of `resolution`
    triangle_budget: int = 0  # > 0: choose the voxel size for about this many triangles
    adaptivity: float = 0.0
    memory_limit: int = 4 << 30  # bytes
    limit: tuple | None = None  # (lo, hi) world box the bake stays inside


def plan(
    sample: Sampler, root: ir.Node, ctx: FrameContext, request: Request
) -> Generator[tuple[float, str], None, Region]:
    """The region to bake: refuses (BakeError) an unbounded field without a box, or a bake
    whose estimate exceeds the memory limit, before the costly sampling."""
    lo, hi = bake_box(root, ctx, request.limit)
    lipschitz = ir.lipschitz(root)
    voxels = tuple(voxel_for(lo, hi, n * ESTIMATE_RESOLUTION) for n in (1, 2))
    counts = tuple(_triangles(sample, region_of(lo, hi, v), lipschitz) for v in voxels)
    yield 0.05, "Estimating"
    voxel = request.voxel if request.voxel > 0.0 else voxel_for(lo, hi, request.resolution)
    if request.triangle_budget > 0:  # (the smooth-surface rate: a fractal overshoots)
        voxel = voxels[1] * math.sqrt(max(counts[1], 1) / request.triangle_budget)
    needed, _ = estimate(counts, voxels, voxel)
    if needed > request.memory_limit:
        raise BakeError(
            f"the bake would need about {needed / 2**30:.1f} GiB, more than the limit of "
            f"{request.memory_limit / 2**30:.1f} GiB: choose a larger voxel size"
        )
    return region_of(lo, hi, voxel)


def clipped(sample: Sampler, lo, hi) -> Sampler:
    """The field intersected with the box (lo, hi): a bake inside a box is a solid closed by
    the box's faces, not a surface cut open (max of two 1-Lipschitz fields is one)."""
    centre, half = (np.asarray(hi) + np.asarray(lo)) / 2.0, (np.asarray(hi) - np.asarray(lo)) / 2.0

    def sample_clipped(points: np.ndarray, gradient_step: float = 0.0, surface: bool = False):
        s = sample(points, gradient_step, surface)
        q = np.abs(np.asarray(points, dtype=np.float64) - centre) - half
        box = np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)
        outside = box > s.distance
        gradient = s.gradient
        if gradient is not None and np.any(outside):
            # the box's gradient: the axis of the largest q inside it, the clamped q outside
            g = np.where(q >= q.max(axis=-1, keepdims=True), 1.0, 0.0) * (box <= 0)[:, None]
            g = g + np.maximum(q, 0.0) * (box > 0)[:, None]
            g *= np.sign(np.asarray(points) - centre)
            g /= np.maximum(np.linalg.norm(g, axis=-1, keepdims=True), 1e-30)
            gradient = np.where(outside[:, None], g, gradient)
        return Samples(np.maximum(s.distance, box).astype(np.float32), s.id, s.color, gradient)

    return sample_clipped


def bake_level_set(
    sample: Sampler,
    root: ir.Node,
    ctx: FrameContext,
    request: Request,
    cancelled=lambda: False,
) -> Progress:
    """-> (grid, region), or None when cancelled."""
    if request.limit is not None:
        sample = clipped(sample, *request.limit)
    region = yield from plan(sample, root, ctx, request)
    blocks = yield from near_blocks(sample, region, ir.lipschitz(root))
    grid = yield from level_set(sample, region, blocks, cancelled=cancelled)
    return None if grid is None else (grid, region)


def bake_mesh(
    sample: Sampler,
    root: ir.Node,
    ctx: FrameContext,
    request: Request,
    cancelled=lambda: False,
) -> Progress:
    """-> Mesh, or None when cancelled."""
    baked = yield from bake_level_set(sample, root, ctx, request, cancelled)
    if baked is None:
        return None
    if request.limit is not None:
        sample = clipped(sample, *request.limit)
    steps = to_mesh(sample, *baked, request.adaptivity)
    del baked  # why: to_mesh frees the grid once it has meshed it
    return (yield from steps)


def run(steps: Progress, on_progress=lambda done, what: None):
    """Drains a bake's generator, reporting its progress; -> what it returns."""
    try:
        while True:
            on_progress(*next(steps))
    except StopIteration as stop:
        return stop.value
