#ifdef SDF_PROBE
#define SDF_PROBE_STEP 0.01
// The field probe draws field values instead of a picture. Its points are a grid ("field
// slices", slices > 0: mirrors frame.probe_points(); tests compare it with numpy) or, with
// slices < 0, the texels of sdf_points, one a pixel (bake.py samples the field that way, with
// the very code that renders). Out: distance, material index and base red; the unit gradient
// (where F.probe[1].y > 0, by differences of F.probe[1].x); the base colour.
void sdf_probe(vec2 pixel, out vec4 field, out vec4 gradient, out vec4 color) {
    vec3 lo = F.probe[0].xyz;
    vec3 hi = F.probe[1].xyz;
    float slices = F.probe[1].w;
    vec3 p;
    if (slices < 0.0) {
        p = texelFetch(sdf_points, ivec2(pixel), 0).xyz;
    } else {
        float ny = floor(F.film.y / slices);
        float row = floor(pixel.y);
        float band = min(floor(row / ny), slices - 1.0);
        vec3 q = vec3(pixel.x / F.film.x, (mod(row, ny) + 0.5) / ny, (band + 0.5) / slices);
        p = lo + q * (hi - lo);
    }
#ifdef SDF_SHADING_CONTEXT
    // a Blender material that reads the normal: the field's, by differences as wide as the
    // bake asks for, else SDF_PROBE_STEP (evaluate.py's twin takes the same), as exact as the
    // probe's distance, seen along it
    float step = slices < 0.0 && hi.y > 0.0 ? hi.x : SDF_PROBE_STEP;
    sdf_shading_normal = sdf_normal_within(p, step, F.probe[0].w);
    sdf_shading_incoming = sdf_shading_normal;
#endif
    sdf_slack = F.probe[0].w;
    SdfSurface surface = sdf_surface(p);
    field = vec4(sdf_map(p), float(surface.id), surface.material.base_color.r, 1.0);
    gradient = vec4(0.0);
    if (slices < 0.0 && hi.y > 0.0) {
        gradient = vec4(sdf_normal(p, hi.x), 0.0);
    }
    color = vec4(surface.material.base_color, 1.0);
}
#endif
