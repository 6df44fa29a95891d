"""Points that instances go to (Instance on Points): per point an affine map from the
instance's space to the Join's and an optional colour, checked once when the scene is read so
that nothing non-finite or degenerate reaches the GPU. Pure numpy."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

LIMIT = 1e15  # why: farther than this float32 cannot place a body to a millimetre anyway
MIN_SCALE = 1e-6  # an instance scaled below this has collapsed: it is dropped


def singular_values(linear: np.ndarray) -> np.ndarray:
    """(N, 3, 3) -> (N, 3) singular values, largest first: the square roots of the
    eigenvalues of A = M^T M by the trigonometric solution of its characteristic cubic (Smith
    1961, "Eigenvalues of a symmetric 3 x 3 matrix"); numpy's svd takes ten times longer, and
    A's six entries and det((A - qI) / p) written out four times less than einsum and det."""
    # (element by element: numpy reduces a length-3 axis of 100,000 rows slowly)
    m = [[linear[:, i, j] for j in range(3)] for i in range(3)]

    def dot(j, k):  # column j of M with column k
        return m[0][j] * m[0][k] + m[1][j] * m[1][k] + m[2][j] * m[2][k]

    a00, a11, a22, a01, a02, a12 = dot(0, 0), dot(1, 1), dot(2, 2), dot(0, 1), dot(0, 2), dot(1, 2)
    q = (a00 + a11 + a22) / 3.0
    d0, d1, d2 = a00 - q, a11 - q, a22 - q
    p = np.sqrt((d0**2 + d1**2 + d2**2 + 2.0 * (a01**2 + a02**2 + a12**2)) / 6.0)
    round_ = p <= 1e-12 * np.maximum(q, 1e-300)  # a multiple of the identity: all equal
    inv = 1.0 / np.where(round_, 1.0, p)
    b00, b11, b22, b01, b02, b12 = d0 * inv, d1 * inv, d2 * inv, a01 * inv, a02 * inv, a12 * inv
    det = b00 * (b11 * b22 - b12**2) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02)
    phi = np.arccos(np.clip(det / 2.0, -1.0, 1.0)) / 3.0
    first = np.where(round_, q, q + 2.0 * p * np.cos(phi))
    last = np.where(round_, q, q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0))
    middle = 3.0 * q - first - last
    return np.sqrt(np.maximum(np.stack([first, middle, last], axis=1), 0.0))


def inverse(linear: np.ndarray) -> np.ndarray:
    """(N, 3, 3) inverses by the adjugate (numpy's inv is a general LU, ten times slower)."""
    c0 = np.cross(linear[:, :, 1], linear[:, :, 2])
    c1 = np.cross(linear[:, :, 2], linear[:, :, 0])
    c2 = np.cross(linear[:, :, 0], linear[:, :, 1])
    det = np.einsum("ni,ni->n", linear[:, :, 0], c0)
    return np.stack([c0, c1, c2], axis=1) / det[:, None, None]


@dataclass(frozen=True, eq=False)
class Points:
    """N points: `matrices` (N, 4, 4) float64 (instance space -> the node's space, affine),
    `colors` (N, 3) float64 linear RGB or None. Identity equality: values, not topology."""

    matrices: np.ndarray = field(default_factory=lambda: np.zeros((0, 4, 4)))
    colors: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.matrices)

    @property
    def singular(self) -> np.ndarray:
        """(N, 3) the linear parts' singular values, largest first (computed once)."""
        if "_singular" not in self.__dict__:
            object.__setattr__(self, "_singular", singular_values(self.matrices[:, :3, :3]))
        return self.__dict__["_singular"]


EMPTY = Points()
ORIGIN = Points(np.eye(4)[None])  # one instance where it stands: a node's default


def cleaned(matrices, colors=None) -> tuple[Points, list[str]]:
    """Points from raw (N, 4, 4) matrices (and (N, 3) colours), without the points that cannot
    be drawn: -> (Points, what was dropped and why, one line each)."""
    m = np.asarray(matrices, dtype=np.float64).reshape(-1, 4, 4)
    c = None if colors is None else np.asarray(colors, dtype=np.float64).reshape(-1, 3)
    notes = []
    finite = np.all(np.isfinite(m.reshape(len(m), -1)), axis=1)
    if c is not None:
        bad = ~np.all(np.isfinite(c), axis=1)
        c = np.where(bad[:, None], 1.0, c)
        if bad.any():
            notes.append(f"{int(bad.sum())} points have a colour that is not a number (white)")
    far = finite & np.any(np.abs(m[:, :3, :]) > LIMIT, axis=(1, 2))
    ok = finite & ~far
    scale = np.zeros(len(m))
    if ok.any():
        scale[ok] = singular_values(m[ok, :3, :3])[:, -1]
    flat = ok & (scale < MIN_SCALE)
    keep = ok & ~flat
    for count, why in (
        (np.count_nonzero(~finite), "positions, rotations or scales that are not numbers"),
        (np.count_nonzero(far), f"values beyond {LIMIT:g}"),
        (np.count_nonzero(flat), "a scale of zero"),
    ):
        if count:
            notes.append(f"{count} points have {why} and were left out")
    return Points(m[keep], None if c is None else c[keep]), notes


def instance_rows(points: Points) -> dict[str, np.ndarray]:
    """Per point what the GPU needs, vectorised: the inverse map as rows r0..r2 (N, 4) (as the
    Transform node packs it), the distance factor s (N,) = the smallest singular value (so the
    field stays 1-Lipschitz: |grad| <= s / s), and the largest, sigma (N,)."""
    m = points.matrices
    if len(m) == 0:
        z = np.zeros((0, 4))
        return {"r0": z, "r1": z, "r2": z, "s": np.zeros(0), "sigma": np.zeros(0)}
    linear, offset = m[:, :3, :3], m[:, :3, 3]
    back = inverse(linear)
    t = -np.einsum("nij,nj->ni", back, offset)
    rows = np.concatenate([back, t[:, :, None]], axis=2)  # (N, 3, 4)
    singular = points.singular
    return {
        "r0": rows[:, 0],
        "r1": rows[:, 1],
        "r2": rows[:, 2],
        "s": singular[:, -1],
        "sigma": singular[:, 0],
    }


def boxes(points: Points, lo, hi, rate: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The instance's box (lo, hi) with its rate, placed at every point: (N, 3) lo and hi, as
    interval arithmetic gives them (bounds.affine), and (N,) rates c s / sigma (bounds.
    inverse_mapped's)."""
    m = points.matrices
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    centre, half = (lo + hi) / 2.0, (hi - lo) / 2.0
    key = (tuple(lo), tuple(hi), rate)
    kept = points.__dict__.get("_boxes")
    if kept is not None and kept[0] == key:  # (the bounds and the group packing both ask)
        return kept[1]
    linear = m[:, :3, :3]
    middle = linear @ centre + m[:, :3, 3]
    reach = np.abs(linear) @ half
    singular = points.singular
    boxes = middle - reach, middle + reach, rate * singular[:, -1] / singular[:, 0]
    object.__setattr__(points, "_boxes", (key, boxes))
    return boxes
