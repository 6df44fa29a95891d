"""White Noise Texture (1D to 4D): a hash of the point's float bits (and W's), as Blender's:
one number, and a colour whose G and B hash the words again with a word more (1, then 2) or,
in 4D, reordered. lookup3 again (its mix and final), over the IEEE bits."""

import numpy as np

from ..types import COLOR, FLOAT, GENERATED, VECTOR, In, Menu, Out, glsl_library, shader_node
from .noise_texture import HASH4, _bits, hash1, hash2, hash3, hash4

FLOAT3 = glsl_library(
    "hash_float3",
    """
// Blender's hash_float3_to_float3: the point's bits hashed, then again with a word 1 and 2
vec3 sn_hash_float3(vec3 v) {
    uvec3 k = floatBitsToUint(v);
    return vec3(float(sn_hash3(k.x, k.y, k.z)),
                float(sn_hash4(k.x, k.y, k.z, floatBitsToUint(1.0))),
                float(sn_hash4(k.x, k.y, k.z, floatBitsToUint(2.0)))) / 4294967295.0;
}
""",
    requires=(HASH4,),
)


@shader_node(
    id="white_noise",
    blender="ShaderNodeTexWhiteNoise",
    label="White Noise Texture",
    inputs=[In("Vector", VECTOR, implicit=GENERATED), In("W", FLOAT, 0.0)],
    outputs=[Out("Value", FLOAT), Out("Color", COLOR)],
    menus=[Menu("noise_dimensions", ("1D", "2D", "3D", "4D"))],
    libraries=(FLOAT3,),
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


def hash_float3(v):
    """sn_hash_float3: (N, 3) points -> (N, 3) in [0, 1]."""
    k = v.astype(np.float32).view(np.uint32).astype(np.uint64)
    words = (k[:, 0], k[:, 1], k[:, 2])
    hashes = [hash3(*words), *(hash4(*words, _bits(w)[0]) for w in (1.0, 2.0))]
    return np.stack([np.asarray(h, dtype=np.float64) / 4294967295.0 for h in hashes], axis=-1)
