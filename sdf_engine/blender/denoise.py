"""Denoising a final render's Combined pass with OpenImageDenoise, through the denoiser built
into Blender's Cycles (`_cycles.denoise`, what Cycles' Denoise Animation operator runs): it
reads a multilayer EXR with Cycles' pass names (Combined, Denoising Normal, Denoising Albedo
and a motion Vector) and the sample count in the file's metadata, and writes the denoised
Combined. The denoiser's settings are the scene's Cycles ones (OpenImageDenoise, prefilter)."""

from __future__ import annotations

import os
import tempfile

import numpy as np


class DenoiseError(Exception):
    pass


def available() -> bool:
    try:
        import _cycles
    except ImportError:
        return False
    return bool(getattr(_cycles, "with_openimagedenoise", False))


def denoise(
    color: np.ndarray, normal: np.ndarray, albedo: np.ndarray, samples: int, scene, view_layer
) -> np.ndarray:
    """(H, W, 4) Combined, (H, W, 3) normal and albedo -> the denoised (H, W, 4) Combined
    (alpha kept). Raises DenoiseError where Blender has no OpenImageDenoise."""
    import bpy
    import OpenImageIO as oiio

    if not available():
        raise DenoiseError("this Blender has no OpenImageDenoise (it comes with Cycles)")
    import _cycles

    height, width = color.shape[:2]
    layer = "Layer"
    names = (
        [f"{layer}.Combined.{c}" for c in "RGBA"]
        + [f"{layer}.Denoising Normal.{c}" for c in "XYZ"]
        + [f"{layer}.Denoising Albedo.{c}" for c in "RGB"]
        + [f"{layer}.Vector.{c}" for c in "XYZW"]  # no motion: the denoiser requires it
    )
    pixels = np.concatenate(
        [color, normal, np.clip(albedo, 0.0, 1.0), np.zeros((height, width, 4))], axis=-1
    ).astype(np.float32)
    spec = oiio.ImageSpec(width, height, len(names), "float")
    spec.channelnames = names
    spec.attribute(f"cycles.{layer}.samples", str(max(int(samples), 1)))
    with tempfile.TemporaryDirectory(prefix="spheretracer-denoise-") as folder:
        source, target = os.path.join(folder, "noisy.exr"), os.path.join(folder, "clean.exr")
        out = oiio.ImageOutput.create(source)
        if out is None or not out.open(source, spec) or not out.write_image(pixels):
            raise DenoiseError(f"could not write the denoiser's input: {oiio.geterror()}")
        out.close()
        try:
            _cycles.denoise(
                bpy.context.preferences.as_pointer(),
                scene.as_pointer(),
                view_layer.as_pointer(),
                input=[source],
                output=[target],
            )
        except Exception as error:  # _cycles raises a bare Exception with the reason
            raise DenoiseError(str(error)) from None
        image = oiio.ImageBuf(target)
        if image.has_error:
            raise DenoiseError(image.geterror())
        read = image.get_pixels(oiio.FLOAT).reshape(height, width, -1)
        found = list(image.spec().channelnames)
    rgb = [found.index(f"{layer}.Combined.{c}") for c in "RGB"]
    return np.concatenate([read[..., rgb], color[..., 3:4]], axis=-1)
