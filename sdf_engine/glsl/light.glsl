// Direct lighting from Blender's lights with shadow rays, plus world ambient light.

// Visibility towards a light along rd up to t_end. tan_half is the light's angular radius as
// seen from the point (0, or soft shadows off: a hard shadow). Between two steps the ray passes
// closest to the surface where the two distance spheres meet (Aaltonen's triangulation, in
// Quilez, "soft shadows"): that miss distance d at distance t - y covers d / (tan_half (t - y))
// of the light's disc.
float sdf_shadow(vec3 ro, vec3 rd, float t_end, float tan_half, float eps) {
    bool soft = tan_half > 0.0 && F.sampling.y > 0.5;
    bool fast = sdf_accelerated();
    float t = eps;
    // Where the ray leaves the scene's box for good. Beyond it the scene is at least the
    // box's bound away; once that exceeds the penumbra's reach nothing can darken the light.
    float t_out = t_end;
    if (fast) {
        float t0 = t;
        t_out = sdf_clip(ro, rd, eps, t0, t_out) ? t_out : t;
    }
    float visible = 1.0;
    float previous = 1e20;
    // why all the steps and no over-relaxation (unlike camera rays): both starved or skipped
    // the samples near an occluder's edge, which narrowed and streaked the penumbra (measured
    // on S2's floor against plain tracing)
    int max_steps = int(F.march.x);
    for (int i = 0; i < max_steps && t < t_end; i++) {
        float reach = max(eps, soft ? tan_half * t : 0.0);  // where the penumbra darkens
        if (t > t_out) {
            vec3 q = ro + rd * t;
            if (sdf_bound(q, SDF_P(SDF_SCENE_BOX), SDF_P(SDF_SCENE_BOX + 1)) * F.march.w > reach) {
                break;
            }
        }
        // exact where the ray could still darken the penumbra: within tan_half t of a surface
        float h = sdf_map_within(ro + rd * t, 2.0 * reach);
        if (h < eps) {
            return 0.0;
        }
        if (soft) {
            // y >= h: this sphere holds the last one, which a bound cannot do (h <= 2 previous)
            // but a distance estimate can (a Mandelbulb's); the spheres then meet nowhere, and
            // d = 0 would black out the light: take this sphere alone
            float y = h * h / (2.0 * previous);
            y = y < h ? y : 0.0;
            float d = sqrt(max(h * h - y * y, 0.0));
            visible = min(visible, d / (tan_half * max(t - y, 1e-6)));
            if (fast && visible < 1e-3) {
                return 0.0;  // as dark as it gets to the eye (the smoothstep below is ~3e-6)
            }
        }
        previous = h;
        t += h;
    }
    visible = clamp(visible, 0.0, 1.0);
    return visible * visible * (3.0 - 2.0 * visible);
}

// Ambient occlusion from the field: how far the distance along the normal falls short of the
// distance travelled, over five taps out to the AO distance (Evans 2006, "Fast approximations
// for global illumination on dynamic scenes").
float sdf_ambient_occlusion(vec3 p, vec3 n) {
    float occlusion = 0.0;
    float weight = 1.0;
    float reach = F.sampling.z;
    for (int i = 1; i <= 5; i++) {
        float h = reach * float(i * i) / 25.0;
        // exact below h is all a tap needs: a value at or above h adds nothing, and a field
        // exact below S returns at least min(f, S) (joins' grids, bounds' boxes), so a tap
        // near the surface reads the fine grid (at 2 reach: 35 of 1,024 bodies a tap)
        occlusion += weight * max(h - sdf_map_within(p + n * h, h), 0.0) / max(reach, 1e-6);
        weight *= 0.6;
    }
    return clamp(1.0 - 1.9 * occlusion * F.world.w, 0.0, 1.0);
}

// The world's radiance towards direction d: the background colour, or a gradient from the
// horizon (the background colour) to the zenith colour.
vec3 sdf_world(vec3 d) {
    return F.sky.w > 0.5 ? mix(F.world.rgb, F.sky.rgb, clamp(d.z, 0.0, 1.0)) : F.world.rgb;
}

// Microfacet specular (GGX distribution, Smith-Schlick masking, Schlick Fresnel) times n.l.
vec3 sdf_specular(vec3 n, vec3 v, vec3 l, float roughness, vec3 f0) {
    vec3 h = sdf_half(v, l);
    float a = max(roughness * roughness, 1e-3);
    float a2 = a * a;
    float nh = max(dot(n, h), 0.0);
    float nv = max(dot(n, v), 1e-4);
    float nl = max(dot(n, l), 0.0);
    float denom = nh * nh * (a2 - 1.0) + 1.0;
    float distribution = a2 / (SDF_PI * denom * denom);
    float k = a * 0.5;
    float masking = (nv / (nv * (1.0 - k) + k)) * (nl / (nl * (1.0 - k) + k));
    // Schlick's Fresnel; below 2% reflectance no real material exists, so the grazing rise
    // fades out with f0 and Specular 0 means no specular at all (as in Blender).
    float grazing = clamp(50.0 * max(f0.r, max(f0.g, f0.b)), 0.0, 1.0);
    // (sdf_schlick clamps: where v = l, v.h rounds above 1, and pow() of a negative is NaN)
    vec3 fresnel = sdf_schlick(f0, grazing, dot(v, h));
    return distribution * masking * fresnel / (4.0 * nv);
}

#define SDF_LIGHT_ROWS 5  // frame.LIGHT_ROWS

// A direction in the cone of half-angle acos(cos_max) around axis, uniform over its solid
// angle 2 pi (1 - cos_max); one_minus = 1 - cos_max, passed in to keep small cones exact.
vec3 sdf_sample_cone(vec3 axis, float one_minus, vec2 u) {
    float c = 1.0 - u.x * one_minus;
    float s = sqrt(max(1.0 - c * c, 0.0));
    float phi = 2.0 * SDF_PI * u.y;
    vec3 t = normalize(abs(axis.z) < 0.9 ? cross(axis, vec3(0.0, 0.0, 1.0)) : cross(axis, vec3(1.0, 0.0, 0.0)));
    vec3 b = cross(axis, t);
    return normalize(t * (s * cos(phi)) + b * (s * sin(phi)) + axis * c);
}

// 1 - cos of the half-angle a sphere of radius r subtends at distance d (> r), exact for
// small spheres (where 1 - cos loses its digits).
float sdf_cone_of_sphere(float r, float d) {
    float sin2 = r * r / (d * d);
    return sin2 / (1.0 + sqrt(max(1.0 - sin2, 0.0)));
}

float sdf_spot_falloff(int i, vec3 from_light) {
    vec4 c = F.light[SDF_LIGHT_ROWS * i + 2];
    return smoothstep(c.w, c.w + F.light[SDF_LIGHT_ROWS * i + 3].x, dot(from_light, c.xyz));
}

// An area light's extent: its centre, half sides along axes x and y (scaled in), its normal
// (where it shines), area and shape (true: a disk or ellipse).
void sdf_area_of(int i, out vec3 centre, out vec3 x, out vec3 y, out vec3 normal, out float area,
                 out bool round) {
    vec4 d = F.light[SDF_LIGHT_ROWS * i + 3];
    normal = F.light[SDF_LIGHT_ROWS * i + 2].xyz;
    vec3 axis = F.light[SDF_LIGHT_ROWS * i + 4].xyz;
    centre = F.light[SDF_LIGHT_ROWS * i].xyz;
    x = axis * d.y;
    y = cross(normal, axis) * d.z;
    round = d.w > 0.5;
    area = (round ? SDF_PI : 4.0) * max(d.y * d.z, 1e-12);
}

// Light sampling for the path tracer: a direction l from p towards light i, how far the light
// is along it, and the light's radiance over the density of l (0 density: a point or a
// direction, which only light sampling can find).
vec3 sdf_sample_light(int i, vec3 p, vec2 u, out vec3 l, out float dist, out float pdf) {
    vec4 a = F.light[SDF_LIGHT_ROWS * i];
    vec4 b = F.light[SDF_LIGHT_ROWS * i + 1];
    int type = int(a.w);
    pdf = 0.0;
    if (type == 1) {  // sun: irradiance b.rgb from a cone as wide as the angle b.w
        vec3 axis = -F.light[SDF_LIGHT_ROWS * i + 2].xyz;
        float one_minus = 1.0 - cos(0.5 * b.w);
        dist = F.march.y;
        l = axis;
        if (one_minus > 1e-9) {
            l = sdf_sample_cone(axis, one_minus, u);
            pdf = 1.0 / (2.0 * SDF_PI * one_minus);
        }
        return b.rgb;
    }
    if (type == 3) {  // area: uniform over its extent; radiance P / (pi A) = b.rgb / A
        vec3 centre, x, y, normal;
        float area;
        bool round;
        sdf_area_of(i, centre, x, y, normal, area, round);
        vec2 s = 2.0 * u - 1.0;
        if (round) {
            float r = sqrt(u.x);
            s = r * vec2(cos(2.0 * SDF_PI * u.y), sin(2.0 * SDF_PI * u.y));
        }
        vec3 to_light = centre + x * s.x + y * s.y - p;
        dist = length(to_light);
        l = to_light / max(dist, 1e-9);
        float cosine = -dot(l, normal);
        if (cosine <= 0.0) {
            return vec3(0.0);
        }
        pdf = dist * dist / (area * cosine);
        return b.rgb / area / pdf;
    }
    // point and spot: a sphere of radius b.w of intensity b.rgb; radiance b.rgb / (pi r^2)
    vec3 to_light = a.xyz - p;
    float d = length(to_light);
    vec3 axis = to_light / max(d, 1e-9);
    float falloff = type == 2 ? sdf_spot_falloff(i, -axis) : 1.0;
    float r = b.w;
    if (r <= 0.0 || d <= r * 1.0001) {
        l = axis;
        dist = d;
        return b.rgb * falloff / max(d * d, 1e-8);
    }
    float one_minus = sdf_cone_of_sphere(r, d);
    l = sdf_sample_cone(axis, one_minus, u);
    float along = dot(l, to_light);
    dist = along - sqrt(max(r * r - (d * d - along * along), 0.0));
    pdf = 1.0 / (2.0 * SDF_PI * one_minus);
    return b.rgb * falloff / (SDF_PI * r * r) / pdf;
}

// Multiple importance sampling by the power heuristic (Veach 1997).
float sdf_power_heuristic(float pdf, float other) {
    return pdf * pdf / max(pdf * pdf + other * other, 1e-30);
}

// What a path-traced ray from o along d sees of the lights before t_max (1e30: it left the
// scene, so the sun counts): their radiance, weighted against light sampling's chance of the
// same direction where the ray's own density bsdf_pdf was drawn by a reflection lobe (0:
// the camera or a refraction, which light sampling cannot reach: full weight). A camera ray
// sees only lights visible to the camera (Object > Visibility > Camera, off for lights).
vec3 sdf_light_hits(vec3 o, vec3 d, float t_max, float bsdf_pdf, bool camera) {
    vec3 result = vec3(0.0);
    int count = int(F.shading.w);
    for (int i = 0; i < count; i++) {
        if (camera && F.light[SDF_LIGHT_ROWS * i + 4].w < 0.5) {
            continue;
        }
        vec4 a = F.light[SDF_LIGHT_ROWS * i];
        vec4 b = F.light[SDF_LIGHT_ROWS * i + 1];
        int type = int(a.w);
        vec3 radiance = vec3(0.0);
        float pdf = 0.0;
        if (type == 1) {
            float one_minus = 1.0 - cos(0.5 * b.w);
            vec3 axis = -F.light[SDF_LIGHT_ROWS * i + 2].xyz;
            if (t_max >= 1e30 && one_minus > 1e-9 && 1.0 - dot(d, axis) <= one_minus) {
                pdf = 1.0 / (2.0 * SDF_PI * one_minus);
                radiance = b.rgb * pdf;
            }
        } else if (type == 3) {
            vec3 centre, x, y, normal;
            float area;
            bool round;
            sdf_area_of(i, centre, x, y, normal, area, round);
            float facing = -dot(d, normal);
            float t = facing > 0.0 ? dot(o - centre, normal) / facing : -1.0;
            if (t > 0.0 && t < t_max) {
                vec3 q = o + d * t - centre;
                vec2 s = vec2(dot(q, x) / dot(x, x), dot(q, y) / dot(y, y));
                if (round ? dot(s, s) <= 1.0 : max(abs(s.x), abs(s.y)) <= 1.0) {
                    radiance = b.rgb / area;
                    pdf = t * t / (area * facing);
                }
            }
        } else if (b.w > 0.0) {
            vec3 to_light = a.xyz - o;
            float along = dot(to_light, d);
            float miss2 = dot(to_light, to_light) - along * along;
            float r = b.w;
            float dd = dot(to_light, to_light);
            if (along > 0.0 && miss2 <= r * r && dd > r * r && along - sqrt(r * r - miss2) < t_max) {
                float falloff = type == 2 ? sdf_spot_falloff(i, -normalize(to_light)) : 1.0;
                radiance = b.rgb * falloff / (SDF_PI * r * r);
                pdf = 1.0 / (2.0 * SDF_PI * sdf_cone_of_sphere(r, sqrt(dd)));
            }
        }
        float weight = bsdf_pdf > 0.0 ? sdf_power_heuristic(bsdf_pdf, pdf) : 1.0;
        result += radiance * weight;
    }
    return result;
}

// Radiance leaving p towards v by the lights. Light rows: (position, type), (radiance scale
// rgb, size), (direction, cos outer cone), (cone blend width, half sides, round), (axis x) as
// packed by frame.pack(). Direct (`path` false): every light's centre with a soft shadow, the
// world as ambient light with AO, and the emission; also returns the irradiance-weighted
// visibility of the lights (the Shadow pass) and the ambient occlusion. Path tracing: one
// sample on every light with a hard shadow ray, weighted against the BSDF's sampling (the
// world, emission and bounced light come from the path). One shadow call site for both: the
// compiler inlines the field into each.
vec3 sdf_shade(vec3 p, vec3 n, vec3 v, SdfMaterial m, SdfLobes lobes, bool path, float eps,
               out float shadow, out float ao) {
    vec3 albedo = m.base_color * (1.0 - m.metallic);
    vec3 f0 = mix(vec3(0.08 * m.specular), m.base_color, m.metallic);
    vec3 ro = p + n * (4.0 * eps);
    vec3 result = vec3(0.0);
    float lit = 0.0;
    float reaching = 0.0;
    int count = int(F.shading.w);
    for (int i = 0; i < count; i++) {
        vec4 a = F.light[SDF_LIGHT_ROWS * i];
        vec4 b = F.light[SDF_LIGHT_ROWS * i + 1];
        vec4 c = F.light[SDF_LIGHT_ROWS * i + 2];
        int type = int(a.w);
        vec3 l;
        vec3 irradiance;
        float dist;
        float tan_half = 0.0;
        float light_pdf = 0.0;
        if (path) {
            irradiance = sdf_sample_light(i, p, sdf_random2(), l, dist, light_pdf);
        } else if (type == 1) {  // sun: strength is irradiance; size is the angular diameter
            l = -c.xyz;
            irradiance = b.rgb;
            dist = F.march.y;
            tan_half = tan(0.5 * b.w);
        } else {  // point, spot, area: intensity over distance squared; size is the radius
            vec3 to_light = a.xyz - p;
            dist = length(to_light);
            l = to_light / max(dist, 1e-6);
            irradiance = b.rgb / max(dist * dist, 1e-8);
            tan_half = b.w / max(dist, 1e-6);
            if (type == 2) {
                irradiance *= sdf_spot_falloff(i, -l);
            } else if (type == 3) {  // one-sided area light: Lambertian emitter
                irradiance *= max(dot(-l, c.xyz), 0.0);
            }
        }
        float nl = dot(n, l);
        float strength = max(irradiance.r, max(irradiance.g, irradiance.b));
        if (nl <= 0.0 || strength <= 0.0) {
            continue;
        }
        // Direct: the shadow ray aims at the light's centre and ends where its extent begins
        // (a radius short of it): what lies behind the light (an area light's ceiling) is no
        // occluder, yet the penumbra estimate would count it as one as the ray passed by
        float reach = path || type == 1 ? dist : dist - min(b.w, 0.5 * dist);
        float visible = F.shading.y > 0.5 ? sdf_shadow(ro, l, reach, tan_half, eps) : 1.0;
        if (path) {
            float bsdf_pdf;
            vec3 f = sdf_bsdf_reflect(lobes, n, v, l, bsdf_pdf);
            float weight = light_pdf > 0.0 ? sdf_power_heuristic(light_pdf, bsdf_pdf) : 1.0;
            result += f * irradiance * (visible * weight);
        } else {
            vec3 brdf = albedo / SDF_PI + sdf_specular(n, v, l, m.roughness, f0) / nl;
            result += brdf * irradiance * nl * visible;
        }
        lit += strength * nl * visible;
        reaching += strength * nl;
    }
    shadow = reaching > 0.0 ? lit / reaching : 1.0;
    if (path) {
        ao = 1.0;
        return result;
    }
    ao = F.world.w > 0.0 ? sdf_ambient_occlusion(p, n) : 1.0;
    vec3 ambient = sdf_world(vec3(0.0, 0.0, 0.5 + 0.5 * n.z));
    return result + albedo * ambient * ao + m.emission;
}
