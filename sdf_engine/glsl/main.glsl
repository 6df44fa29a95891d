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

// The constructors of SdfPath and SdfFirstHit: Blender 4.5 has METAL_CONSTRUCTOR_1 to 4 only
// (glsl/prelude.glsl), so a larger struct is built member by member.
SdfPath sdf_path(vec3 radiance, float alpha, float ao, float shadow, vec3 emission) {
    SdfPath path;
    path.radiance = radiance;
    path.alpha = alpha;
    path.ao = ao;
    path.shadow = shadow;
    path.emission = emission;
    return path;
}

struct SdfFirstHit {
    bool hit;
    float depth;
    int steps;
    int id;
    vec3 normal;
    vec3 position;
    vec3 albedo;  // the Denoising Albedo pass: the surface's colour, or the world's on a miss
};

SdfFirstHit sdf_first_hit(bool hit, float depth, int steps, int id, vec3 normal, vec3 position,
                          vec3 albedo) {
    SdfFirstHit first;
    first.hit = hit;
    first.depth = depth;
    first.steps = steps;
    first.id = id;
    first.normal = normal;
    first.position = position;
    first.albedo = albedo;
    return first;
}


// A path tracer's sample value, clamped as Cycles' Clamp Direct / Indirect do (0: off).
vec3 sdf_clamped(vec3 value, bool direct) {
    float limit = direct ? F.paths[1].x : F.paths[1].y;
    float peak = max(value.r, max(value.g, value.b));
    return limit > 0.0 && peak > limit ? value * (limit / peak) : value;
}

#ifdef SDF_COVERAGE
#define SDF_COVERAGE_LAYERS 2  // surfaces a camera ray composites before the one it ends on
#define SDF_COVERAGE_TAPS 8  // the most a sample takes: the bits of its `open` mask
// The taps a sample takes: all of them alone, half where a frame has 4 samples or more, whose
// strata then hold 16 or more across the pixel (measured, bench/image_quality.py: the same
// PSNR to 0.1 dB at 4 and 16 samples, 20% to 25% faster; at 1 sample 8 taps gain 0.2-0.6 dB)
int sdf_coverage_taps() {
    return F.sampling.x >= 4.0 ? SDF_COVERAGE_TAPS / 2 : SDF_COVERAGE_TAPS;
}
// Coverage tracing (after Keinert et al. 2014, "Enhanced Sphere Tracing"): a camera ray stops
// within a quarter of its sample's footprint of a surface (the accelerated hit), and the share of
// the pixel that surface covers decides how much of it the pixel shows. The share comes from
// sdf_coverage_taps() rays through a stratified pattern over the pixel's square (a sample's stratum
// of it), each marching the exact field a few steps through the hit's depth slab: a tap that meets
// a surface there is covered. (Keinert's closest-approach estimate, one straight edge a pixel,
// measured worse on fractals, whose pixels hold many holes: too dark, and flickering more than
// plain samples.) `rd`: the pixel's camera ray, whose taps stay the same through the surfaces it
// composites; `open`: the taps no surface in front covered, one bit each (a tap is counted once:
// the surfaces behind are seen only through what the front ones leave open). `key`: the pixel and
// sample, which shift the pattern. -> the share of the open taps this surface covers; the ray of a
// tap that missed and where it left the slab (what lies behind, the rest of the pixel) in rd_behind
// and t_behind.
float sdf_coverage(vec3 ro, vec3 rd, float t, float rate, uvec3 key, inout uint open,
                   out vec3 rd_behind, out float t_behind) {
    // the pixel's axes across the ray: the camera's x, or its y where a panorama's ray runs
    // along x
    vec3 right = vec3(F.camera[0].x, F.camera[1].x, F.camera[2].x);
    right -= rd * dot(right, rd);
    if (dot(right, right) < 1e-4) {
        right = vec3(F.camera[0].y, F.camera[1].y, F.camera[2].y);
        right -= rd * dot(right, rd);
    }
    right = normalize(right);
    vec3 up = cross(rd, right);
    float size = 2.0 * rate * sdf_stratum_share();  // across, per t
    float t0 = t * (1.0 - rate);
    float t1 = t * (1.0 + 6.0 * rate);
    vec2 shift = vec2(float(sdf_hash(key, 23u) >> 8u), float(sdf_hash(key, 29u) >> 8u)) / 16777216.0;
    int hits = 0;
    int tried = 0;
    rd_behind = rd;
    t_behind = t1;
    bool found = false;
    int taps = sdf_coverage_taps();
    for (int i = 0; i < taps; i++) {
        if ((open & (1u << uint(i))) == 0u) {
            continue;
        }
        tried += 1;
        // a Hammersley set of the square, shifted (Cranley-Patterson) per pixel and sample
        vec2 u = fract(vec2((float(i) + 0.5) / float(taps),
                            float(sdf_reverse_bits(uint(i)) >> 8u) / 16777216.0) + shift) - 0.5;
        vec3 dir = normalize(rd + (u.x * right + u.y * up) * size);
        float s = t0;
        bool hit = false;
        for (int k = 0; k < 8 && s < t1; k++) {
            float d = sdf_map_within(ro + dir * s, 2.0 * rate * s);
            if (d < 0.1 * rate * s) {
                hit = true;
                break;
            }
            s += d;
        }
        if (hit) {
            hits += 1;
            open &= ~(1u << uint(i));
        } else if (!found) {
            found = true;
            rd_behind = dir;
            t_behind = s;  // (a safe point: short of t1 when its steps ran out)
        }
    }
    return tried > 0 ? float(hits) / float(tried) : 1.0;
}
#endif

// Radiance along a camera ray through a full-frame pixel position; without `shade` only the
// first hit's data (the passes' ray through the pixel centre). One loop serves both
// integrators, so the field is inlined at one site of each kind (march, normal, surface,
// shadow): Direct follows a mirror or a refracted ray, Path Tracing a sampled BSDF direction.
SdfPath sdf_trace_path(vec2 pixel, bool shade, out SdfFirstHit first) {
    vec3 ro, rd;
    float t_start, t_end, depth_per_t;
    bool seeing = sdf_camera_ray(pixel, ro, rd, t_start, t_end, depth_per_t);
    SdfPath path = sdf_path(vec3(0.0), 1.0, 1.0, 1.0, vec3(0.0));
    first = sdf_first_hit(false, SDF_MISS_DEPTH, 0, 0, vec3(0.0), vec3(0.0), vec3(0.0));
    if (!seeing) {  // outside a panorama's image: black, and empty on a transparent film
        path.alpha = F.shading.z > 0.5 ? 0.0 : 1.0;
        return path;
    }
    vec3 throughput = vec3(1.0);
    bool tracing = sdf_path_tracing() && shade;
    int bounces = int(F.shading.x);  // Direct: mirror bounces
    int refractions = int(F.paths[0].w);
    // Path tracing: bounces so far by lobe (diffuse, glossy, transmission) and in all; `last`:
    // the limits are reached, so this ray only gathers light (the world, lights, emission),
    // which is the last vertex's direct light as Cycles counts it.
    ivec4 count = ivec4(0);
    ivec4 limit = ivec4(ivec3(F.paths[0].yzw), int(F.paths[0].x));
    bool last = false;
    float bsdf_pdf = 0.0;  // the density the ray's direction was drawn with (0: no light sampling)
    bool inside = false;  // inside a body, after a refraction
    float travelled = 0.0;  // from the camera to this ray's origin: the pixel cone's length
    int most = tracing ? limit.w + 1 : bounces + refractions;
    // `primary`: this ray is the camera's (coverage tracing may composite surfaces in front
    // of the surface that covers the pixel; each is a loop turn of its own)
    bool primary = true;
    int layers = 0;
    float covered = 0.0;  // the share of the pixel the surfaces in front cover
    float t_resume = 0.0;  // where the ray goes on behind a partly covering surface
    vec3 rd_behind = vec3(0.0);  // and along which ray
    float camera_end = t_end;
#ifdef SDF_COVERAGE
    most += SDF_COVERAGE_LAYERS;
    vec3 rd_pixel = rd;
    uint open = (1u << uint(sdf_coverage_taps())) - 1u;  // the taps nothing in front covers
    bool behind = false;  // the last surface covered part of the pixel: go on behind it
#endif
    for (int bounce = 0; bounce <= most; bounce++) {
#ifdef SDF_COVERAGE
        // behind a partly covering surface: along a tap that missed it, from where that tap
        // left its depth, and hitting as the taps do
        sdf_behind = behind;
        if (behind) {
            t_start = t_resume;
            rd = rd_behind;
            t_end = camera_end;
            travelled = 0.0;
            layers += 1;
            behind = false;
        }
#endif
        sdf_side = inside ? -1.0 : 1.0;
        SdfHit h = sdf_march(ro, rd, t_start, t_end, sdf_step_budget(primary), travelled);
        sdf_side = 1.0;
        if (bounce == 0) {
            first.steps = h.steps;
        }
        float cover = 1.0;  // the share of the pixel this surface covers
#ifdef SDF_COVERAGE
        // the march is done: what follows (its shading, the rays it lifts off the surface) uses
        // the footprint again, whether or not this surface is the last a pixel composites
        sdf_behind = false;
        if (primary && h.hit && !tracing && layers < SDF_COVERAGE_LAYERS) {
            // on the exact surface: the LOD operator's, about a pixel thicker, would close
            // the sub-pixel holes it is there to average (measured on the face-on sponge:
            // 31% too bright with it, within 2% without)
            sdf_exact = true;
            float rate = max(F.march.z, SDF_TAP_SHARE * sdf_cone);
            cover = sdf_coverage(ro, rd_pixel, h.t, rate, sdf_sample_key, open, rd_behind,
                                 t_resume);
            sdf_exact = false;
            if (cover <= 0.0) {  // the ray passed it by: nothing of it to shade
                behind = true;
                continue;
            }
        }
#endif
        if (tracing) {  // the lights this ray meets before the surface, or the sun on a miss
            vec3 seen = sdf_light_hits(ro, rd, h.hit ? h.t : 1e30, bsdf_pdf, primary);
            path.radiance += sdf_clamped(throughput * seen, bounce <= 1);
        }
        if (!h.hit) {
            if (primary) {
                first.albedo = clamp(sdf_world(rd), 0.0, 1.0);
            }
            if (primary && F.shading.z > 0.5) {
                // Film > Transparent: the background stays empty (but for what partly covers it)
                path.alpha = covered;
                path.radiance = covered > 0.0 ? path.radiance / covered : path.radiance;
            } else if (tracing) {
                path.radiance += sdf_clamped(throughput * sdf_world(rd), bounce <= 1);
            } else {
                path.radiance += throughput * sdf_world(rd);
            }
            break;
        }
        vec3 p = ro + rd * h.t;
        float eps = max(F.march.z * h.t, 1e-6);
        vec3 n = sdf_normal(p, eps);
#ifdef SDF_SHADING_CONTEXT
        sdf_shading_normal = inside ? -n : n;
        sdf_shading_incoming = -rd;
        sdf_shading_backfacing = inside ? 1.0 : 0.0;
#endif
        sdf_texture_footprint = primary ? F.draw.z : 0.0;
        sdf_closure_sample = tracing ? sdf_random2().x : -1.0;
        SdfSurface surface = sdf_surface_within(p, 2.0 * sdf_hit_epsilon() * (h.t + travelled) + 4.0 * eps);
        sdf_texture_footprint = 0.0;
        sdf_closure_sample = -1.0;
        if (!shade && cover >= 0.5) {
            first = sdf_first_hit(true, h.t * depth_per_t, h.steps, surface.id, n, p,
                                surface.material.base_color);
            break;
        }
#ifdef SDF_COVERAGE
        if (!shade) {  // the passes' ray goes on behind a surface covering < half the pixel
            behind = true;
            continue;
        }
#endif
        SdfMaterial m = surface.material;
        // The side the ray arrives on, and how far off the surface the next ray starts: past
        // the hit threshold, which with acceleration is the pixel cone's footprint (a ray that
        // started within it would hit its own surface at once).
        vec3 facing = inside ? -n : n;
        if (tracing && dot(n, n) < 0.25) {
            // a flat field (in an escape-time fractal's shell) has no gradient, and a bounce
            // sampled around n = 0 is NaN, which would poison the pixel: the path goes on
            // around the way it came (Direct lights such a point by ambient only)
            facing = -rd;
        }
        float lift = max(4.0 * eps, 2.0 * sdf_hit_epsilon() * (h.t + travelled));
        // Shading happens on the surface: a hit is declared up to the threshold (with
        // acceleration half a pixel's footprint) before it, and a light that close moves with
        // the square of the distance (measured: a Cornell box's floor 4% too bright at 64 px
        // wide). The last distance bound is safe to step back along the normal.
        vec3 at = p - facing * max(h.radius, 0.0);
        travelled += h.t;
        t_start = 0.0;
        t_end = F.march.y;
        SdfLobes lobes = sdf_lobes(m, clamp(dot(facing, -rd), 0.0, 1.0), inside);
        if (tracing) {
            // (the first vertex's direct light, as the lights the same ray meets)
            path.radiance += sdf_clamped(throughput * m.emission, bounce <= 1);
            if (last) {
                break;
            }
        }
        float shadow, ao;
        vec3 direct = vec3(0.0);
        if (!tracing || !inside) {  // (light from inside a body comes through its surface)
            direct = sdf_shade(at, facing, -rd, m, lobes, tracing, eps, shadow, ao);
        }
        if (primary && cover >= 0.5) {  // the passes: the first surface covering half the pixel
            first = sdf_first_hit(true, h.t * depth_per_t, h.steps, surface.id, n, p, m.base_color);
            path.ao = tracing ? 1.0 : ao;
            path.shadow = shadow;
            path.emission = m.emission;
        }
        if (tracing) {
            path.radiance += sdf_clamped(throughput * direct, bounce == 0);
            vec3 l;
            int lobe;
            vec2 u = sdf_random2();
            vec2 pick = sdf_random2();
            vec3 weight = sdf_sample_bsdf(lobes, facing, -rd, vec3(u, pick.x), l, bsdf_pdf, lobe);
            if (lobe < 0 || max(weight.r, max(weight.g, weight.b)) <= 0.0) {
                break;
            }
            count[lobe] += 1;
            count.w += 1;
            last = count[lobe] > limit[lobe] || count.w > limit.w;
            throughput *= weight;
            // Russian roulette after three bounces: a dim path ends with the chance it is dim
            // by, and one that goes on carries the difference
            float keep = min(max(throughput.r, max(throughput.g, throughput.b)), 1.0);
            if (count.w >= 3 && !last) {
                if (pick.y >= keep) {
                    break;
                }
                throughput /= keep;
            }
            bool through = lobe == 2;
            ro = at + facing * (through ? -lift : lift);
            inside = inside != through;
            rd = l;
            primary = false;
            continue;
        }
        // Direct: the opaque share takes the direct light; the rest follows one ray, the
        // mirror's or (for glass) the refracted one, whose reflection then sees the world.
        float cosine = clamp(dot(facing, -rd), 0.0, 1.0);
        float r = m.reflectivity;
        float mirror = r <= 0.0 ? 0.0
                     : (r + (1.0 - r) * pow(1.0 - cosine, 5.0)) * (1.0 - m.roughness) * (1.0 - m.roughness);
        float glass = lobes.glass;
        vec3 reflected = reflect(rd, facing);
#ifdef SDF_COVERAGE
        if (cover < 1.0) {  // a partial cover: its share, its reflections the world's; then behind it
            vec3 own = (1.0 - glass) * (1.0 - mirror) * direct + (glass + (1.0 - glass) * mirror) * sdf_world(reflected);
            path.radiance += throughput * cover * own;
            throughput *= 1.0 - cover;
            covered += cover * (1.0 - covered);
            behind = true;
            continue;
        }
#endif
        primary = false;
        path.radiance += throughput * (1.0 - glass) * (1.0 - mirror) * direct;
        if (glass > 0.0) {
            float fresnel = sdf_fresnel_dielectric(cosine, lobes.eta);
            path.radiance += throughput * (1.0 - glass) * mirror * sdf_world(reflected);
            if (fresnel < 1.0) {
                path.radiance += throughput * glass * fresnel * sdf_world(reflected);
                throughput *= glass * (1.0 - fresnel) * m.base_color;
                rd = refract(rd, facing, 1.0 / lobes.eta);
                ro = at - facing * lift;
                inside = !inside;
            } else {  // total internal reflection
                throughput *= glass;
                rd = reflected;
                ro = at + facing * lift;
            }
            if (refractions == 0 || bounce == most) {
                path.radiance += throughput * sdf_world(rd);  // out of bounces
                break;
            }
            refractions -= 1;
            continue;
        }
        if (mirror <= 0.0) {
            break;
        }
        throughput *= mirror * mix(vec3(1.0), m.base_color, m.metallic);
        rd = reflected;
        ro = at + facing * lift;
        if (bounces == 0 || bounce == most) {
            path.radiance += throughput * sdf_world(rd);  // out of bounces: the world stands in
            break;
        }
        bounces -= 1;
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

// The pixel's six outputs (shader.OUTPUTS); main() writes them to the colour targets.
void sdf_pixel(out vec4 out_color, out vec4 out_normal, out vec4 out_aux, out vec4 out_position,
               out vec4 out_emission, out vec4 out_albedo) {
    // The adaptive pass (adaptive.py): only the pixels the mask marks, before any other work.
    // (Tracing a compacted list of them instead measured only 10% faster: marked pixels are
    // the costly ones, edges and detail.)
    bool masked = F.film.w > 0.5;
    if (masked && texelFetch(sdf_mask, ivec2(gl_FragCoord.xy), 0).x < 0.5) {
        discard;
    }
#if defined(SDF_LOCAL_PARAMS) && !defined(SDF_PARAMS_IN_DATA)
    sdf_copy_params();
#endif
    vec2 pixel = gl_FragCoord.xy + tile_offset;
#ifdef SDF_PROBE
    sdf_probe(pixel, out_color, out_normal, out_position);
    out_aux = vec4(0.0);
    out_emission = vec4(0.0);
    out_albedo = vec4(0.0);
    return;
#endif
    int samples = max(int(F.sampling.x), 1);
    SdfFirstHit first = sdf_first_hit(false, SDF_MISS_DEPTH, 0, 0, vec3(0.0), vec3(0.0), vec3(0.0));
    // why one call site of sdf_trace_path, the centre ray's too (s = -1, not shaded): the
    // compiler inlines each call, so two would double the code it optimises (the compile time
    // of a topology edit).
    SdfPath sum = sdf_path(vec3(0.0), 0.0, 0.0, 0.0, vec3(0.0));
    // (the adaptive pass keeps the first pass's centre ray; its samples give the averages:
    // colour, AO, shadow, emission). A frame of many samples is drawn a range of them at a
    // time (frame.draws): the first range traces the centre ray, the later ones only add.
    int first_sample = int(F.draw.x);
    bool later = first_sample > 0;
    for (int s = samples > 1 && !masked && !later ? -1 : first_sample; s < int(F.draw.y); s++) {
        bool centre = s < 0;
        vec2 offset = centre ? vec2(0.0)
                    : samples > 1 ? sdf_jitter(pixel, s, samples)
                                  : sdf_progressive_jitter(int(F.sampling.w));
        SdfFirstHit hit;
        sdf_begin_sample(pixel, samples > 1 ? s : int(F.sampling.w));
#ifdef SDF_MOTION
        sdf_time = sdf_random2().x;
#if defined(SDF_LOCAL_PARAMS) && !defined(SDF_PARAMS_IN_DATA)
        for (int i = 0; i < SDF_N_SLOTS; i++) {
            sdf_p[i] = sdf_mixed(P.v[i], Q.v[i]);
        }
#endif
#endif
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
    sum = sdf_path(sum.radiance * k, sum.alpha * k, sum.ao * k, sum.shadow * k, sum.emission * k);
    out_color = vec4(sum.radiance, sum.alpha);  // premultiplied alpha, as Blender expects
    out_normal = vec4(first.normal, sum.ao);
    out_aux = vec4(first.depth, float(first.steps), float(first.id), first.hit ? 1.0 : 0.0);
    out_position = vec4(first.position, sum.shadow);
    out_albedo = vec4(first.albedo, 1.0);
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
        out_albedo = vec4(0.0);
    }
    if (later) {  // a later range of samples adds its share of the averages, nothing else
        out_normal = vec4(vec3(0.0), sum.ao);
        out_aux = vec4(0.0);
        out_position = vec4(vec3(0.0), sum.shadow);
        out_albedo = vec4(0.0);
    }
}

// The colour targets are numbered by slot. All six in one draw, or (SDF_OUTPUT_PAGES, where a
// device binds only four: shader.PAGE_SIZE) the first four in draw 0 and the last two in slots
// 0 and 1 of draw 1; a slot the draw's framebuffer does not have drops what is written to it.
void main() {
    vec4 color, normal, aux, position, emission, albedo;
    sdf_pixel(color, normal, aux, position, emission, albedo);
#ifdef SDF_OUTPUT_PAGES
    bool second = sdf_output_page > 0;
    sdf_target0 = second ? emission : color;
    sdf_target1 = second ? albedo : normal;
    sdf_target2 = aux;
    sdf_target3 = position;
#else
    sdf_target0 = color;
    sdf_target1 = normal;
    sdf_target2 = aux;
    sdf_target3 = position;
    sdf_target4 = emission;
    sdf_target5 = albedo;
#endif
}
