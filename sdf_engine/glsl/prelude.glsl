// Types and constants shared by the generated scene functions and the tracer stages.
#define SDF_PI 3.14159265358979
#define SDF_MISS_DEPTH 1e10

struct SdfMaterial {
    vec3 base_color;
    float metallic;
    float roughness;
    float specular;
    float reflectivity;
    vec3 emission;  // radiance, W/(sr m^2)
};

// A surface: its material, blended where smooth operations meet, and the index of the
// dominant Material node (0: none) for the material index pass.
struct SdfSurface {
    SdfMaterial material;
    int id;
};

// The surface of bodies under no Material node; evaluate.DEFAULT_MATERIAL is its twin.
SdfMaterial sdf_default_material() {
    return SdfMaterial(vec3(0.8), 0.0, 0.5, 0.5, 0.0, vec3(0.0));
}

// Blends two surfaces with weight w of the second (smooth unions blend, hard ones pick).
SdfSurface sdf_mix_surface(SdfSurface a, SdfSurface b, float w) {
    SdfMaterial m = SdfMaterial(mix(a.material.base_color, b.material.base_color, w),
                                mix(a.material.metallic, b.material.metallic, w),
                                mix(a.material.roughness, b.material.roughness, w),
                                mix(a.material.specular, b.material.specular, w),
                                mix(a.material.reflectivity, b.material.reflectivity, w),
                                mix(a.material.emission, b.material.emission, w));
    return SdfSurface(m, w > 0.5 ? b.id : a.id);
}

struct SdfHit {
    float t;
    int steps;
    bool hit;
};
