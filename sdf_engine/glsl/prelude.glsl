// Types and constants shared by the generated scene functions and the tracer stages.
#define SDF_PI 3.14159265358979
#define SDF_MISS_DEPTH 1e10

struct SdfMaterial {
    vec3 base_color;
    float metallic;
    float roughness;
    float reflectivity;
};

struct SdfHit {
    float t;
    int steps;
    bool hit;
};
