"""Signed distance grids: a Blender mesh as a Shape (the Mesh Object node). A dense block of
distances in the mesh's own space, narrow-banded (|value| <= band), built by OpenVDB from the
mesh's triangles, read back by the GPU from rows of the data texture with trilinear
interpolation, and by numpy from the very same rows (`sample`), so the two agree.

Beyond the grid's box the field is the distance to the box plus the band: the box holds the
mesh with the band to spare, so every path to the surface crosses the box and then at least
the band (a bound that meets the grid's values at its faces). Inside, far from the surface,
the values are clamped to +-band: still bounds, so rays step a band at a time there."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .vdb import openvdb_module

HEAD_ROWS = 2  # (origin xyz, voxel), (nx, ny, nz, band); then the values, four a row
BAND_VOXELS = 3.0
MAX_VOXELS = 1 << 25  # 32 M values: 8 M rows of the data texture, half of what it holds


@dataclass(frozen=True, eq=False)
class Grid:
    values: np.ndarray  # (nx, ny, nz) float32, voxel (i, j, k) at origin + (i, j, k) voxel
    origin: tuple[float, float, float]
    voxel: float
    band: float  # |values| <= band, and the field is at most 1-Lipschitz (bounded())
    closed: bool = True  # the mesh was closed; else its inside is a guess
    _rows: list = field(default_factory=list, repr=False)

    @property
    def lo(self) -> np.ndarray:
        return np.asarray(self.origin, dtype=np.float64)

    @property
    def hi(self) -> np.ndarray:
        return self.lo + (np.asarray(self.values.shape) - 1) * self.voxel

    def rows(self) -> np.ndarray:
        """The data texture's rows of this grid (cached: a grid is never changed)."""
        if not self._rows:
            flat = self.values.ravel(order="F")  # index i + nx (j + ny k), as GLSL reads it
            body = np.zeros((-(-flat.size // 4), 4), dtype=np.float32)
            body.ravel()[: flat.size] = flat
            head = np.array(
                [[*self.origin, self.voxel], [*self.values.shape, self.band]], dtype=np.float32
            )
            rows = np.concatenate([head, body])
            rows.setflags(write=False)
            self._rows.append(rows)
        return self._rows[0]


@dataclass(frozen=True, eq=False)
class Placed:
    """A Mesh Object node's value: its grid (the mesh's own space) and the object's world
    matrix. Moving the object makes a new Placed around the same Grid: new block slots, the
    same data rows (no rebuild, no compile)."""

    grid: Grid
    matrix: tuple[float, ...] = (1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1)  # row-major


def steepness(values: np.ndarray, voxel: float) -> float:
    """A bound on the gradient of the trilinear interpolant of `values`: in a cell, the
    derivative along x is a convex mix of the cell's four x-edge differences, so |grad| is
    at most the root of the squares of each axis's largest edge difference (over voxel)."""
    square = np.zeros([s - 1 for s in values.shape], dtype=np.float32)
    for axis in range(3):
        d = np.abs(np.diff(values, axis=axis))
        for other in (a for a in range(3) if a != axis):  # the largest of a cell's 4 edges
            n = d.shape[other]
            d = np.maximum(d.take(range(n - 1), other), d.take(range(1, n), other))
        square += d * d
    return float(np.sqrt(square.max())) / voxel


def bounded(values: np.ndarray, origin, voxel: float, band: float, closed: bool = True) -> Grid:
    """A Grid whose field is at most 1-Lipschitz: the values divided by their steepness where
    it is above 1 (OpenVDB's band meets itself at thin parts: 1.6 measured on the monkey).
    The surface stays where it is; only the steps near it get shorter."""
    scale = max(steepness(values, voxel), 1.0)
    values = (values / scale).astype(np.float32)
    values.setflags(write=False)
    return Grid(values, tuple(float(v) for v in origin), float(voxel), band / scale, closed)


def sphere(radius: float = 0.5, voxel: float = 0.05) -> Grid:
    """A ball's grid, from the formula (the node's default, and a test's known answer)."""
    band = BAND_VOXELS * voxel
    n = int(np.ceil(2 * (radius + band + voxel) / voxel)) + 1
    origin = -(n - 1) / 2.0 * voxel
    axis = origin + np.arange(n) * voxel
    x, y, z = np.meshgrid(axis, axis, axis, indexing="ij")
    d = np.clip(np.sqrt(x * x + y * y + z * z) - radius, -band, band)
    return bounded(d, (origin,) * 3, voxel, band)


DEFAULT = Placed(sphere())


def from_dict(value) -> Placed:
    """ir.to_dict's form back (failure reports, fixtures)."""
    g = value["grid"]
    values = np.asarray(g["values"], dtype=np.float32)
    grid = Grid(values, tuple(g["origin"]), float(g["voxel"]), float(g["band"]), g["closed"])
    return Placed(grid, tuple(value["matrix"]))


def to_dict(value: Placed) -> dict:
    g = value.grid
    grid = {"values": g.values.tolist(), "origin": list(g.origin), "voxel": g.voxel}
    return {"grid": {**grid, "band": g.band, "closed": g.closed}, "matrix": list(value.matrix)}


def is_closed(triangles: np.ndarray) -> bool:
    """Every edge shared by exactly two triangles (a watertight surface)."""
    if len(triangles) == 0:
        return False
    edges = np.sort(triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64), axis=1)
    keys = np.sort(edges[:, 0] * (int(edges.max()) + 1) + edges[:, 1])
    # sorted, each key exactly twice: pairs equal, and no pair equal to the next one
    if len(keys) % 2:
        return False
    return bool(np.all(keys[0::2] == keys[1::2]) and np.all(keys[1:-1:2] != keys[2::2]))


def from_triangles(vertices: np.ndarray, triangles: np.ndarray, resolution: int) -> Grid:
    """The grid of a triangle mesh, `resolution` voxels along its longest side, by OpenVDB
    (createLevelSetFromPolygons). Raises ValueError for what cannot make a grid."""
    vertices = np.asarray(vertices, dtype=np.float32).reshape(-1, 3)
    triangles = np.asarray(triangles, dtype=np.uint32).reshape(-1, 3)
    if len(triangles) == 0:
        raise ValueError("the mesh has no faces")
    if not np.isfinite(vertices).all():
        raise ValueError("the mesh has vertices that are not numbers (NaN or infinite)")
    lo, hi = vertices.min(axis=0).astype(np.float64), vertices.max(axis=0).astype(np.float64)
    voxel = float(np.max(hi - lo)) / max(int(resolution), 2)
    if voxel <= 0.0:
        raise ValueError("the mesh has no extent (all its vertices are one point)")
    band = BAND_VOXELS * voxel
    pad = band + 2.0 * voxel
    first = np.floor((lo - pad) / voxel).astype(np.int64)
    shape = (np.ceil((hi + pad) / voxel).astype(np.int64) - first + 1).clip(2)
    if int(np.prod(shape)) > MAX_VOXELS:
        raise ValueError(
            f"a grid of {shape[0]}x{shape[1]}x{shape[2]} voxels is too large; lower the resolution"
        )
    vdb = openvdb_module()
    transform = vdb.createLinearTransform(voxel)
    level_set = vdb.FloatGrid.createLevelSetFromPolygons(
        vertices, triangles=triangles, transform=transform, halfWidth=BAND_VOXELS
    )
    values = np.empty(tuple(int(s) for s in shape), dtype=np.float32)
    level_set.copyToArray(values, ijk=tuple(int(v) for v in first))
    values = np.clip(values, -band, band)
    return bounded(values, first * voxel, voxel, band, is_closed(triangles))


def sample(rows: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(N,) the field at points `q` (the grid's own space) read from `rows` (Grid.rows) the
    way the GLSL reads them: the numpy twin of sdMeshGrid."""
    head0, head1 = rows[0].astype(np.float64), rows[1].astype(np.float64)
    origin, voxel = head0[:3], head0[3]
    n, band = head1[:3], head1[3]
    values = rows[HEAD_ROWS:].ravel()
    c = (np.asarray(q, dtype=np.float64) - origin) / voxel
    k = np.clip(c, 0.0, n - 1.0)
    outside = np.linalg.norm(c - k, axis=-1) * voxel
    i0 = np.minimum(np.floor(k), n - 2.0)
    f = k - i0
    i0 = i0.astype(np.int64)
    nx, ny = int(n[0]), int(n[1])

    def at(dx, dy, dz):
        return values[(i0[:, 0] + dx) + nx * ((i0[:, 1] + dy) + ny * (i0[:, 2] + dz))]

    x00 = at(0, 0, 0) + (at(1, 0, 0) - at(0, 0, 0)) * f[:, 0]
    x10 = at(0, 1, 0) + (at(1, 1, 0) - at(0, 1, 0)) * f[:, 0]
    x01 = at(0, 0, 1) + (at(1, 0, 1) - at(0, 0, 1)) * f[:, 0]
    x11 = at(0, 1, 1) + (at(1, 1, 1) - at(0, 1, 1)) * f[:, 0]
    y0 = x00 + (x10 - x00) * f[:, 1]
    y1 = x01 + (x11 - x01) * f[:, 1]
    inside = y0 + (y1 - y0) * f[:, 2]
    return np.where(outside > 0.0, outside + band, inside)


GLSL = """
float sdf_grid_value(int base, int i) {
    vec4 t = sdf_data(base + (i >> 2));
    return t[i & 3];
}

// A distance grid's value at q (its own space), from data rows at `row` (grids.py).
float sdMeshGrid(vec3 q, int row) {
    vec4 h0 = sdf_data(row);
    vec4 h1 = sdf_data(row + 1);
    vec3 n = h1.xyz;
    vec3 c = (q - h0.xyz) / h0.w;
    vec3 k = clamp(c, vec3(0.0), n - 1.0);
    float outside = length(c - k) * h0.w;
    if (outside > 0.0) {
        return outside + h1.w;
    }
    vec3 i0 = min(floor(k), n - 2.0);
    vec3 f = k - i0;
    int nx = int(n.x), nxy = int(n.x) * int(n.y);
    int i = int(i0.x) + nx * int(i0.y) + nxy * int(i0.z);
    int base = row + 2;
    float x00 = mix(sdf_grid_value(base, i), sdf_grid_value(base, i + 1), f.x);
    float x10 = mix(sdf_grid_value(base, i + nx), sdf_grid_value(base, i + nx + 1), f.x);
    float x01 = mix(sdf_grid_value(base, i + nxy), sdf_grid_value(base, i + nxy + 1), f.x);
    int j = i + nxy + nx;
    float x11 = mix(sdf_grid_value(base, j), sdf_grid_value(base, j + 1), f.x);
    return mix(mix(x00, x10, f.y), mix(x01, x11, f.y), f.z);
}
"""
