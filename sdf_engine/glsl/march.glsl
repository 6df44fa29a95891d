// Sphere tracing (Hart 1996): step by the distance bound, scaled by 1 / Lipschitz so the field
// is a true bound; a hit when the distance falls below a threshold that grows with t (the
// footprint of a pixel grows linearly with distance). Mirrors reference.trace() in Python.
//
// Acceleration (Render Properties > Performance, on by default; off is the Hart baseline):
// over-relaxed steps with their safe fallback, rays clipped to the scene's bounding box, far
// subtrees replaced by their boxes (sdf_slack), hits at the pixel cone's footprint, and
// reflected rays with half the step budget; shadow rays stop once out of the box's reach.

// Over-relaxed steps (Keinert et al. 2014, "Enhanced Sphere Tracing") sized from how fast the
// distance falls along the ray: were the surface a plane met at that rate, 2 r / (1 + fall) is
// the longest step whose sphere still overlaps the last one. This share of it leaves room for
// curvature (0.9 and 1.0 of it measured worse on S2 and S4; Keinert's fixed 1.6 on S1-S5).
#define SDF_RELAXATION 0.95

#ifdef SDF_COUNT_EVALS
int sdf_evals = 0;  // the benchmark's counting build: field evaluations in this pixel
#endif

bool sdf_accelerated() {
    return F.lens.w > 0.5;
}

// The integrator is compiled in (codegen.generate): the Direct program carries none of the
// path tracer's code, and compiles as fast as before it.
bool sdf_path_tracing() {
#ifdef SDF_PATH_TRACING
    return true;
#else
    return false;
#endif
}


// -1 while a ray travels inside a body (refraction): it then traces -f, whose surface is the
// same and whose outside is the body's inside.
float sdf_side = 1.0;

// The field at p, where the caller needs it exact to within `slack` (its own units, that is
// after the step scale); the one entry point of the tracer stages, so the counting build sees
// every evaluation.
float sdf_map_within(vec3 p, float slack) {
#ifdef SDF_COUNT_EVALS
    sdf_evals++;
#endif
    sdf_slack = sdf_accelerated() ? slack / F.march.w : 1e30;
    return sdf_side * sdf_map(p) * F.march.w;
}

// Clips [t0, t1] to the scene's bounding box (slab test; an unbounded side is 1e30 wide, which
// never divides to NaN). False when the ray misses the box. `pad` widens the box: a hit is
// declared up to that far outside the surface.
bool sdf_clip(vec3 ro, vec3 rd, float pad, inout float t0, inout float t1) {
    vec4 lo = SDF_P(SDF_SCENE_BOX);
    vec4 hi = SDF_P(SDF_SCENE_BOX + 1);
    vec3 grow = vec3(pad / max(lo.w * F.march.w, 1e-6));  // f < pad / w there: c dist < that
    vec3 inv = 1.0 / mix(vec3(1e-30), rd, greaterThan(abs(rd), vec3(1e-30)));
    vec3 a = (lo.xyz - grow - ro) * inv;
    vec3 b = (hi.xyz + grow - ro) * inv;
    vec3 near = min(a, b);
    vec3 far = max(a, b);
    t0 = max(t0, max(near.x, max(near.y, near.z)));
    t1 = min(t1, min(far.x, min(far.y, far.z)));
    return t0 <= t1;
}

// The hit threshold per unit of distance: the setting, or with acceleration at least half a
// pixel's footprint (finer detail cannot show). Not for the path tracer: its samples cover
// the pixel anyway, and hits half a pixel early widen every silhouette by as much, which
// kept its images 10 dB from Cycles' (measured: 27.7 dB -> 38.1 dB, outdoor, 256 samples).
float sdf_hit_epsilon() {
    return sdf_accelerated() && !sdf_path_tracing() ? max(F.march.z, 0.5 * sdf_cone) : F.march.z;
}

// `travelled`: how far the ray's pixel cone already reaches at ro (a reflected ray starts where
// the camera ray hit); with acceleration the hit threshold follows the cone, not just t.
SdfHit sdf_march(vec3 ro, vec3 rd, float t_start, float t_end, int max_steps, float travelled) {
    float eps = sdf_hit_epsilon();
    bool fast = sdf_accelerated();
    float before = fast ? travelled : 0.0;
    if (fast && !sdf_clip(ro, rd, 2.0 * eps * (t_end + before) + 1e-4, t_start, t_end)) {
        return SdfHit(t_end, 0, false, 0.0);
    }
    float t = t_start;
    float step = 0.0;  // the last step
    float previous = 0.0;  // the radius where it began
    for (int i = 0; i < max_steps; i++) {
        float radius = sdf_map_within(ro + rd * t, 2.0 * eps * (t + before));
        // An over-relaxed step is safe only if this sphere overlaps the last one (then their
        // union covers the segment); else a surface may lie in the gap: fall back to where a
        // plain step lands. The next step's rate then comes from that plain step.
        if (step > previous && abs(radius) + previous < step) {
            t += previous - step;
            step = previous;
            continue;
        }
        if (radius < eps * (t + before)) {
            return SdfHit(t, i + 1, true, radius);
        }
        float fall = step > 0.0 ? clamp((previous - radius) / step, 0.0, 1.0) : 1.0;
        float omega = fast ? max(SDF_RELAXATION * 2.0 / (1.0 + fall), 1.0) : 1.0;
        previous = radius;
        step = omega * radius;
        t += step;
        if (t > t_end && step > previous) {  // unchecked: end where the plain step lands
            t += previous - step;
            step = previous;
        }
        if (t > t_end) {
            return SdfHit(t, i + 1, false, radius);
        }
    }
    return SdfHit(t, max_steps, false, 0.0);
}

// The step budget of a ray: camera rays get all of it; reflected ones half when accelerated,
// since their hits are seen dimmed through a surface.
int sdf_step_budget(bool primary) {
    int steps = int(F.march.x);
    return primary || !sdf_accelerated() ? steps : max(steps / 2, 16);
}

// Gradient from four taps at the vertices of a tetrahedron: each tap's direction weighted by
// its value sums to 4h times the gradient, at one evaluation fewer than central differences.
// why a loop: the compiler inlines the field at every call site; one site instead of four
// cuts the code it optimises (the compile time of a topology edit) by as many copies.
vec3 sdf_normal(vec3 p, float h) {
    float slack = 4.0 * h;
    vec3 g = vec3(0.0);
    for (int i = 0; i < 4; i++) {
        // the vertices (1,-1,-1), (-1,-1,1), (-1,1,-1), (1,1,1): y and z from the bits of i
        float y = (i & 2) != 0 ? 1.0 : -1.0;
        float z = (i & 1) != 0 ? 1.0 : -1.0;
        vec3 k = vec3(y * z, y, z);
        g += k * sdf_map_within(p + k * h, slack);
    }
    // why not normalize(): a flat field (inside an escape-time fractal) has no gradient, and
    // normalize(0) is NaN, which would poison the pixel; a zero normal is lit by ambient only
    return g * inversesqrt(max(dot(g, g), 1e-30));
}

// The material at a surface point, where the caller's hit lies within `slack` of the surface:
// bodies whose boxes lie farther are skipped (their share of the material is 0 there).
SdfSurface sdf_surface_within(vec3 p, float slack) {
    sdf_slack = sdf_accelerated() ? slack / F.march.w : 1e30;
    return sdf_surface(p);
}
