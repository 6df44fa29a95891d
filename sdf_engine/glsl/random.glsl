// Sample sequences of a pixel: Owen-scrambled Sobol points, a pair of dimensions at a time,
// with the sample index shuffled per pair (Burley 2020, "Practical Hash-based Owen Scrambling").
// Low discrepancy along the samples of a pixel in every pair, no correlation between pairs or
// pixels, and the same numbers on every render: everything comes from hashes of the pixel, the
// sample index and the dimension, nothing from a clock.

uvec3 sdf_sample_key = uvec3(0u);  // pixel x, pixel y, sample index (set per sample in main)
uint sdf_dimension = 0u;            // the next pair of dimensions of this sample

void sdf_begin_sample(vec2 pixel, int index) {
    sdf_sample_key = uvec3(uint(pixel.x), uint(pixel.y), uint(index));
    sdf_dimension = 0u;
}

uint sdf_reverse_bits(uint x) {
    x = ((x >> 1u) & 0x55555555u) | ((x & 0x55555555u) << 1u);
    x = ((x >> 2u) & 0x33333333u) | ((x & 0x33333333u) << 2u);
    x = ((x >> 4u) & 0x0F0F0F0Fu) | ((x & 0x0F0F0F0Fu) << 4u);
    x = ((x >> 8u) & 0x00FF00FFu) | ((x & 0x00FF00FFu) << 8u);
    return (x >> 16u) | (x << 16u);
}

// A random permutation of the bits below each bit that keeps the bits above it (Laine and
// Karras' hash, in Burley's form): on reversed bits this is a nested uniform (Owen) scramble.
uint sdf_owen_scramble(uint x, uint seed) {
    x = sdf_reverse_bits(x);
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return sdf_reverse_bits(x);
}

// The first two Sobol dimensions of point i: the van der Corput sequence, and the one whose
// direction numbers are each the last shifted and xored onto itself.
uvec2 sdf_sobol2(uint i) {
    uint second = 0u;
    for (uint bits = i, v = 1u << 31u; bits != 0u; bits >>= 1u, v ^= v >> 1u) {
        if ((bits & 1u) != 0u) {
            second ^= v;
        }
    }
    return uvec2(sdf_reverse_bits(i), second);
}

// The next two numbers in [0, 1) of this sample.
vec2 sdf_random2() {
    uint pair = sdf_dimension++;
    uint seed = sdf_hash(uvec3(sdf_sample_key.xy, pair), 131u);
    uint index = sdf_owen_scramble(sdf_sample_key.z, seed);
    uvec2 point = sdf_sobol2(index);
    point = uvec2(sdf_owen_scramble(point.x, sdf_hash(uvec3(seed, 1u, 0u), 137u)),
                  sdf_owen_scramble(point.y, sdf_hash(uvec3(seed, 2u, 0u), 139u)));
    return vec2(point >> 8u) * (1.0 / 16777216.0);
}
