"""Noise Texture (1D to 4D): Blender's gradient noise, summed over octaves as each of its five
types sums them, with Distortion and the colour's two more noises, giving Blender's values.

The definitions, from their published sources: Perlin's improved noise (SIGGRAPH 2002: the
quintic fade, a gradient chosen by bits of a hash: eight slopes in 1D, eight directions in 2D,
twelve edge directions in 3D, thirty-two in 4D), hashed by Bob Jenkins' lookup3 (hashword:
its `mix` of three words, then `final`) over the lattice point's integer coordinates; scaled
into about [-1, 1] by Blender's factor for each dimension (0.25, 0.6616, 0.982, 0.8344) and
repeated every 100000 units (float precision). 1D reads W, 2D the vector's XY, 4D the vector
and W. The octave sums are Musgrave's (Texturing and Modeling, ch. 16): fBM (normalised to
[0, 1] when asked), multifractal, hybrid and ridged multifractal and heterogeneous terrain, the
fractional part of Detail blending in one more octave. Distortion and the colour's G and B
shift the point by constant offsets in [100, 200] hashed from small seeds (one a dimension for
Distortion, the next two for the colour), as Blender's do."""

import numpy as np

from ..types import COLOR, FLOAT, GENERATED, VECTOR, In, Menu, Out, glsl_library, shader_node

DIMENSIONS = ("1D", "2D", "3D", "4D")
TYPES = ("MULTIFRACTAL", "RIDGED_MULTIFRACTAL", "HYBRID_MULTIFRACTAL", "FBM", "HETERO_TERRAIN")
HASH = glsl_library(
    "hash",
    """
uint sn_rot(uint x, int k) {
    return (x << k) | (x >> (32 - k));
}

// lookup3's final mix of three 32-bit words; -> c
uint sn_final(uint a, uint b, uint c) {
    c ^= b; c -= sn_rot(b, 14);
    a ^= c; a -= sn_rot(c, 11);
    b ^= a; b -= sn_rot(a, 25);
    c ^= b; c -= sn_rot(b, 16);
    a ^= c; a -= sn_rot(c, 4);
    b ^= a; b -= sn_rot(a, 14);
    c ^= b; c -= sn_rot(b, 24);
    return c;
}

uint sn_hash3(uint kx, uint ky, uint kz) {
    uint a = 0xdeadbeefu + (3u << 2) + 13u;
    return sn_final(a + kx, a + ky, a + kz);
}

uint sn_hash1(uint kx) {
    uint a = 0xdeadbeefu + (1u << 2) + 13u;
    return sn_final(a + kx, a, a);
}

uint sn_hash2(uint kx, uint ky) {
    uint a = 0xdeadbeefu + (2u << 2) + 13u;
    return sn_final(a + kx, a + ky, a);
}

""",
)
HASH4 = glsl_library(
    "hash4",
    """
// four words, as lookup3's hashword takes them: a mix of the first three, the fourth into
// the final mix
uint sn_hash4(uint kx, uint ky, uint kz, uint kw) {
    uint a = 0xdeadbeefu + (4u << 2) + 13u + kx;
    uint b = 0xdeadbeefu + (4u << 2) + 13u + ky;
    uint c = 0xdeadbeefu + (4u << 2) + 13u + kz;
    a -= c; a ^= sn_rot(c, 4); c += b;
    b -= a; b ^= sn_rot(a, 6); a += c;
    c -= b; c ^= sn_rot(b, 8); b += a;
    a -= c; a ^= sn_rot(c, 16); c += b;
    b -= a; b ^= sn_rot(a, 19); a += c;
    c -= b; c ^= sn_rot(b, 4); b += a;
    return sn_final(a + kw, b, c);
}""",
    requires=(HASH,),
)
# Per dimension: the point's GLSL type, the gradient and lattice code, the scale.
TYPE = {1: "float", 2: "vec2", 3: "vec3", 4: "vec4"}
SCALE = {1: 0.25, 2: 0.6616, 3: 0.982, 4: 0.8344}
COMMON = glsl_library(
    "noise_common",
    """
float sn_fade(float t) {
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}
float sn_hashed(uint h) {
    return float(h) / 4294967295.0;
}""",
    requires=(HASH4,),
)
_GRAD = {
    1: """
float sn_grad1(uint hash, float x) {
    uint h = hash & 15u;
    float g = float(1u + (h & 7u));
    return ((h & 8u) != 0u ? -g : g) * x;
}""",
    2: """
float sn_grad2(uint hash, float x, float y) {
    uint h = hash & 7u;
    float u = h < 4u ? x : y;
    float v = 2.0 * (h < 4u ? y : x);
    return ((h & 1u) != 0u ? -u : u) + ((h & 2u) != 0u ? -v : v);
}""",
    3: """
float sn_grad(uint hash, float x, float y, float z) {
    uint h = hash & 15u;
    float u = h < 8u ? x : y;
    float v = h < 4u ? y : ((h == 12u || h == 14u) ? x : z);
    return ((h & 1u) != 0u ? -u : u) + ((h & 2u) != 0u ? -v : v);
}""",
    4: """
float sn_grad4(uint hash, float x, float y, float z, float w) {
    uint h = hash & 31u;
    float u = h < 24u ? x : y;
    float v = h < 16u ? y : z;
    float s = h < 8u ? z : w;
    return ((h & 1u) != 0u ? -u : u) + ((h & 2u) != 0u ? -v : v) + ((h & 4u) != 0u ? -s : s);
}""",
}


def _corner(d: int, bits: int) -> str:
    """The gradient of one lattice corner (bit k: +1 along axis k)."""
    axes = "xyzw"[:d]
    keys = ", ".join(f"{'j' if bits >> k & 1 else 'i'}.{a}" for k, a in enumerate(axes))
    keys = keys if d > 1 else ("j" if bits else "i")
    dist = ", ".join(f"{'g' if bits >> k & 1 else 'f'}.{a}" for k, a in enumerate(axes))
    dist = dist if d > 1 else ("g" if bits else "f")
    grad = {1: "sn_grad1", 2: "sn_grad2", 3: "sn_grad", 4: "sn_grad4"}[d]
    hashed = {1: "sn_hash1", 2: "sn_hash2", 3: "sn_hash3", 4: "sn_hash4"}[d]
    return f"{grad}({hashed}({keys}), {dist})"


def _snoise(d: int) -> str:
    t = TYPE[d]
    uint_t = "uint" if d == 1 else f"uvec{d}"
    int_t = "int" if d == 1 else f"ivec{d}"
    lines = [
        f"float sn_snoise({t} p) {{",
        f"    p = p - 100000.0 * {t}({int_t}(p / 100000.0));  // C's fmod: keeps precision",
        f"    {t} cell = floor(p);",
        f"    {t} f = p - cell;",
        f"    {uint_t} i = {uint_t}({int_t}(cell));",
        f"    {uint_t} j = i + {uint_t}(1u);",
        f"    {t} g = f - {t}(1.0);",
    ]
    values = [f"n{b}" for b in range(1 << d)]
    lines += [f"    float n{b} = {_corner(d, b)};" for b in range(1 << d)]
    axes = "xyzw"[:d] if d > 1 else [""]
    for k in range(d):  # mix along x, then y, then z, then w
        a = f"f.{axes[k]}" if d > 1 else "f"
        lines.append(f"    float u{k} = sn_fade({a});")
        values = [f"mix({a}, {b}, u{k})" for a, b in zip(values[0::2], values[1::2], strict=True)]
    lines += [f"    return {SCALE[d]} * {values[0]};", "}"]
    return "\n".join(lines)


def _offset(d: int) -> str:
    """A seed's offset in [100, 200] per axis (1D: one hash of the seed)."""
    t = TYPE[d]
    if d == 1:
        body = "100.0 + 100.0 * sn_hashed(sn_hash1(floatBitsToUint(seed)))"
    else:
        parts = ", ".join(f"sn_hashed(sn_hash2(s, floatBitsToUint({float(k)})))" for k in range(d))
        body = f"{t}(100.0) + 100.0 * {t}({parts})"
    return f"""
{t} sn_offset{d}(float seed) {{
    uint s = floatBitsToUint(seed);
    return {body};
}}"""


NOISES = {
    d: glsl_library(
        "noise" if d == 3 else f"noise{d}",
        "\n".join((_GRAD[d], _snoise(d), _offset(d))),
        requires=(COMMON,),
    )
    for d in (1, 2, 3, 4)
}
NOISE = NOISES[3]
FRACTAL_SOURCE = """
float sn_fractal(int kind, int normalize, T p, float detail, float roughness,
                 float lacunarity, float offset, float gain) {
    int octaves = int(detail);
    float rmd = detail - floor(detail);
    if (kind == 3) {  // fBM
        float scale = 1.0;
        float amp = 1.0;
        float maxamp = 0.0;
        float sum = 0.0;
        for (int i = 0; i <= octaves; i++) {
            sum += sn_snoise(scale * p) * amp;
            maxamp += amp;
            amp *= roughness;
            scale *= lacunarity;
        }
        if (rmd != 0.0) {
            float sum2 = sum + sn_snoise(scale * p) * amp;
            return normalize != 0
                ? mix(0.5 * sum / maxamp + 0.5, 0.5 * sum2 / (maxamp + amp) + 0.5, rmd)
                : mix(sum, sum2, rmd);
        }
        return normalize != 0 ? 0.5 * sum / maxamp + 0.5 : sum;
    }
    if (kind == 0) {  // multifractal
        float value = 1.0;
        float pwr = 1.0;
        for (int i = 0; i <= octaves; i++) {
            value *= pwr * sn_snoise(p) + 1.0;
            pwr *= roughness;
            p *= lacunarity;
        }
        return rmd != 0.0 ? value * (rmd * pwr * sn_snoise(p) + 1.0) : value;
    }
    if (kind == 4) {  // heterogeneous terrain
        float pwr = roughness;
        float value = offset + sn_snoise(p);
        p *= lacunarity;
        for (int i = 1; i <= octaves; i++) {
            value += (sn_snoise(p) + offset) * pwr * value;
            pwr *= roughness;
            p *= lacunarity;
        }
        return rmd != 0.0 ? value + rmd * (sn_snoise(p) + offset) * pwr * value : value;
    }
    if (kind == 2) {  // hybrid multifractal
        float pwr = 1.0;
        float value = 0.0;
        float weight = 1.0;
        for (int i = 0; weight > 0.001 && i <= octaves; i++) {
            weight = min(weight, 1.0);
            float signal = (sn_snoise(p) + offset) * pwr;
            pwr *= roughness;
            value += weight * signal;
            weight *= gain * signal;
            p *= lacunarity;
        }
        if (rmd != 0.0 && weight > 0.001) {
            value += rmd * min(weight, 1.0) * (sn_snoise(p) + offset) * pwr;
        }
        return value;
    }
    // ridged multifractal
    float pwr = roughness;
    float signal = offset - abs(sn_snoise(p));
    signal *= signal;
    float value = signal;
    for (int i = 1; i <= octaves; i++) {
        p *= lacunarity;
        float weight = clamp(signal * gain, 0.0, 1.0);
        signal = offset - abs(sn_snoise(p));
        signal *= signal * weight;
        value += signal * pwr;
        pwr *= roughness;
    }
    return value;
}"""
FRACTALS = {
    d: glsl_library(
        "fractal" if d == 3 else f"fractal{d}",
        FRACTAL_SOURCE.replace("T p", f"{TYPE[d]} p"),
        requires=(NOISES[d],),
    )
    for d in (1, 2, 3, 4)
}
FRACTAL = FRACTALS[3]


def _glsl(dimensions: int, kind: int, normalize: int) -> str:
    """The node for one choice of its menus (per_menus): only that dimension's noise."""
    d = dimensions + 1
    t = TYPE[d]
    point = {1: "w * scale", 2: "v.xy * scale", 3: "v * scale", 4: "vec4(v, w) * scale"}[d]
    shift = ", ".join(f"sn_snoise(p + sn_offset{d}({float(k)}))" for k in range(d))
    more = ", ".join(
        f"sn_fractal({kind}, {normalize}, p + sn_offset{d}({float(d + k)}), detail, roughness, "
        "lacunarity, offset, gain)"
        for k in (0, 1)
    )
    return f"""
void sn_noise_texture_{dimensions}_{kind}_{normalize}(vec3 v, float w, float scale, float detail,
        float roughness, float lacunarity, float offset, float gain, float distortion,
        out float fac, out vec3 color) {{
    detail = clamp(detail, 0.0, 15.0);
    roughness = max(roughness, 0.0);
    {t} p = {point};
    if (distortion != 0.0) {{
        p += distortion * {t}({shift});
    }}
    fac = sn_fractal({kind}, {normalize}, p, detail, roughness, lacunarity, offset, gain);
    color = vec3(fac, {more});
}}"""


@shader_node(
    id="noise_texture",
    blender="ShaderNodeTexNoise",
    label="Noise Texture",
    inputs=[
        In("Vector", VECTOR, implicit=GENERATED),
        In("W", FLOAT, 0.0),
        In("Scale", FLOAT, 5.0),
        In("Detail", FLOAT, 2.0),
        In("Roughness", FLOAT, 0.5),
        In("Lacunarity", FLOAT, 2.0),
        In("Offset", FLOAT, 0.0),
        In("Gain", FLOAT, 1.0),
        In("Distortion", FLOAT, 0.0),
    ],
    outputs=[Out("Fac", FLOAT), Out("Color", COLOR)],
    menus=[
        Menu("noise_dimensions", DIMENSIONS),
        Menu("noise_type", TYPES),
        Menu("normalize"),
    ],
    glsl=_glsl,
    per_menus=True,
    libraries=lambda dimensions, kind, normalize: (FRACTALS[dimensions + 1],),
)
def noise_texture(
    dimensions,
    kind,
    normalize,
    v,
    w,
    scale,
    detail,
    roughness,
    lacunarity,
    offset,
    gain,
    distortion,
):
    d = dimensions + 1
    detail = np.clip(detail, 0.0, 15.0)
    roughness = np.maximum(roughness, 0.0)
    point = {1: w[:, None], 2: v[:, :2], 3: v, 4: np.concatenate([v, w[:, None]], axis=-1)}[d]
    p = point * scale[:, None]
    moved = distortion != 0.0
    shift = np.stack([snoise(p + offset_of(float(k), d))[:] for k in range(d)], axis=-1)
    p = np.where(moved[:, None], p + distortion[:, None] * shift, p)
    args = (detail, roughness, lacunarity, offset, gain)
    fac = fractal(kind, normalize, p, *args)
    more = [fractal(kind, normalize, p + offset_of(float(d + k), d), *args) for k in (0, 1)]
    return fac, np.stack([fac, *more], axis=-1)


# numpy twins ----------------------------------------------------------------------------------
M32 = np.uint64(0xFFFFFFFF)


def _rot(x, k):
    return ((x << np.uint64(k)) | (x >> np.uint64(32 - k))) & M32


def _final(a, b, c):
    """lookup3's final mix, in uint64 kept to 32 bits (numpy's uint32 would warn on wrap)."""
    for x, y, k in (("c", "b", 14), ("a", "c", 11), ("b", "a", 25), ("c", "b", 16),
                    ("a", "c", 4), ("b", "a", 14), ("c", "b", 24)):  # fmt: skip
        words = {"a": a, "b": b, "c": c}
        words[x] = ((words[x] ^ words[y]) - _rot(words[y], k)) & M32
        a, b, c = words["a"], words["b"], words["c"]
    return c


def hash3(kx, ky, kz):
    a = np.uint64((0xDEADBEEF + (3 << 2) + 13) & 0xFFFFFFFF)
    return _final((a + kx) & M32, (a + ky) & M32, (a + kz) & M32)


def hash1(kx):
    a = np.uint64((0xDEADBEEF + (1 << 2) + 13) & 0xFFFFFFFF)
    return _final((a + kx) & M32, np.full_like(kx, a), np.full_like(kx, a))


def hash2(kx, ky):
    a = np.uint64((0xDEADBEEF + (2 << 2) + 13) & 0xFFFFFFFF)
    return _final((a + kx) & M32, (a + ky) & M32, np.full_like(kx, a))


def _mix(a, b, c):
    """lookup3's mix of three words (the first round of a four-word hash)."""
    words = [a, b, c]
    for step, k in enumerate((4, 6, 8, 16, 19, 4)):  # x -= y; x ^= rot(y, k); y += z
        x, y, z = ((0, 2, 1), (1, 0, 2), (2, 1, 0))[step % 3]
        words[x] = ((words[x] - words[y]) & M32) ^ _rot(words[y], k)
        words[y] = (words[y] + words[z]) & M32
    return tuple(words)


def hash4(kx, ky, kz, kw):
    seed = np.uint64((0xDEADBEEF + (4 << 2) + 13) & 0xFFFFFFFF)
    a, b, c = _mix((seed + kx) & M32, (seed + ky) & M32, (seed + kz) & M32)
    return _final((a + kw) & M32, b, c)


def _bits(x: float) -> np.ndarray:
    return np.array([x], dtype=np.float32).view(np.uint32).astype(np.uint64)


def offset_of(seed: float, dimensions: int = 3) -> np.ndarray:
    """sn_offset<d>: the seed's offset in [100, 200] per axis."""
    found = _OFFSETS.get((seed, dimensions))
    if found is None:
        s = _bits(seed)
        if dimensions == 1:
            h = [hash1(s)[0]]
        else:
            h = [hash2(s, _bits(float(axis)))[0] for axis in range(dimensions)]
        found = 100.0 + 100.0 * np.array(h, dtype=np.float64) / 4294967295.0
        _OFFSETS[seed, dimensions] = found
    return found


_OFFSETS: dict[tuple[float, int], np.ndarray] = {}


def _grad(h, x, y, z):
    h = h & np.uint64(15)
    u = np.where(h < 8, x, y)
    v = np.where(h < 4, y, np.where((h == 12) | (h == 14), x, z))
    return np.where(h & np.uint64(1), -u, u) + np.where(h & np.uint64(2), -v, v)


def _grad1(h, x):
    h = h & np.uint64(15)
    g = (1 + (h & np.uint64(7))).astype(np.float64)
    return np.where(h & np.uint64(8), -g, g) * x


def _grad2(h, x, y):
    h = h & np.uint64(7)
    u = np.where(h < 4, x, y)
    v = 2.0 * np.where(h < 4, y, x)
    return np.where(h & np.uint64(1), -u, u) + np.where(h & np.uint64(2), -v, v)


def _grad4(h, x, y, z, w):
    h = h & np.uint64(31)
    u, v, s = np.where(h < 24, x, y), np.where(h < 16, y, z), np.where(h < 8, z, w)
    return (
        np.where(h & np.uint64(1), -u, u)
        + np.where(h & np.uint64(2), -v, v)
        + np.where(h & np.uint64(4), -s, s)
    )


_HASHES = {1: lambda k: hash1(*k), 2: lambda k: hash2(*k), 3: lambda k: hash3(*k),
           4: lambda k: hash4(*k)}  # fmt: skip
_GRADS = {1: _grad1, 2: _grad2, 3: _grad, 4: _grad4}
_SCALES = {1: 0.25, 2: 0.6616, 3: 0.982, 4: 0.8344}


def _fade(t):
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


def snoise(p):
    """sn_snoise for (N, d) points, d = 1 to 4."""
    d = p.shape[1]
    p = p - 100000.0 * np.trunc(p / 100000.0)
    cell = np.floor(p)
    f = p - cell
    i = cell.astype(np.int64).astype(np.uint64) & M32
    j = (i + np.uint64(1)) & M32
    g = f - 1.0
    values = []
    for bits in range(1 << d):  # corner b: +1 along axis k where bit k is set
        up = [bits >> k & 1 for k in range(d)]
        h = _HASHES[d]([(j if u else i)[:, k] for k, u in enumerate(up)])
        values.append(_GRADS[d](h, *((g if u else f)[:, k] for k, u in enumerate(up))))
    for k in range(d):  # mixed along x, then y, z, w
        t = _fade(f[:, k])
        values = [a + (b - a) * t for a, b in zip(values[0::2], values[1::2], strict=True)]
    return _SCALES[d] * values[0]


def fractal(kind, normalize, p, detail, roughness, lacunarity, offset, gain):
    """sn_fractal at every point at once; each point's octaves are its own (the values may vary
    by point), so each step applies where that point's loop still runs."""
    octaves = detail.astype(np.int64)
    rmd = detail - np.floor(detail)
    top = int(octaves.max(initial=0))
    kind = TYPES[kind]

    def on_rows(mask, a, b):
        return np.where(mask[:, None], a, b) if a.ndim == 2 else np.where(mask, a, b)

    if kind == "FBM":
        scale, amp = np.ones(len(p)), np.ones(len(p))
        maxamp, total = np.zeros(len(p)), np.zeros(len(p))
        for i in range(top + 1):
            on = i <= octaves
            total = np.where(on, total + snoise(scale[:, None] * p) * amp, total)
            maxamp = np.where(on, maxamp + amp, maxamp)
            amp = np.where(on, amp * roughness, amp)
            scale = np.where(on, scale * lacunarity, scale)
        more = total + snoise(scale[:, None] * p) * amp
        if normalize:
            base = 0.5 * total / maxamp + 0.5
            blended = base + (0.5 * more / (maxamp + amp) + 0.5 - base) * rmd
        else:
            base, blended = total, total + (more - total) * rmd
        return np.where(rmd != 0.0, blended, base)
    if kind == "MULTIFRACTAL":
        value, pwr = np.ones(len(p)), np.ones(len(p))
        for i in range(top + 1):
            on = i <= octaves
            value = np.where(on, value * (pwr * snoise(p) + 1.0), value)
            pwr = np.where(on, pwr * roughness, pwr)
            p = on_rows(on, p * lacunarity[:, None], p)
        return np.where(rmd != 0.0, value * (rmd * pwr * snoise(p) + 1.0), value)
    if kind == "HETERO_TERRAIN":
        pwr, value = roughness.copy(), offset + snoise(p)
        p = p * lacunarity[:, None]
        for i in range(1, top + 1):
            on = i <= octaves
            value = np.where(on, value + (snoise(p) + offset) * pwr * value, value)
            pwr = np.where(on, pwr * roughness, pwr)
            p = on_rows(on, p * lacunarity[:, None], p)
        return np.where(rmd != 0.0, value + rmd * (snoise(p) + offset) * pwr * value, value)
    if kind == "HYBRID_MULTIFRACTAL":
        pwr, value, weight = np.ones(len(p)), np.zeros(len(p)), np.ones(len(p))
        running = np.ones(len(p), dtype=bool)
        for i in range(top + 1):
            running &= (weight > 0.001) & (i <= octaves)
            weight = np.where(running, np.minimum(weight, 1.0), weight)
            signal = (snoise(p) + offset) * pwr
            pwr = np.where(running, pwr * roughness, pwr)
            value = np.where(running, value + weight * signal, value)
            weight = np.where(running, weight * gain * signal, weight)
            p = on_rows(running, p * lacunarity[:, None], p)
        last = (rmd != 0.0) & (weight > 0.001)
        more = rmd * np.minimum(weight, 1.0) * (snoise(p) + offset) * pwr
        return np.where(last, value + more, value)
    pwr = roughness.copy()
    signal = (offset - np.abs(snoise(p))) ** 2
    value = signal.copy()
    for i in range(1, top + 1):
        on = i <= octaves
        q = p * lacunarity[:, None]
        weight = np.clip(signal * gain, 0.0, 1.0)
        ridge = (offset - np.abs(snoise(q))) ** 2 * weight
        value = np.where(on, value + ridge * pwr, value)
        signal = np.where(on, ridge, signal)
        pwr = np.where(on, pwr * roughness, pwr)
        p = on_rows(on, q, p)
    return value
