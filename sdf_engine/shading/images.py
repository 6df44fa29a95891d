"""The images Image Texture nodes read: one pool a process, shared by every program. A node
holds only its image's slot (a value in the parameter block), so swapping the image compiles
nothing; the GPU reads three textures that every program binds: the slot table (where each
image's texels start, its size, how its values are stored) and the texels, every image's rows
one after another: 8-bit images as bytes (RGBA8, as exact as the file and a quarter of the
memory), the others as floats (RGBA32F: Cycles' values within 1e-3 also above 1, where
half floats are not). The numpy twin reads the very same values. Pure Python + numpy.

Texels are kept as Cycles keeps them, so that interpolation gives Cycles' values: an 8-bit
sRGB image keeps its sRGB values and is converted to linear after interpolation (Cycles'
"compress as sRGB"); every other image is scene-linear. Straight alpha is premultiplied (an
8-bit image's in integers, as Cycles does), so a transparent texel's colour does not bleed;
the Color output is divided by alpha again only where the node's Alpha output is used."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

WIDTH_SHIFT = 12
WIDTH = 1 << WIDTH_SHIFT  # texels a row of the texel texture
# What the texels may take: 1 GiB (fifteen 8-bit 4k images, or four float ones). Beyond it
# the render stops with a message that says how much the images need.
LIMIT_BYTES = 2**30
MISSING = (1.0, 0.0, 1.0, 1.0)  # Blender's colour for an image it cannot read
# Flags (the table's fourth value): how the slot's texels are stored.
SRGB, ASSOCIATED, BYTES = 1, 2, 4


class ImageError(ValueError):
    """An image the pool cannot take (too large for its memory limit)."""


@dataclass
class _Entry:
    key: object
    name: str
    levels: list[np.ndarray]  # (height, width, 4) float32 each, rows bottom-up: as stored
    flags: int
    row: int = 0  # its first row in its texel texture (bytes or floats)
    used: int = 0  # the generation that last asked for it

    @property
    def pixels(self) -> np.ndarray:
        return self.levels[0]

    @property
    def texels(self) -> int:
        return sum(level.shape[0] * level.shape[1] for level in self.levels)

    @property
    def rows(self) -> int:
        return -(-self.texels // WIDTH)

    @property
    def bytes(self) -> bool:
        return bool(self.flags & BYTES)

    @property
    def memory(self) -> int:
        return self.rows * WIDTH * (4 if self.bytes else 16)


class ImagePool:
    def __init__(self, limit_bytes: int = LIMIT_BYTES):
        self.limit_bytes = limit_bytes
        self.slots: list[_Entry | None] = []
        self.by_key: dict[object, int] = {}
        self.version = 0  # changes whenever the arrays do: the GPU copy is made again
        self.generation = 0
        self._arrays: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.missing = self.add(("missing",), "missing", np.array([[MISSING]], np.float32))

    def begin(self) -> None:
        """A new reading of the scene's materials: images it does not ask for again may be
        dropped to make room."""
        self.generation += 1

    def slot(self, key) -> int | None:
        """The slot of an image already held under `key` (marked as used), or None."""
        found = self.by_key.get(key)
        if found is not None:
            self.slots[found].used = self.generation
        return found

    def add(
        self,
        key,
        name: str,
        pixels: np.ndarray,
        srgb: bool = False,
        alpha: str = 'STRAIGHT',
        byte: bool = False,
    ):
        """`pixels`: (height, width, 4), rows bottom-up as Blender's; `srgb`: values in sRGB,
        converted after interpolation; `alpha`: Blender's alpha mode (STRAIGHT, PREMUL,
        CHANNEL_PACKED, NONE); `byte`: kept as 8 bits (an 8-bit image's own values).
        -> the slot."""
        found = self.slot(key)
        if found is not None:
            return found
        pixels = np.ascontiguousarray(pixels, dtype=np.float32)
        if pixels.ndim != 3 or pixels.shape[2] != 4 or 0 in pixels.shape:
            raise ImageError(f"image \"{name}\" has no pixels of four channels")
        pixels = np.where(np.isfinite(pixels), pixels, 0.0)  # (the reader says where)
        if byte:  # (what the RGBA8 texture holds, exactly)
            pixels = np.round(np.clip(pixels, 0.0, 1.0) * 255.0)
        else:
            pixels = pixels.copy()
        if alpha == 'NONE':
            pixels[..., 3] = 255.0 if byte else 1.0
        elif alpha == 'STRAIGHT':
            if byte:
                pixels[..., :3] = np.floor(pixels[..., :3] * pixels[..., 3:4] / 255.0)
            else:
                pixels[..., :3] *= pixels[..., 3:4]
        if byte:
            pixels = (pixels / 255.0).astype(np.float32)
        associated = alpha in ('STRAIGHT', 'PREMUL')
        levels = mip_levels(pixels, srgb, byte)
        flags = (SRGB if srgb else 0) | (ASSOCIATED if associated else 0) | (BYTES if byte else 0)
        flags |= len(levels) << 3
        entry = _Entry(key, name, levels, flags, used=self.generation)
        # An earlier state of the same image (painted, reloaded) that this reading has not
        # asked for gives its slot up.
        for i, e in enumerate(self.slots):
            if e is not None and e.name == name and e.used < self.generation and i != self.missing:
                self._drop(i)
        self._make_room(entry)
        held = [e for e in self.slots if e is not None and e.bytes == byte]
        entry.row = max((e.row + e.rows for e in held), default=0)
        free = next((i for i, e in enumerate(self.slots) if e is None), None)
        if free is None:
            free = len(self.slots)
            self.slots.append(None)
        self.slots[free] = entry
        self.by_key[key] = free
        self._changed()
        return free

    def _make_room(self, entry: _Entry) -> None:
        def need(entries) -> int:
            return sum(e.memory for e in entries)

        held = [e for e in self.slots if e is not None]
        if need([*held, entry]) <= self.limit_bytes:
            return
        # Drop what the current reading has not asked for, and close the gaps.
        for i, e in enumerate(self.slots):
            if e is not None and e.used < self.generation and i != self.missing:
                self._drop(i)
        rows = {True: 0, False: 0}
        for e in self.slots:
            if e is not None:
                e.row, rows[e.bytes] = rows[e.bytes], rows[e.bytes] + e.rows
        self._changed()
        kept = [e for e in self.slots if e is not None]
        if need([*kept, entry]) > self.limit_bytes:
            mib = need([entry]) / 2**20
            raise ImageError(
                f"image \"{entry.name}\" ({entry.pixels.shape[1]} x {entry.pixels.shape[0]}, "
                f"{mib:.0f} MiB) does not fit in the {self.limit_bytes / 2**20:.0f} MiB the "
                f"engine keeps for images ({need(kept) / 2**20:.0f} MiB in use): use a "
                "smaller image"
            )

    def _drop(self, slot: int) -> None:
        del self.by_key[self.slots[slot].key]
        self.slots[slot] = None
        self._changed()

    def _changed(self) -> None:
        self.version += 1
        self._arrays = None

    def name_of(self, slot: int) -> str | None:
        entry = self.slots[slot] if 0 <= slot < len(self.slots) else None
        return None if entry is None or slot == self.missing else entry.name

    def entry(self, slot: int) -> _Entry:
        """A slot's entry; a slot that holds nothing (any more) reads the missing image."""
        found = self.slots[slot] if 0 <= slot < len(self.slots) else None
        return found if found is not None else self.slots[self.missing]

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(table, bytes, floats) as the GPU reads them: the table (1, slots, 4) of (first row,
        width, height, flags), float32; the texels (rows, WIDTH, 4), uint8 and float32."""
        if self._arrays is None:
            table = np.zeros((1, max(1, len(self.slots)), 4), np.float32)
            for i in range(len(self.slots)):
                e = self.entry(i)
                table[0, i] = (e.row, e.pixels.shape[1], e.pixels.shape[0], e.flags)
            texels = []
            for byte in (True, False):
                held = [e for e in self.slots if e is not None and e.bytes == byte]
                # (each at its own row: a dropped image leaves a gap until room is needed)
                total = max((e.row + e.rows for e in held), default=1)
                rows = np.zeros((total, WIDTH, 4), np.float32)
                for e in held:
                    flat = rows[e.row : e.row + e.rows].reshape(-1, 4)
                    flat[: e.texels] = np.concatenate([v.reshape(-1, 4) for v in e.levels])
                texels.append(rows)
            as_bytes = np.round(texels[0] * 255.0).astype(np.uint8)
            self._arrays = (table, as_bytes, texels[1])
        return self._arrays

    def clear(self) -> None:
        self.__init__(self.limit_bytes)


def mip_levels(pixels: np.ndarray, srgb: bool, byte: bool) -> list[np.ndarray]:
    """The image and its mip levels down to one texel, each half the last (rounded up: an odd
    edge texel counts twice), averaged in linear light (sRGB values decoded, averaged, encoded
    again) and stored as the image is (8-bit values rounded)."""
    levels = [pixels]
    linear = srgb_decode(pixels) if srgb else pixels
    while linear.shape[0] > 1 or linear.shape[1] > 1:
        h, w = linear.shape[:2]
        padded = np.pad(linear, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")
        linear = 0.25 * (
            padded[0::2, 0::2] + padded[1::2, 0::2] + padded[0::2, 1::2] + padded[1::2, 1::2]
        )
        stored = srgb_encode(linear) if srgb else linear
        if byte:
            stored = np.round(np.clip(stored, 0.0, 1.0) * 255.0) / 255.0
        levels.append(stored.astype(np.float32))
    return levels


def srgb_decode(values: np.ndarray) -> np.ndarray:
    """sRGB values -> linear (colour channels; alpha as it is)."""
    out = np.array(values, dtype=np.result_type(values, np.float32))
    c = out[..., :3]
    out[..., :3] = np.where(
        c < 0.04045, np.maximum(c, 0.0) / 12.92, ((np.maximum(c, 0.04045) + 0.055) / 1.055) ** 2.4
    )
    return out


def srgb_encode(values: np.ndarray) -> np.ndarray:
    out = np.array(values, dtype=np.result_type(values, np.float32))
    c = np.maximum(out[..., :3], 0.0)
    out[..., :3] = np.where(c < 0.0031308, c * 12.92, 1.055 * c ** (1.0 / 2.4) - 0.055)
    return out


# Sampling: Cycles' rules, in numpy (the GLSL is nodes/image_texture.py's) ----------------------
def texel(entry: _Entry, x: np.ndarray, y: np.ndarray, extension: str) -> np.ndarray:
    """Texels at integer coordinates (N,), extended past the edges: (N, 4)."""
    height, width = entry.pixels.shape[:2]
    inside = (x >= 0) & (x < width) & (y >= 0) & (y < height)
    if extension == 'REPEAT':
        x, y = np.mod(x, width), np.mod(y, height)
    elif extension == 'MIRROR':
        x, y = np.mod(x, 2 * width), np.mod(y, 2 * height)
        x = np.where(x < width, x, 2 * width - 1 - x)
        y = np.where(y < height, y, 2 * height - 1 - y)
    else:  # EXTEND, and CLIP (its outside texels are then zeroed)
        x, y = np.clip(x, 0, width - 1), np.clip(y, 0, height - 1)
    out = entry.pixels[y, x].astype(np.float64)
    if extension == 'CLIP':
        out[~inside] = 0.0
    return out


def bspline(t: np.ndarray) -> tuple[np.ndarray, ...]:
    """The uniform cubic B-spline's four weights at fraction t (Cycles' Cubic)."""
    s = 1.0 - t
    return (
        s**3 / 6.0,
        (3.0 * t**3 - 6.0 * t**2 + 4.0) / 6.0,
        (3.0 * s**3 - 6.0 * s**2 + 4.0) / 6.0,
        t**3 / 6.0,
    )


def sample(
    entry: _Entry, uv: np.ndarray, interpolation: str, extension: str, unassociate: bool = False
) -> np.ndarray:
    """The image at (N, 2) coordinates, [0, 1] over the image: (N, 4) linear colour and alpha,
    as Cycles' Image Texture gives them; `unassociate`: the colour divided by alpha (the
    node's Alpha output is used)."""
    height, width = entry.pixels.shape[:2]
    u, v = uv[:, 0] * width, uv[:, 1] * height
    if interpolation == 'Closest':
        out = texel(entry, np.floor(u).astype(np.int64), np.floor(v).astype(np.int64), extension)
    elif interpolation == 'Linear':
        x, y = u - 0.5, v - 0.5
        ix, iy = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
        fx, fy = (x - ix)[:, None], (y - iy)[:, None]
        out = (1 - fy) * (
            (1 - fx) * texel(entry, ix, iy, extension) + fx * texel(entry, ix + 1, iy, extension)
        ) + fy * (
            (1 - fx) * texel(entry, ix, iy + 1, extension)
            + fx * texel(entry, ix + 1, iy + 1, extension)
        )
    else:  # Cubic (and Smart, which Cycles renders as Cubic)
        x, y = u - 0.5, v - 0.5
        ix, iy = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
        wx, wy = bspline(x - ix), bspline(y - iy)
        out = np.zeros((len(uv), 4))
        for j in range(4):
            for i in range(4):
                weight = (wx[i] * wy[j])[:, None]
                out += weight * texel(entry, ix + i - 1, iy + j - 1, extension)
    return finish(out, entry.flags, unassociate)


def finish(out: np.ndarray, flags: int, unassociate: bool) -> np.ndarray:
    """Interpolated texels -> what the node gives: unpremultiplied, then sRGB decoded."""
    out = out.copy()
    if unassociate and flags & ASSOCIATED:
        alpha = out[:, 3]
        partial = (alpha != 0.0) & (alpha != 1.0)
        out[partial, :3] /= alpha[partial, None]
    return srgb_decode(out) if flags & SRGB else out


POOL = ImagePool()  # the process's
