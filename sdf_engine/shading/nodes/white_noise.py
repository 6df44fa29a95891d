"""White Noise Texture (3D): a hash of the point's float bits, as Blender's: one number, and
a colour whose G and B hash the point with a fourth word (1, then 2). lookup3 again (its mix
and final), over the coordinates' IEEE bits."""

import numpy as np

from ..types import COLOR, FLOAT, GENERATED, VECTOR, In, Menu, Out, glsl_library, shader_node
from .noise_texture import HASH, M32, _bits, _final, _rot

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
""",
    requires=(HASH,),
)


@shader_node(
    id="white_noise",
    blender="ShaderNodeTexWhiteNoise",
    label="White Noise Texture",
    inputs=[In("Vector", VECTOR, implicit=GENERATED)],
    outputs=[Out("Value", FLOAT), Out("Color", COLOR)],
    menus=[Menu("noise_dimensions", ("1D", "2D", "3D", "4D"), ("3D",))],
    libraries=(HASH4,),
    glsl="""
void sn_white_noise(int dimensions, vec3 v, out float value, out vec3 color) {
    uvec3 k = floatBitsToUint(v);
    value = float(sn_hash3(k.x, k.y, k.z)) / 4294967295.0;
    color = vec3(value, float(sn_hash4(k.x, k.y, k.z, floatBitsToUint(1.0))) / 4294967295.0,
                 float(sn_hash4(k.x, k.y, k.z, floatBitsToUint(2.0))) / 4294967295.0);
}""",
)
def white_noise(dimensions, v):
    from .noise_texture import hash3

    k = v.astype(np.float32).view(np.uint32).astype(np.uint64)
    value = hash3(k[:, 0], k[:, 1], k[:, 2]).astype(np.float64) / 4294967295.0
    more = [hash4(k[:, 0], k[:, 1], k[:, 2], _bits(w)[0]) / 4294967295.0 for w in (1.0, 2.0)]
    return value, np.stack([value, *more], axis=-1)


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
