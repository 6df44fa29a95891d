"""Adaptive anti-aliasing, shared by final renders, the viewport and the standalone runner. A
first pass traces every pixel once, at its centre; a mask marks the pixels whose 3x3
neighbourhood differs (a colour beyond the threshold, another surface, a miss); a second pass
traces the frame's samples only there (glsl/main.glsl discards the rest), and the unmarked
pixels keep their centre sample.

Why it holds up: shading is deterministic per ray (soft shadows and AO are estimates from the
field, not random), so a pixel whose neighbours all look alike has nothing for more samples to
find. Measured on the demo at 640x360 against 16 samples everywhere: 4 samples everywhere
42.92 dB, 4 adaptive samples 42.85 dB with 25% of the pixels marked, one sample 36.9 dB."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .frame import Frame

# The output components the samples average (glsl/main.glsl): colour, AO, shadow, emission.
# Read back per pass: the first pass's outputs and these of the second.
# The rest (normal, depth, steps, material index, hit, position) come from the centre ray.
SAMPLED = {"color": (0, 1, 2, 3), "normal": (3,), "position": (3,), "emission": (0, 1, 2)}

# 1 where a pixel needs the rest of its samples. Colours are compared after sqrt(c / (1 + c)):
# the fraction bounds bright values (a hot highlight would otherwise mark everything around
# it), the square root weighs dark differences up as a display's curve does (a dark edge in a
# shadow shows). Neighbours beyond the texture are not compared: tiles are traced with an
# apron (apron()). Thin features do not slip between pixel centres while the
# tracer hits at the pixel footprint: a wire a quarter of a pixel wide shows in the centre
# sample too (measured: its brightness within 2% of 4 samples everywhere, and adaptive
# sampling's equal to theirs).
MASK_FRAGMENT = """
vec4 sdf_toned(vec4 c) {
    return vec4(sqrt(max(c.rgb, 0.0) / (1.0 + max(c.rgb, 0.0))), c.a);
}

// Marks whole 2 x 2 quads (a quad where any of its pixels is an edge): the quad's pixels then
// take the second pass's samples in step, so their screen derivatives (an Image Texture's
// footprint) hold there.
void main() {
    ivec2 size = textureSize(color_tex, 0);
    ivec2 quad = (ivec2(gl_FragCoord.xy) >> 1) << 1;
    bool edge = false;
    for (int k = 0; k < 4; k++) {
        ivec2 p = min(quad + ivec2(k & 1, k >> 1), size - 1);
        vec4 c = sdf_toned(texelFetch(color_tex, p, 0));
        vec4 a = texelFetch(aux_tex, p, 0);  // depth, steps, material index, hit
        for (int dy = -1; dy <= 1; dy++) {
            for (int dx = -1; dx <= 1; dx++) {
                ivec2 q = p + ivec2(dx, dy);
                if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) {
                    continue;
                }
                vec4 b = texelFetch(aux_tex, q, 0);
                vec4 d = abs(sdf_toned(texelFetch(color_tex, q, 0)) - c);
                edge = edge || max(max(d.x, d.y), max(d.z, d.w)) > threshold || b.zw != a.zw;
            }
        }
    }
    out_mask = vec4(edge ? 1.0 : 0.0);
}
"""


def passes(frame: Frame) -> tuple[Frame, Frame] | None:
    """The two passes of an adaptive frame: one sample at every pixel centre, then all of the
    frame's samples where the mask marks; None where it is not adaptive (one sample, a zero
    threshold, or the field probe, which draws no picture)."""
    s = frame.settings
    if s.samples <= 1 or s.adaptive_threshold <= 0.0 or s.probe_slices != 0:
        return None
    first = replace(frame, settings=replace(s, samples=1), sample_index=0, masked=False)
    return first, replace(frame, masked=True)


# Path tracing's adaptive sampling: a pixel stops taking samples once its noise is below the
# Noise Threshold, checked at these sample counts and each double of the last.
FIRST_CHECK = 16


def checkpoints(samples: int):
    """The sample counts at which a progressive render checks which pixels are done."""
    k = FIRST_CHECK
    while k < samples:
        yield k
        k *= 2


def still_noisy(
    total: np.ndarray, count: np.ndarray, then: np.ndarray, count_then: np.ndarray, threshold
) -> np.ndarray:
    """(h, w) bool: the pixels that need more samples. `total`, `then`: (h, w, >= 3) colour
    sums now and at the last check, over `count`, `count_then` samples. The samples since the
    last check are an estimate independent of those before; where the two agree within the
    threshold, relative to the square root of the brightness (noise grows like that), the
    pixel is done. A pixel next to one that is not stays on (no seams between them)."""
    early = then[..., :3] / np.maximum(count_then, 1)[..., None]
    late = (total[..., :3] - then[..., :3]) / np.maximum(count - count_then, 1)[..., None]
    mean = total[..., :3] / np.maximum(count, 1)[..., None]
    error = np.abs(early - late).sum(axis=-1) * 0.5 / (1e-4 + np.sqrt(np.maximum(mean, 0).sum(-1)))
    noisy = error > threshold
    grown = noisy.copy()
    grown[1:] |= noisy[:-1]
    grown[:-1] |= noisy[1:]
    grown[:, 1:] |= grown[:, :-1].copy()
    grown[:, :-1] |= grown[:, 1:].copy()
    return grown


def apron(x: int, y: int, width: int, height: int, film: tuple[int, int]):
    """A tile grown inside the film so that its mask sees every neighbour of the quads it
    marks (two pixels on each side) and its quads are the film's (its corner on even
    coordinates): a tiled image equals an untiled one; -> (x, y, width, height) of the grown
    tile and the tile's (left, bottom) inside it."""
    x0, y0 = max((x - 1) & ~1, 0), max((y - 1) & ~1, 0)
    x1, y1 = min(x + width + 2, film[0]), min(y + height + 2, film[1])
    return (x0, y0, x1 - x0, y1 - y0), (x - x0, y - y0)


def combine(
    first: dict[str, np.ndarray], rest: dict[str, np.ndarray], mask: np.ndarray
) -> dict[str, np.ndarray]:
    """The frame's outputs: the second pass's sampled components where `mask` (h, w) marks,
    the first pass's everywhere else."""
    marked = mask[..., None] > 0.5
    out = {}
    for name, image in first.items():
        image = image.copy()
        components = list(SAMPLED.get(name, ()))
        if components:
            image[..., components] = np.where(
                marked, rest[name][..., components], image[..., components]
            )
        if name == "emission":  # the counting build's evaluations: both passes' (else 0)
            image[..., 3] += rest[name][..., 3]
        out[name] = image
    return out
