// Value noise, the GLSL twin of noise.py: the same lattice hash bits (uint arithmetic wraps
// like numpy's uint32), cubic interpolation, values in [-1, 1), and fractal sums of octaves.
uint sdf_hash(uvec3 c, uint seed) {
    uint h = (c.x * 73856093u) ^ (c.y * 19349663u) ^ (c.z * 83492791u);
    h = h ^ (seed * 0x9E3779B9u);
    h = h ^ (h >> 16u);
    h = h * 0x7FEB352Du;
    h = h ^ (h >> 15u);
    h = h * 0x846CA68Bu;
    h = h ^ (h >> 16u);
    return h;
}
float sdf_lattice(uvec3 c, uint seed) {
    return float(sdf_hash(c, seed) >> 9u) * (1.0 / 4194304.0) - 1.0;
}
float sdf_noise(vec3 p, uint seed) {
    vec3 i = floor(p);
    vec3 f = p - i;
    vec3 u = f * f * (3.0 - 2.0 * f);
    uvec3 c = uvec3(ivec3(i));
    float v000 = sdf_lattice(c, seed);
    float v100 = sdf_lattice(c + uvec3(1u, 0u, 0u), seed);
    float v010 = sdf_lattice(c + uvec3(0u, 1u, 0u), seed);
    float v110 = sdf_lattice(c + uvec3(1u, 1u, 0u), seed);
    float v001 = sdf_lattice(c + uvec3(0u, 0u, 1u), seed);
    float v101 = sdf_lattice(c + uvec3(1u, 0u, 1u), seed);
    float v011 = sdf_lattice(c + uvec3(0u, 1u, 1u), seed);
    float v111 = sdf_lattice(c + uvec3(1u, 1u, 1u), seed);
    float x00 = mix(v000, v100, u.x);
    float x10 = mix(v010, v110, u.x);
    float x01 = mix(v001, v101, u.x);
    float x11 = mix(v011, v111, u.x);
    return mix(mix(x00, x10, u.y), mix(x01, x11, u.y), u.z);
}
float sdf_fbm(vec3 p, int octaves) {
    float sum = 0.0;
    float weight = 1.0;
    vec3 q = p;
    for (int i = 0; i < 8; i++) {
        if (i >= octaves) break;
        sum += weight * sdf_noise(q, uint(i + 1));
        weight *= 0.5;
        q *= 2.0;
    }
    return sum;
}
