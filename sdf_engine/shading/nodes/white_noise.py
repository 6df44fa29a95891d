"""White Noise Texture (1D to 4D): a hash of the point's float bits (and W's), as Blender's:
one number, and a colour whose G and B hash the words again with a word more (1, then 2) or,
in 4D, reordered. lookup3 again (its mix and final), over the IEEE bits."""

import numpy as np

from ..types import COLOR, FLOAT, GENERATED, VECTOR, In, Menu, Out, glsl_library, shader_node
from .noise_texture import HASH, M32, _bits, _final, _rot, hash1, hash2, hash3

HASH4 = glsl_library(
    "hash4",
    """
uint sn_hash4(uint kx, uint ky, uint kz, uint kw) {
    uint a = 0xdeadbeefu + (4u << 2) + 13u;
    uint b = a;
    uint c = a;
    a += kx;
    b += ky;
    c += kz;
    // lookup3's mix
    a -= c; a ^= sn_rot(c, 4); c += b;
    b -= a; b ^= sn_rot(a, 6); a += c;
    c -= b; c ^= sn_rot(b, 8); b += a;
    a -= c; a ^= sn_rot(c, 16); c += b;
    b -= a; b ^= sn_rot(a, 19); a += c;
    c -= b; c ^= sn_rot(b, 4); b += a;
    return sn_final(a + kw, b, c);
}

// Blender's hash_float3_to_float3: the point's bits hashed, then again with a word 1 and 2
vec3 sn_hash_float3(vec3 v) {
    uvec3 k = floatBitsToUint(v);
    return vec3(float(sn_hash3(k.x, k.y, k.z)),
                float(sn_hash4(k.x, k.y, k.z, floatBitsToUint(1.0))),
                float(sn_hash4(k.x, k.y, k.z, floatBitsToUint(2.0)))) / 4294967295.0;
}
""",
    requires=(HASH,),
)


@shader_node(
    id="white_noise",
    blender="ShaderNodeTexWhiteNoise",
    label="White Noise Texture",
    inputs=[In("Vector", VECTOR, implicit=GENERATED), In("W", FLOAT, 0.0)],
    outputs=[Out("Value", FLOAT), Out("Color", COLOR)],
    menus=[Menu("noise_dimensions", ("1D", "2D", "3D", "4D"))],
    libraries=(HASH4,),
    glsl="""
float sn_unit(uint h) {
    return float(h) / 4294967295.0;
}

void sn_white_noise(int dimensions, vec3 v, float w, out float value, out vec3 color) {
    uvec3 k = floatBitsToUint(v);
    uint kw = floatBitsToUint(w);
    uint one = floatBitsToUint(1.0);
    uint two = floatBitsToUint(2.0);
    if (dimensions == 0) {
        color = vec3(sn_unit(sn_hash1(kw)), sn_unit(sn_hash2(kw, one)), sn_unit(sn_hash2(kw, two)));
    } else if (dimensions == 1) {
        color = vec3(sn_unit(sn_hash2(k.x, k.y)), sn_unit(sn_hash3(k.x, k.y, one)),
                     sn_unit(sn_hash3(k.x, k.y, two)));
    } else if (dimensions == 2) {
        color = sn_hash_float3(v);
    } else {
        color = vec3(sn_unit(sn_hash4(k.x, k.y, k.z, kw)), sn_unit(sn_hash4(k.z, k.x, kw, k.y)),
                     sn_unit(sn_hash4(kw, k.z, k.y, k.x)));
    }
    value = color.x;
}""",
)
def white_noise(dimensions, v, w):
    if dimensions == 2:
        color = hash_float3(v)
        return color[:, 0], color
    k = v.astype(np.float32).view(np.uint32).astype(np.uint64)
    kw = w.astype(np.float32).view(np.uint32).astype(np.uint64)
    x, y, z = k[:, 0], k[:, 1], k[:, 2]
    one, two = _bits(1.0)[0], _bits(2.0)[0]
    hashes = {
        0: (hash1(kw), hash2(kw, one), hash2(kw, two)),
        1: (hash2(x, y), hash3(x, y, one), hash3(x, y, two)),
        3: (hash4(x, y, z, kw), hash4(z, x, kw, y), hash4(kw, z, y, x)),
    }[dimensions]
    color = np.stack([np.asarray(h, dtype=np.float64) / 4294967295.0 for h in hashes], axis=-1)
    return color[:, 0], color


def hash4(kx, ky, kz, kw):
    a = (np.uint64((0xDEADBEEF + (4 << 2) + 13) & 0xFFFFFFFF) + kx) & M32
    b = (np.uint64((0xDEADBEEF + (4 << 2) + 13) & 0xFFFFFFFF) + ky) & M32
    c = (np.uint64((0xDEADBEEF + (4 << 2) + 13) & 0xFFFFFFFF) + kz) & M32
    for x, y, z, k in (("a", "c", "b", 4), ("b", "a", "c", 6), ("c", "b", "a", 8),
                       ("a", "c", "b", 16), ("b", "a", "c", 19), ("c", "b", "a", 4)):  # fmt: skip
        words = {"a": a, "b": b, "c": c}
        words[x] = ((words[x] - words[y]) & M32) ^ _rot(words[y], k)
        words[y] = (words[y] + words[z]) & M32
        a, b, c = words["a"], words["b"], words["c"]
    a = (a + kw) & M32
    return _final(a, b, c).astype(np.float64)


def hash_float3(v):
    """sn_hash_float3: (N, 3) points -> (N, 3) in [0, 1]."""
    k = v.astype(np.float32).view(np.uint32).astype(np.uint64)
    words = (k[:, 0], k[:, 1], k[:, 2])
    hashes = [hash3(*words), *(hash4(*words, _bits(w)[0]) for w in (1.0, 2.0))]
    return np.stack([np.asarray(h, dtype=np.float64) / 4294967295.0 for h in hashes], axis=-1)
