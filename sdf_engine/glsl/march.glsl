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

// The width of a sample's stratum as a share of the pixel's: n samples split the pixel into
// ceil(sqrt(n)) strata a side (main.glsl, sdf_jitter).
float sdf_stratum_share() {
    float samples = max(F.sampling.x, 1.0);
    return samples > 1.0 ? 1.0 / ceil(sqrt(samples)) : 1.0;
}

#ifdef SDF_COVERAGE
// Coverage tracing's taps march a depth slab this share of the pixel's cone deep, and hit at
// a tenth of it (main.glsl): half the pixel's footprint, whatever the samples (the slab must
// reach past what the LOD operator thickens, about a pixel).
#define SDF_TAP_SHARE 0.5

// A camera ray going on behind a surface it partly covered hits as coverage tracing's taps do
// (main.glsl): at the footprint it met that surface again past the taps' slab, and the share
// they had left open took its colour too (silhouettes measured 0.2 pixel too wide).
bool sdf_behind = false;
#endif

// The hit threshold per unit of distance: the setting, or with acceleration at least a
// quarter of the footprint, the pixel's or with several samples a sample's stratum's. A hit
// that early thickens the surface by as much, so its share trades evaluations for accuracy
// against a 64-sample ground truth (S2, S4 at 480x270; Hart: 30.9, 31.7 dB at 69, 67 evals):
// half the footprint 28.3, 25.8 dB at 39.2, 41.8 evaluations a pixel; a quarter 30.4, 29.0 dB
// at 41.1, 43.3; none 30.9, 31.0 dB at 43.8, 46.8 (S4 then above issue 6's 0.65 of Hart's).
// At the pixel's footprint every sample stopped on the same thickened surface, and more
// samples never resolved what lies below a pixel (4 samples: 30.2, 27.3 dB; now 35.6, 33.5;
// Hart's 36.4, 35.7). Coverage tracing decides below the pixel with its own taps.
// Not for the path tracer: its samples cover the pixel anyway, and early hits widen every
// silhouette, which kept its images 10 dB from Cycles' (27.7 -> 38.1 dB, outdoor, 256 samples).
float sdf_hit_epsilon() {
    float share = 0.25 * sdf_stratum_share();
#ifdef SDF_COVERAGE
    // the taps then decide the sample's share of the pixel (main.glsl); behind a surface the
    // ray hits where they do
    share = sdf_behind ? 0.1 * SDF_TAP_SHARE : share;
#endif
    return sdf_accelerated() && !sdf_path_tracing() ? max(F.march.z, share * sdf_cone) : F.march.z;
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
vec3 sdf_normal_within(vec3 p, float h, float slack) {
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

vec3 sdf_normal(vec3 p, float h) {
    return sdf_normal_within(p, h, 4.0 * h);
}

// The material at a surface point, where the caller's hit lies within `slack` of the surface:
// bodies whose boxes lie farther are skipped (their share of the material is 0 there).
SdfSurface sdf_surface_within(vec3 p, float slack) {
    sdf_slack = sdf_accelerated() ? slack / F.march.w : 1e30;
    return sdf_surface(p);
}
