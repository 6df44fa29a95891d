// Types and constants shared by the generated scene functions and the tracer stages.
//
// Every stage follows Blender's cross-backend rules, since its Metal backend compiles this
// GLSL as C++ (Metal Shading Language) inside a class (tools/shader_check.py enforces them):
// - a struct built by a constructor call `T(a, b)` declares METAL_CONSTRUCTOR_n(T, type, member,
//   ...) for all n of its members, last in the struct and without a semicolon (n <= 4: Blender
//   4.5 defines no more; stubs on OpenGL and Vulkan); a larger struct is built member by member
//   by a function (sdf_material below);
// - no array constructors `T[n](...)` and no whole-array assignment: elements one by one;
// - no implicit int/float conversions (C++ and GLSL ES resolve overloads differently).
#define SDF_PI 3.14159265358979
#define SDF_MISS_DEPTH 1e10

struct SdfMaterial {
    vec3 base_color;
    float metallic;
    float roughness;
    float specular;
    float reflectivity;
    float transmission;
    float ior;
    vec3 emission;  // radiance, W/(sr m^2)
};

// SdfMaterial's constructor: eight members are more than METAL_CONSTRUCTOR_4 takes.
SdfMaterial sdf_material(vec3 base_color, float metallic, float roughness, float specular,
                         float reflectivity, float transmission, float ior, vec3 emission) {
    SdfMaterial m;
    m.base_color = base_color;
    m.metallic = metallic;
    m.roughness = roughness;
    m.specular = specular;
    m.reflectivity = reflectivity;
    m.transmission = transmission;
    m.ior = ior;
    m.emission = emission;
    return m;
}

// A surface: its material, blended where smooth operations meet, and the index of the
// dominant Material node (0: none) for the material index pass.
struct SdfSurface {
    SdfMaterial material;
    int id;
    METAL_CONSTRUCTOR_2(SdfSurface, SdfMaterial, material, int, id)
};

// The surface of bodies under no Material node; evaluate.DEFAULT_MATERIAL is its twin.
SdfMaterial sdf_default_material() {
    return sdf_material(vec3(0.8), 0.0, 0.5, 0.5, 0.0, 0.0, 1.5, vec3(0.0));
}

// The material pass sums its Materials by weight (codegen._Emitter.materialize).
SdfMaterial sdf_scaled_material(SdfMaterial a, float w) {
    return sdf_material(a.base_color * w, a.metallic * w, a.roughness * w, a.specular * w,
                        a.reflectivity * w, a.transmission * w, a.ior * w, a.emission * w);
}
SdfMaterial sdf_add_material(SdfMaterial a, SdfMaterial b, float w) {
    return sdf_material(a.base_color + b.base_color * w, a.metallic + b.metallic * w,
                        a.roughness + b.roughness * w, a.specular + b.specular * w,
                        a.reflectivity + b.reflectivity * w, a.transmission + b.transmission * w,
                        a.ior + b.ior * w, a.emission + b.emission * w);
}

struct SdfHit {
    float t;
    int steps;
    bool hit;
    float radius;  // the last distance bound: at a hit, how far the surface may be at most
    METAL_CONSTRUCTOR_4(SdfHit, float, t, int, steps, bool, hit, float, radius)
};

// The data texture (joins.py): rows of vec4, 1 << SDF_DATA_SHIFT to a texel row. It holds the groups'
// grids, candidate lists and instance values, and the parameter block's rows too (first), so a
// block too large for a uniform buffer is read from here instead (SDF_PARAMS_IN_DATA).
#define SDF_DATA_SHIFT 10  // codegen.DATA_WIDTH = 1 << this
vec4 sdf_data(int i) {
    return texelFetch(sdf_data_tex, ivec2(i & ((1 << SDF_DATA_SHIFT) - 1), i >> SDF_DATA_SHIFT), 0);
}

// The parameter block's slots, as SDF_P(i). On a CPU rasterizer (llvmpipe) main() first copies
// the block into a private array: reading the block inside the tracing loops made the demo
// scene three times slower there (measured), where a GPU reads its constant cache as fast.
// With motion blur (SDF_MOTION) block Q holds the values at the shutter's close and P at its
// open (a block read from the data texture: the close's rows follow the open's there): each
// sample reads them mixed at its own time, so everything a value moves blurs.
float sdf_time = 0.0;  // the sample's time within the shutter, 0 to 1
// A value at the sample's time: exactly the value where it holds still (why: an index or a
// count mixed with itself can come out a hair below it, and int() would take the one before)
vec4 sdf_mixed(vec4 opened, vec4 closed) {
    return mix(opened, closed, vec4(notEqual(opened, closed)) * sdf_time);
}
// The pixel cone's angle per unit of distance (radians) of the ray being traced: the frame's
// for perspective cameras, each ray's own for panoramas (set by camera.glsl; 0 in the probe)
float sdf_cone = 0.0;
// The LOD operator's p is packed for the frame's widest pixel (F.film.z): a ray whose pixel is
// narrower (in a panorama) filters by its own share of it. Per ray, so the field each ray
// marches keeps its Lipschitz bound, and the boxes packed for the widest stay conservative.
// Coverage tracing (main.glsl) decides what covers a pixel on the exact surface, which the
// LOD operator would have thickened by about a pixel: it evaluates with `sdf_exact` set.
bool sdf_exact = false;
float sdf_lod_share() {
    float share = sdf_cone > 0.0 && F.film.z > 0.0 ? min(sdf_cone / F.film.z, 1.0) : 1.0;
    return sdf_exact ? 0.0 : share;
}
#if defined(SDF_PARAMS_IN_DATA) && defined(SDF_MOTION)
#define SDF_P(i) sdf_mixed(sdf_data(i), sdf_data((i) + SDF_BLOCK_ROWS))
#elif defined(SDF_PARAMS_IN_DATA)
#define SDF_P(i) sdf_data(i)
#elif defined(SDF_LOCAL_PARAMS)
vec4 sdf_p[SDF_N_SLOTS];
#define SDF_P(i) sdf_p[i]
#elif defined(SDF_MOTION)
#define SDF_P(i) sdf_mixed(P.v[i], Q.v[i])
#else
#define SDF_P(i) P.v[i]
#endif

// A slot whose index is known only at run time (the material pass's one Material call reads
// each Material's values from its slot): it reads the block itself, since on llvmpipe
// indexing the private copy at run time moves all of it to memory (measured: the demo's
// compile and first draw 1.3 -> 7.4 s).
#if defined(SDF_PARAMS_IN_DATA)
#define SDF_PV(i) SDF_P(i)
#elif defined(SDF_MOTION)
#define SDF_PV(i) sdf_mixed(P.v[i], Q.v[i])
#else
#define SDF_PV(i) P.v[i]
#endif

// A group instance's value row (joins.pack_group): with motion blur mixed with its row at the
// shutter's close, `delta` rows on (the group header's h0.x).
#ifdef SDF_MOTION
#define SDF_DM(i, delta) sdf_mixed(sdf_data(i), sdf_data((i) + int(delta)))
#else
#define SDF_DM(i, delta) sdf_data(i)
#endif

// Bounding boxes (bounds.py). The slack is how close to the true field a caller needs values
// (the hit threshold, a soft shadow's penumbra, the AO reach), in the root's distance units:
// a subtree farther than that from its box returns its bound instead of being evaluated.
// Callers set it before sdf_map (sdf_map_within); 1e30 evaluates everything.
float sdf_slack = 1e30;

// Where a Blender material is shaded (its Geometry, Fresnel and Layer Weight nodes): the
// normal facing the ray, the direction back along it, and whether the ray arrives from inside
// a body. Whoever shades sets them before sdf_surface where a graph reads them
// (SDF_SHADING_CONTEXT); the probe shades as Cycles bakes, seen along the normal.
vec3 sdf_shading_normal = vec3(0.0, 0.0, 1.0);
vec3 sdf_shading_incoming = vec3(0.0, 0.0, 1.0);
float sdf_shading_backfacing = 0.0;
// How much of the pixel's footprint Image Textures average from their mip levels: for camera
// rays (whose neighbours in the 2 x 2 pixel quad give the footprint) under Filter Textures,
// each of n samples its 1 / sqrt(n) share (the samples cover the rest); 0: other rays and the
// probe, which read the texels as Cycles does.
float sdf_texture_footprint = 0.0;
// Path tracing: a uniform number in [0, 1) by which each Mix Shader takes one of its two
// shaders, the second with probability Fac (an unbiased estimate of the mixture, whatever the
// two are: a glass and a diffuse); it is rescaled to [0, 1) again for the mixes inside the one
// taken. < 0 (the Direct integrator, the probe): Mix Shader blends the shaders' values.
float sdf_closure_sample = -1.0;
// Image Texture reads so far: the quad's pixels read their footprint from each other only
// where they agree on it (all four reading the same texture at once; a derivative across a
// pixel that took another path, such as one the adaptive pass left out, is meaningless).
int sdf_texture_reads = 0;

// c times the distance to the box: a smaller valid field value outside it. lo.w is c.
float sdf_bound(vec3 p, vec4 lo, vec4 hi) {
    vec3 q = max(lo.xyz - p, p - hi.xyz);
    return lo.w * (length(max(q, 0.0)) + min(max(q.x, max(q.y, q.z)), 0.0));
}

// Copy `copy` of a repetition's neighbour cells, numbered over the repeating axes only (`on`:
// 1.0 where an axis repeats): 0 or 1 cell along each. An axis that does not repeat has one
// cell, so 2^(repeating axes) copies cover the neighbourhood (ops/_np.copy_bits is its twin).
vec3 sdf_copy_bits(int copy, vec3 on) {
    float x = on.x * float(copy & 1);
    int k = copy >> int(on.x);
    float y = on.y * float(k & 1);
    k = k >> int(on.y);
    return vec3(x, y, on.z * float(k & 1));
}

// Far enough that the bound may stand in: beyond the slack plus the margin (hi.w) that blends
// above the subtree could pull its surface out; s.x converts to the root's units.
bool sdf_far(float bound, vec4 hi, vec4 s) {
    return bound * s.x > sdf_slack + hi.w;
}
