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
            float y = h * h / (2.0 * previous);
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
        occlusion += weight * max(h - sdf_map_within(p + n * h, 2.0 * reach), 0.0) / max(reach, 1e-6);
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
    vec3 h = normalize(v + l);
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
    vec3 fresnel = f0 + (grazing - f0) * pow(1.0 - max(dot(v, h), 0.0), 5.0);
    return distribution * masking * fresnel / (4.0 * nv);
}

// Radiance leaving p towards v. Light rows: (position, type), (radiance scale rgb, size),
// (direction, cos outer cone), (cone blend width) as packed by frame.pack(). Also returns the
// irradiance-weighted visibility of the lights (the Shadow pass) and the ambient occlusion.
vec3 sdf_shade(vec3 p, vec3 n, vec3 v, SdfMaterial m, float eps, out float shadow, out float ao) {
    vec3 albedo = m.base_color * (1.0 - m.metallic);
    vec3 f0 = mix(vec3(0.08 * m.specular), m.base_color, m.metallic);
    vec3 ro = p + n * (4.0 * eps);
    vec3 result = vec3(0.0);
    float lit = 0.0;
    float reaching = 0.0;
    int count = int(F.shading.w);
    for (int i = 0; i < count; i++) {
        vec4 a = F.light[4 * i];
        vec4 b = F.light[4 * i + 1];
        vec4 c = F.light[4 * i + 2];
        int type = int(a.w);
        vec3 l;
        vec3 irradiance;
        float dist;
        float tan_half;
        if (type == 1) {  // sun: strength is irradiance; size is the angular diameter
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
                float cos_angle = dot(-l, c.xyz);
                irradiance *= smoothstep(c.w, c.w + F.light[4 * i + 3].x, cos_angle);
            } else if (type == 3) {  // one-sided area light: Lambertian emitter
                irradiance *= max(dot(-l, c.xyz), 0.0);
            }
        }
        float nl = dot(n, l);
        float strength = max(irradiance.r, max(irradiance.g, irradiance.b));
        if (nl <= 0.0 || strength <= 0.0) {
            continue;
        }
        float visible = F.shading.y > 0.5 ? sdf_shadow(ro, l, dist, tan_half, eps) : 1.0;
        vec3 brdf = albedo / SDF_PI + sdf_specular(n, v, l, m.roughness, f0) / nl;
        result += brdf * irradiance * nl * visible;
        lit += strength * nl * visible;
        reaching += strength * nl;
    }
    shadow = reaching > 0.0 ? lit / reaching : 1.0;
    ao = F.world.w > 0.0 ? sdf_ambient_occlusion(p, n) : 1.0;
    vec3 ambient = sdf_world(vec3(0.0, 0.0, 0.5 + 0.5 * n.z));
    return result + albedo * ambient * ao + m.emission;
}
