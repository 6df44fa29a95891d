"""Blender images -> the engine's image pool (sdf_engine/shading/images.py): their pixels read
once (again only when the image changed), in the form Cycles samples them. An 8-bit sRGB image
keeps its sRGB values (decoded after interpolation, as Cycles does); a float image is already
scene-linear in Blender; an 8-bit image in another colour space is converted to scene linear
with Blender's own OpenColorIO configuration (through OpenImageIO). An image that cannot be
read renders Blender's magenta, and says why."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import bpy
import numpy as np

from ..sdf_engine.shading.images import POOL

RAW = {"Non-Color", "Raw", "Generic Data", "Linear Rec.709", "Linear", "scene_linear"}
SRGB = {"sRGB", "sRGB 2.1"}
FLOAT_FILES = {'OPEN_EXR', 'OPEN_EXR_MULTILAYER', 'HDR'}  # (others are integers, 16-bit ones too)
# Edits Blender does not reflect in anything the key reads (a painted image): a count per image,
# raised by forget().
_EDITS: dict[str, int] = {}


def forget(name: str) -> None:
    """The image changed in place (painted, reloaded): read it again."""
    _EDITS[name] = _EDITS.get(name, 0) + 1


def begin() -> None:
    """A new reading of the scene: images no material asks for again may give their room."""
    POOL.begin()


def slot_of(image, warn: Callable[[str], None], where: str) -> float:
    """The pool slot of a Blender image (None: no image chosen), as the node's value."""
    if image is None:
        warn(f"{where} has no image: it renders magenta, as in Cycles")
        return float(POOL.missing)
    key = _key(image)
    found = POOL.slot(key)
    if found is not None:
        return float(found)
    try:
        pixels, srgb, byte = _pixels(image)
    except _Unreadable as error:
        warn(f"{where}: image \"{image.name}\" {error}: it renders magenta")
        return float(POOL.missing)
    broken = int(np.count_nonzero(~np.isfinite(pixels)))
    if broken:
        warn(f"{where}: image \"{image.name}\" has {broken} NaN or infinite values: they read 0")
    return float(POOL.add(key, image.name, pixels, srgb, image.alpha_mode, byte))


class _Unreadable(Exception):
    pass


def _key(image) -> tuple:
    settings = image.colorspace_settings.name
    return (
        image.name_full,
        image.filepath,
        image.source,
        settings,
        image.alpha_mode,
        tuple(image.size),
        image.is_dirty,
        getattr(image, "generated_type", None) if image.source == 'GENERATED' else None,
        tuple(getattr(image, "generated_color", ())) if image.source == 'GENERATED' else None,
        _EDITS.get(image.name_full, 0),
    )


def _pixels(image) -> tuple[np.ndarray, bool, bool]:
    """(height, width, 4) float32 rows bottom-up, whether they are sRGB values to decode after
    interpolation, whether they are 8-bit values."""
    if image.source == 'TILED':
        raise _Unreadable("is a UDIM tile set, which bodies cannot use (they have no UV tiles)")
    if image.source in ('MOVIE', 'SEQUENCE', 'VIEWER'):
        raise _Unreadable(f"is a {image.source.lower()}, which is not supported yet")
    width, height = image.size
    count = width * height * 4
    if count == 0 or not image.has_data and len(image.pixels) == 0:
        path = bpy.path.abspath(image.filepath) if image.filepath else ""
        if path and not Path(path).exists():
            raise _Unreadable(f"cannot be loaded: no file {path}")
        raise _Unreadable("cannot be loaded (it has no pixels)")
    flat = np.empty(count, np.float32)
    image.pixels.foreach_get(flat)
    channels = flat.reshape(height, width, 4)
    space = image.colorspace_settings.name
    byte = not image.is_float
    if space in RAW or image.colorspace_settings.is_data:
        return channels, False, byte
    if byte and space in SRGB:
        return channels, True, True
    if space in SRGB and image.file_format not in FLOAT_FILES:
        # A 16-bit file: Blender made its values linear, Cycles samples the file's sRGB
        # values and decodes after interpolation; so the sRGB values again
        channels[..., :3] = _srgb_encode(channels[..., :3])
        return channels, True, False
    # Converted to linear as Cycles loads it: an 8-bit image's into half floats
    linear = _to_scene_linear(channels, space)
    return (linear.astype(np.float16).astype(np.float32) if byte else linear), False, False


def _srgb_encode(c: np.ndarray) -> np.ndarray:
    c = np.maximum(c, 0.0)
    return np.where(c < 0.0031308, c * 12.92, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def _to_scene_linear(channels: np.ndarray, space: str) -> np.ndarray:
    import OpenImageIO as oiio

    config = Path(bpy.utils.resource_path('LOCAL')) / "datafiles" / "colormanagement"
    config = config / "config.ocio"
    buffer = oiio.ImageBuf(np.ascontiguousarray(channels))
    out = oiio.ImageBufAlgo.colorconvert(
        buffer, space, "scene_linear", False, colorconfig=str(config)
    )
    if out.has_error:
        raise _Unreadable(f"cannot be converted from {space} to linear: {out.geterror()}")
    return np.asarray(out.get_pixels(oiio.FLOAT), np.float32).reshape(channels.shape)
