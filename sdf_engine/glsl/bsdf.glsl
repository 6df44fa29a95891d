// The path tracer's surface model, a subset of the Principled BSDF: Lambert diffuse, GGX glossy
// reflection (Walter et al. 2007, "Microfacet models for refraction through rough surfaces")
// and GGX transmission. Metallic mixes towards a conductor tinted by the base colour;
// Transmission mixes the dielectric's diffuse base towards glass of the material's IOR.
// Directions point away from the surface; n faces the viewer v.

struct SdfLobes {
    vec3 diffuse;     // Lambert albedo
    vec3 f0;          // Schlick's reflectance at normal incidence of the opaque part
    float grazing;    // Schlick's reflectance at grazing incidence (0 where Specular is 0)
    float alpha;      // GGX width: roughness squared
    float glass;      // share of glass (transmission of the non-metallic part)
    float eta;        // IOR across the surface in the ray's direction (inside / outside)
    vec3 tint;        // the transmitted colour
    vec3 pick;        // the chance to sample diffuse, glossy, transmission
};

float sdf_luminance(vec3 c) {
    return dot(c, vec3(0.2126, 0.7152, 0.0722));
}

// Fresnel reflectance of a dielectric (unpolarised), cos_i on the incident side, eta = n_t / n_i.
float sdf_fresnel_dielectric(float cos_i, float eta) {
    float sin_t2 = (1.0 - cos_i * cos_i) / (eta * eta);
    if (sin_t2 >= 1.0) {
        return 1.0;  // total internal reflection
    }
    float cos_t = sqrt(1.0 - sin_t2);
    float rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    float rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

// The half vector of v and l. why not normalize(): v + l is 0 where the two oppose, and
// normalize(0) is NaN, which would poison the pixel (Direct's sdf_specular reads it too).
vec3 sdf_half(vec3 v, vec3 l) {
    return (v + l) * inversesqrt(max(dot(v + l, v + l), 1e-30));
}

vec3 sdf_schlick(vec3 f0, float grazing, float cosine) {
    return f0 + (grazing - f0) * pow(1.0 - clamp(cosine, 0.0, 1.0), 5.0);
}

// The lobes' reflectance towards m (the microfacet normal; n for the diffuse's share).
vec3 sdf_lobe_fresnel(SdfLobes b, float cos_vm) {
    float glass = sdf_fresnel_dielectric(cos_vm, b.eta);
    return mix(sdf_schlick(b.f0, b.grazing, cos_vm), vec3(glass), b.glass);
}

// The share of light the opaque part's glossy lobe reflects towards v, over all directions
// (its directional albedo): Karis' fit of the split-sum integral for GGX and Schlick's
// Fresnel ("Physically based shading on mobile", 2014), f0 times a scale plus the grazing
// reflectance times a bias. The diffuse base gets what it leaves, as Principled BSDF's layers.
vec3 sdf_glossy_albedo(vec3 f0, float grazing, float roughness, float cos_nv) {
    vec4 r = roughness * vec4(-1.0, -0.0275, -0.572, 0.022) + vec4(1.0, 0.0425, 1.04, -0.04);
    float a = min(r.x * r.x, exp2(-9.28 * cos_nv)) * r.x + r.y;
    vec2 scale_bias = vec2(-1.04, 1.04) * a + r.zw;
    return clamp(f0 * scale_bias.x + grazing * scale_bias.y, 0.0, 1.0);
}

SdfLobes sdf_lobes(SdfMaterial m, float cos_nv, bool inside) {
    SdfLobes b;
    float dielectric = 1.0 - m.metallic;
    float eta = max(m.ior, 1.0001);
    // Specular is Blender's Specular IOR Level: 0.5 is the IOR's own reflectance
    float r0 = (eta - 1.0) / (eta + 1.0);
    vec3 f0_dielectric = vec3(r0 * r0 * 2.0 * m.specular);
    b.f0 = mix(f0_dielectric, m.base_color, m.metallic);
    b.grazing = clamp(50.0 * max(b.f0.r, max(b.f0.g, b.f0.b)), 0.0, 1.0);
    b.alpha = max(m.roughness * m.roughness, 1e-3);
    b.glass = dielectric * m.transmission;
    b.eta = inside ? 1.0 / eta : eta;
    b.tint = m.base_color;
    vec3 opaque = sdf_glossy_albedo(b.f0, b.grazing, m.roughness, cos_nv);
    float glass = sdf_fresnel_dielectric(cos_nv, b.eta);
    b.diffuse = m.base_color * dielectric * (1.0 - m.transmission)
              * (1.0 - sdf_glossy_albedo(f0_dielectric, b.grazing, m.roughness, cos_nv));
    float glossy = sdf_luminance(mix(opaque, vec3(glass), b.glass));
    float transmission = b.glass * (1.0 - glass) * sdf_luminance(b.tint);
    vec3 pick = vec3(sdf_luminance(b.diffuse), glossy, transmission);
    float total = pick.x + pick.y + pick.z;
    b.pick = total > 0.0 ? pick / total : vec3(0.0);
    return b;
}

float sdf_ggx(float cos_nm, float alpha) {
    float a2 = alpha * alpha;
    float d = cos_nm * cos_nm * (a2 - 1.0) + 1.0;
    return a2 / (SDF_PI * d * d);
}

// Smith's masking of one direction for GGX.
float sdf_smith(float cos_n, float alpha) {
    float c = abs(cos_n);
    return 2.0 * c / (c + sqrt(alpha * alpha + (1.0 - alpha * alpha) * c * c));
}

// A GGX microfacet normal, sampled with density D(m) (n.m), around n.
vec3 sdf_sample_ggx(vec3 n, float alpha, vec2 u) {
    float cos2 = (1.0 - u.x) / (1.0 + (alpha * alpha - 1.0) * u.x);
    float c = sqrt(cos2);
    float s = sqrt(max(1.0 - cos2, 0.0));
    float phi = 2.0 * SDF_PI * u.y;
    vec3 t = normalize(abs(n.z) < 0.9 ? cross(n, vec3(0.0, 0.0, 1.0)) : cross(n, vec3(1.0, 0.0, 0.0)));
    vec3 b = cross(n, t);
    return normalize(t * (s * cos(phi)) + b * (s * sin(phi)) + n * c);
}

vec3 sdf_sample_cosine(vec3 n, vec2 u) {
    float r = sqrt(u.x);
    float phi = 2.0 * SDF_PI * u.y;
    vec3 t = normalize(abs(n.z) < 0.9 ? cross(n, vec3(0.0, 0.0, 1.0)) : cross(n, vec3(1.0, 0.0, 0.0)));
    vec3 b = cross(n, t);
    return normalize(t * (r * cos(phi)) + b * (r * sin(phi)) + n * sqrt(max(1.0 - u.x, 0.0)));
}

// The reflection lobes at l (the ones light sampling can reach): f cos, and the density with
// which sdf_sample_bsdf picks l (for multiple importance sampling).
vec3 sdf_bsdf_reflect(SdfLobes b, vec3 n, vec3 v, vec3 l, out float pdf) {
    float nl = dot(n, l);
    float nv = max(dot(n, v), 1e-4);
    pdf = 0.0;
    if (nl <= 0.0) {
        return vec3(0.0);
    }
    vec3 h = sdf_half(v, l);
    float nh = max(dot(n, h), 0.0);
    float vh = max(dot(v, h), 1e-4);
    float d = sdf_ggx(nh, b.alpha);
    vec3 glossy = d * sdf_smith(nv, b.alpha) * sdf_smith(nl, b.alpha) * sdf_lobe_fresnel(b, vh) / (4.0 * nv);
    pdf = b.pick.x * nl / SDF_PI + b.pick.y * d * nh / (4.0 * vh);
    return b.diffuse * (nl / SDF_PI) + glossy;
}

// Samples a direction: the weight f cos / density of the lobe picked, that density over the
// reflection lobes (sdf_bsdf_reflect's, for MIS; 0 after transmission, which light sampling
// never reaches) and which lobe (0 diffuse, 1 glossy, 2 transmission; -1: none).
vec3 sdf_sample_bsdf(SdfLobes b, vec3 n, vec3 v, vec3 u, out vec3 l, out float pdf, out int lobe) {
    pdf = 0.0;
    lobe = -1;
    l = n;
    float nv = max(dot(n, v), 1e-4);
    if (u.z < b.pick.x) {
        lobe = 0;
        l = sdf_sample_cosine(n, u.xy);
        sdf_bsdf_reflect(b, n, v, l, pdf);
        return b.diffuse / b.pick.x;
    }
    vec3 m = sdf_sample_ggx(n, b.alpha, u.xy);
    float vm = dot(v, m);
    if (vm <= 0.0) {
        return vec3(0.0);
    }
    float nm = max(dot(n, m), 1e-4);
    if (u.z < b.pick.x + b.pick.y) {
        lobe = 1;
        l = reflect(-v, m);
        float nl = dot(n, l);
        if (nl <= 0.0) {
            return vec3(0.0);
        }
        sdf_bsdf_reflect(b, n, v, l, pdf);
        vec3 weight = sdf_lobe_fresnel(b, vm) * sdf_smith(nv, b.alpha) * sdf_smith(nl, b.alpha) * vm / (nv * nm);
        return weight / b.pick.y;
    }
    if (b.pick.z <= 0.0) {
        return vec3(0.0);
    }
    lobe = 2;
    l = refract(-v, m, 1.0 / b.eta);
    float nl = dot(n, l);
    if (dot(l, l) == 0.0 || nl >= 0.0) {
        return vec3(0.0);  // total internal reflection: the glossy lobe's share
    }
    float transmitted = b.glass * (1.0 - sdf_fresnel_dielectric(vm, b.eta));
    float weight = transmitted * sdf_smith(nv, b.alpha) * sdf_smith(nl, b.alpha) * vm / (nv * nm);
    return b.tint * weight / b.pick.z;
}
