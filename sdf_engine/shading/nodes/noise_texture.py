"""Noise Texture (3D): Blender's gradient noise, summed over octaves as each of its five types
sums them, with Distortion and the colour's two more noises, giving Blender's values.

The definitions, from their published sources: Perlin's improved noise (SIGGRAPH 2002: the
quintic fade, a gradient chosen from twelve edge directions by four bits of a hash), hashed
by Bob Jenkins' lookup3 (its `final` mix of three words) over the lattice point's integer
coordinates; scaled into about [-1, 1] by Blender's factor for 3D (0.982) and repeated every
100000 units (float precision). The octave sums are Musgrave's (Texturing and Modeling, ch.
16): fBM (normalised to [0, 1] when asked), multifractal, hybrid and ridged multifractal and
heterogeneous terrain, the fractional part of Detail blending in one more octave. Distortion
and the colour's G and B shift the point by constant offsets in [100, 200] hashed from small
seeds, as Blender's do."""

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
NOISE = glsl_library(
    "noise",
    """
// a seed's offset in [100, 200] per axis
vec3 sn_offset(float seed) {
    uint s = floatBitsToUint(seed);
    return vec3(100.0) + 100.0 * vec3(float(sn_hash2(s, floatBitsToUint(0.0))),
                                      float(sn_hash2(s, floatBitsToUint(1.0))),
                                      float(sn_hash2(s, floatBitsToUint(2.0)))) / 4294967295.0;
}

float sn_grad(uint hash, float x, float y, float z) {
    uint h = hash & 15u;
    float u = h < 8u ? x : y;
    float v = h < 4u ? y : ((h == 12u || h == 14u) ? x : z);
    return ((h & 1u) != 0u ? -u : u) + ((h & 2u) != 0u ? -v : v);
}

float sn_fade(float t) {
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

// signed noise, about [-1, 1]
float sn_snoise(vec3 p) {
    p = p - 100000.0 * vec3(ivec3(p / 100000.0));  // C's fmod: repeats, keeps precision
    vec3 cell = floor(p);
    vec3 f = p - cell;
    uvec3 i = uvec3(ivec3(cell));
    uvec3 j = i + uvec3(1u);
    vec3 g = f - vec3(1.0);
    float n000 = sn_grad(sn_hash3(i.x, i.y, i.z), f.x, f.y, f.z);
    float n100 = sn_grad(sn_hash3(j.x, i.y, i.z), g.x, f.y, f.z);
    float n010 = sn_grad(sn_hash3(i.x, j.y, i.z), f.x, g.y, f.z);
    float n110 = sn_grad(sn_hash3(j.x, j.y, i.z), g.x, g.y, f.z);
    float n001 = sn_grad(sn_hash3(i.x, i.y, j.z), f.x, f.y, g.z);
    float n101 = sn_grad(sn_hash3(j.x, i.y, j.z), g.x, f.y, g.z);
    float n011 = sn_grad(sn_hash3(i.x, j.y, j.z), f.x, g.y, g.z);
    float n111 = sn_grad(sn_hash3(j.x, j.y, j.z), g.x, g.y, g.z);
    float u = sn_fade(f.x);
    float v = sn_fade(f.y);
    float w = sn_fade(f.z);
    float r = mix(mix(mix(n000, n100, u), mix(n010, n110, u), v),
                  mix(mix(n001, n101, u), mix(n011, n111, u), v), w);
    return 0.982 * r;
}
""",
    requires=(HASH,),
)
FRACTAL = glsl_library(
    "fractal",
    """
float sn_fractal(int kind, int normalize, vec3 p, float detail, float roughness,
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
}""",
    requires=(NOISE,),
)
GLSL = """
void sn_noise_texture(int dimensions, int kind, int normalize, vec3 v, float scale, float detail,
                      float roughness, float lacunarity, float offset, float gain,
                      float distortion, out float fac, out vec3 color) {
    detail = clamp(detail, 0.0, 15.0);
    roughness = max(roughness, 0.0);
    vec3 p = v * scale;
    if (distortion != 0.0) {
        p += distortion * vec3(sn_snoise(p + sn_offset(0.0)), sn_snoise(p + sn_offset(1.0)),
                               sn_snoise(p + sn_offset(2.0)));
    }
    fac = sn_fractal(kind, normalize, p, detail, roughness, lacunarity, offset, gain);
    color = vec3(fac,
                 sn_fractal(kind, normalize, p + sn_offset(3.0), detail, roughness, lacunarity,
                            offset, gain),
                 sn_fractal(kind, normalize, p + sn_offset(4.0), detail, roughness, lacunarity,
                            offset, gain));
}"""


@shader_node(
    id="noise_texture",
    blender="ShaderNodeTexNoise",
    label="Noise Texture",
    inputs=[
        In("Vector", VECTOR, implicit=GENERATED),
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
        Menu("noise_dimensions", DIMENSIONS, ("3D",)),
        Menu("noise_type", TYPES),
        Menu("normalize"),
    ],
    glsl=GLSL,
    libraries=(FRACTAL,),
)
def noise_texture(
    dimensions, kind, normalize, v, scale, detail, roughness, lacunarity, offset, gain, distortion
):
    detail = np.clip(detail, 0.0, 15.0)
    roughness = np.maximum(roughness, 0.0)
    p = v * scale[:, None]
    moved = distortion != 0.0
    shift = np.stack([snoise(p + offset_of(seed)) for seed in (0.0, 1.0, 2.0)], axis=-1)
    p = np.where(moved[:, None], p + distortion[:, None] * shift, p)
    args = (detail, roughness, lacunarity, offset, gain)
    fac = fractal(kind, normalize, p, *args)
    more = [fractal(kind, normalize, p + offset_of(seed), *args) for seed in (3.0, 4.0)]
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


def _bits(x: float) -> np.ndarray:
    return np.array([x], dtype=np.float32).view(np.uint32).astype(np.uint64)


def offset_of(seed: float) -> np.ndarray:
    """sn_offset: the seed's offset in [100, 200] per axis."""
    found = _OFFSETS.get(seed)
    if found is None:
        s = _bits(seed)
        h = [hash2(s, _bits(float(axis)))[0] for axis in range(3)]
        found = _OFFSETS[seed] = 100.0 + 100.0 * np.array(h, dtype=np.float64) / 4294967295.0
    return found


_OFFSETS: dict[float, np.ndarray] = {}


def _grad(h, x, y, z):
    h = h & np.uint64(15)
    u = np.where(h < 8, x, y)
    v = np.where(h < 4, y, np.where((h == 12) | (h == 14), x, z))
    return np.where(h & np.uint64(1), -u, u) + np.where(h & np.uint64(2), -v, v)


def _fade(t):
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


def snoise(p):
    p = p - 100000.0 * np.trunc(p / 100000.0)
    cell = np.floor(p)
    f = p - cell
    i = cell.astype(np.int64).astype(np.uint64) & M32
    j = (i + np.uint64(1)) & M32
    g = f - 1.0
    corners = {}
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                h = hash3(*((j if d else i)[:, axis] for axis, d in enumerate((dx, dy, dz))))
                x, y, z = ((g if d else f)[:, axis] for axis, d in enumerate((dx, dy, dz)))
                corners[dx, dy, dz] = _grad(h, x, y, z)
    u, v, w = (_fade(f[:, axis]) for axis in range(3))

    def lerp(a, b, t):
        return a + (b - a) * t

    def along_x(dy, dz):
        return lerp(corners[0, dy, dz], corners[1, dy, dz], u)

    near = lerp(along_x(0, 0), along_x(1, 0), v)
    far = lerp(along_x(0, 1), along_x(1, 1), v)
    return 0.982 * lerp(near, far, w)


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
