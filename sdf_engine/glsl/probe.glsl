#ifdef SDF_PROBE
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
