// Sphere tracing (Hart 1996): step by the distance bound, scaled by 1 / Lipschitz so the field
// is a true bound; a hit when the distance falls below a threshold that grows with t (the
// footprint of a pixel grows linearly with distance). Mirrors reference.trace() in Python.
SdfHit sdf_march(vec3 ro, vec3 rd, float t_start, float t_end) {
    int max_steps = int(F.march.x);
    float eps = F.march.z;
    float scale = F.march.w;
    float t = t_start;
    for (int i = 0; i < max_steps; i++) {
        float d = sdf_map(ro + rd * t) * scale;
        if (d < eps * t) {
            return SdfHit(t, i + 1, true);
        }
        t += d;
        if (t > t_end) {
            return SdfHit(t, i + 1, false);
        }
    }
    return SdfHit(t, max_steps, false);
}

// Gradient from four taps at the vertices of a tetrahedron: each tap's direction weighted by
// its value sums to 4h times the gradient, at one evaluation fewer than central differences.
vec3 sdf_normal(vec3 p, float h) {
    vec2 k = vec2(1.0, -1.0);
    return normalize(k.xyy * sdf_map(p + k.xyy * h) + k.yyx * sdf_map(p + k.yyx * h) +
                     k.yxy * sdf_map(p + k.yxy * h) + k.xxx * sdf_map(p + k.xxx * h));
}
