// S2_menger written by hand, the way a Shadertoy author would: every value a literal, the
// sponge's loop of fixed length, no parameter block. It replaces what codegen generates
// (sdf_map, sdf_surface) and keeps the tracer stages, so the benchmark's ratio
// generated / handwritten is the cost of code generation alone. The same algorithm as the
// generated program: the sponge's bounding box test, the LOD operator with p for 960 pixels.
// The tracer reads the scene's box (for clipping rays) from slots 0-2, as packed for S2.
#define SDF_SCENE_BOX 0

float hw_sponge(vec3 p) {
    vec3 q = abs(p) - 1.0;
    float d = length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0);
    float cell = 2.0;
    for (int i = 0; i < 10; i++) {
        vec3 r = abs(p - cell * floor(p / cell + 0.5));
        d = max(d, cell / 6.0 - min(max(r.x, r.y), min(max(r.y, r.z), max(r.z, r.x))));
        cell /= 3.0;
    }
    return d;
}

const vec3 HW_EYE = vec3(4.2, -5.4, 3.2);
const float HW_LOD = 7.5e-4;  // one pixel's angle at 960 pixels across, 50 mm

float hw_lod_sponge(vec3 p) {
    return (hw_sponge(p - vec3(0.0, 0.0, 1.0)) - HW_LOD * length(p - HW_EYE)) / (1.0 + HW_LOD);
}

float sdf_map(vec3 p) {
    // the sponge's box (grown by the LOD operator, rate (1 - p) / (1 + p)), as packed
    vec3 q = max(vec3(-1.00664, -1.00664, -0.00664) - p, p - vec3(1.00664, 1.00664, 2.00664));
    float bound = 0.9985 * (length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0));
    float sponge = bound > sdf_slack ? bound : hw_lod_sponge(p);
    return min(p.z, sponge);
}

SdfSurface sdf_surface(vec3 p) {
    if (hw_lod_sponge(p) < p.z) {
        return SdfSurface(SdfMaterial(vec3(0.9, 0.72, 0.5), 0.0, 0.6, 0.5, 0.0, 0.0, 1.5, vec3(0.0)), 2);
    }
    return SdfSurface(SdfMaterial(vec3(0.5, 0.5, 0.52), 0.0, 0.4, 0.5, 0.3, 0.0, 1.5, vec3(0.0)), 1);
}
