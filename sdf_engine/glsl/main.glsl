// One pixel: Samples jittered primary rays (stratified over the pixel) with mirror bounces for
// the colour; the first-hit data of the passes (depth, normal, position, material index, steps)
// come from the ray through the pixel centre and are never averaged. With one sample, the
// frame's sample index picks it (the progressive viewport adds one per frame). Adaptive
// sampling (adaptive.py) draws a frame twice: one sample everywhere, then the samples where
// its mask marks.

struct SdfPath {
    vec3 radiance;
    float alpha;
    float ao;
    float shadow;
    vec3 emission;
};

struct SdfFirstHit {
    bool hit;
    float depth;
    int steps;
    int id;
    vec3 normal;
    vec3 position;
};

// Radiance along a camera ray through a full-frame pixel position; without `shade` only the
// first hit's data (the passes' ray through the pixel centre).
SdfPath sdf_trace_path(vec2 pixel, bool shade, out SdfFirstHit first) {
    vec3 ro, rd;
    float t_start, t_end, depth_per_t;
    sdf_camera_ray(pixel, ro, rd, t_start, t_end, depth_per_t);
    SdfPath path = SdfPath(vec3(0.0), 1.0, 1.0, 1.0, vec3(0.0));
    first = SdfFirstHit(false, SDF_MISS_DEPTH, 0, 0, vec3(0.0), vec3(0.0));
    vec3 throughput = vec3(1.0);
    int bounces = int(F.shading.x);
    float travelled = 0.0;  // from the camera to this ray's origin: the pixel cone's length
    for (int bounce = 0; bounce <= bounces; bounce++) {
        SdfHit h = sdf_march(ro, rd, t_start, t_end, sdf_step_budget(bounce == 0), travelled);
        if (bounce == 0) {
            first.steps = h.steps;
        }
        if (!h.hit) {
            if (bounce == 0 && F.shading.z > 0.5) {
                path.alpha = 0.0;  // Film > Transparent: the background stays empty
            } else {
                path.radiance += throughput * sdf_world(rd);
            }
            break;
        }
        vec3 p = ro + rd * h.t;
        float eps = max(F.march.z * h.t, 1e-6);
        vec3 n = sdf_normal(p, eps);
        SdfSurface surface = sdf_surface_within(p, 2.0 * sdf_hit_epsilon() * (h.t + travelled) + 4.0 * eps);
        if (!shade) {
            first = SdfFirstHit(true, h.t * depth_per_t, h.steps, surface.id, n, p);
            break;
        }
        SdfMaterial m = surface.material;
        float shadow, ao;
        vec3 direct = sdf_shade(p, n, -rd, m, eps, shadow, ao);
        if (bounce == 0) {
            first = SdfFirstHit(true, h.t * depth_per_t, h.steps, surface.id, n, p);
            path.ao = ao;
            path.shadow = shadow;
            path.emission = m.emission;
        }
        // Mirror share: Schlick's Fresnel rises towards grazing angles; roughness blurs a
        // reflection we cannot blur, so it fades it instead.
        float cosine = clamp(dot(n, -rd), 0.0, 1.0);
        float r = m.reflectivity;
        float mirror = r <= 0.0 ? 0.0
                     : (r + (1.0 - r) * pow(1.0 - cosine, 5.0)) * (1.0 - m.roughness) * (1.0 - m.roughness);
        path.radiance += throughput * (1.0 - mirror) * direct;
        if (mirror <= 0.0) {
            break;
        }
        throughput *= mirror * mix(vec3(1.0), m.base_color, m.metallic);
        rd = reflect(rd, n);
        ro = p + n * (4.0 * eps);
        travelled += h.t;
        if (bounce == bounces) {
            path.radiance += throughput * sdf_world(rd);  // out of bounces: the world stands in
            break;
        }
        t_start = 0.0;
        t_end = F.march.y;
    }
    return path;
}

// Stratified jitter: sample s of n*n lies in its own cell of the pixel, at a hashed offset.
vec2 sdf_jitter(vec2 pixel, int s, int samples) {
    int n = int(ceil(sqrt(float(samples))));
    vec2 cell = vec2(float(s % n), float(s / n));
    uvec3 key = uvec3(uint(pixel.x), uint(pixel.y), uint(s));
    vec2 offset = vec2(float(sdf_hash(key, 7u) >> 8u), float(sdf_hash(key, 11u) >> 8u)) / 16777216.0;
    return (cell + offset) / float(n) - 0.5;
}

// Sample k of a progressive pixel: a Halton (2, 3) point, shifted so that sample 0 is the pixel
// centre (a 1-sample viewport frame is then a 1-sample final render).
float sdf_radical_inverse(int k, int base) {
    float scale = 1.0 / float(base);
    float digit = scale;
    float result = 0.0;
    for (; k > 0; k /= base) {
        result += digit * float(k % base);
        digit *= scale;
    }
    return result;
}

vec2 sdf_progressive_jitter(int k) {
    return fract(vec2(sdf_radical_inverse(k, 2), sdf_radical_inverse(k, 3)) + 0.5) - 0.5;
}

void main() {
    // The adaptive pass (adaptive.py): only the pixels the mask marks, before any other work.
    // (Tracing a compacted list of them instead measured only 10% faster: marked pixels are
    // the costly ones, edges and detail.)
    bool masked = F.film.w > 0.5;
    if (masked && texelFetch(sdf_mask, ivec2(gl_FragCoord.xy), 0).x < 0.5) {
        discard;
    }
#if defined(SDF_LOCAL_PARAMS) && !defined(SDF_PARAMS_IN_DATA)
    sdf_p = P.v;
#endif
    vec2 pixel = gl_FragCoord.xy + tile_offset;
#ifdef SDF_PROBE
    sdf_probe(pixel, out_color, out_normal, out_position);
    out_aux = vec4(0.0);
    out_emission = vec4(0.0);
    return;
#endif
    int samples = max(int(F.sampling.x), 1);
    SdfFirstHit first = SdfFirstHit(false, SDF_MISS_DEPTH, 0, 0, vec3(0.0), vec3(0.0));
    // why one call site of sdf_trace_path, the centre ray's too (s = -1, not shaded): the
    // compiler inlines each call, so two would double the code it optimises (the compile time
    // of a topology edit).
    SdfPath sum = SdfPath(vec3(0.0), 0.0, 0.0, 0.0, vec3(0.0));
    // (the adaptive pass keeps the first pass's centre ray; its samples give the averages:
    // colour, AO, shadow, emission)
    for (int s = samples > 1 && !masked ? -1 : 0; s < samples; s++) {
        bool centre = s < 0;
        vec2 offset = centre ? vec2(0.0)
                    : samples > 1 ? sdf_jitter(pixel, s, samples)
                                  : sdf_progressive_jitter(int(F.sampling.w));
        SdfFirstHit hit;
        SdfPath path = sdf_trace_path(pixel + offset, !centre, hit);
        if (centre || samples == 1) {
            first = hit;
        }
        if (centre) {
            continue;
        }
        sum.radiance += path.radiance * path.alpha;
        sum.alpha += path.alpha;
        sum.ao += path.ao;
        sum.shadow += path.shadow;
        sum.emission += path.emission;
    }
    float k = 1.0 / float(samples);
    sum = SdfPath(sum.radiance * k, sum.alpha * k, sum.ao * k, sum.shadow * k, sum.emission * k);
    out_color = vec4(sum.radiance, sum.alpha);  // premultiplied alpha, as Blender expects
    out_normal = vec4(first.normal, sum.ao);
    out_aux = vec4(first.depth, float(first.steps), float(first.id), first.hit ? 1.0 : 0.0);
    out_position = vec4(first.position, sum.shadow);
#ifdef SDF_COUNT_EVALS
    out_emission = vec4(sum.emission, float(sdf_evals));
#else
    out_emission = vec4(sum.emission, 0.0);
#endif
    // The viewport adds its progressive samples onto one target: after the first they add
    // only colour, so the passes keep the first sample's (the pixel centre's) data.
    if (samples == 1 && int(F.sampling.w) > 0) {
        out_normal = vec4(0.0);
        out_aux = vec4(0.0);
        out_position = vec4(0.0);
        out_emission = vec4(0.0);
    }
}
