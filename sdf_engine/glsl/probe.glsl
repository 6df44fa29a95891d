#ifdef SDF_PROBE
// Debug output "field slices": distance, material index and base colour (red) at a grid point,
// instead of a picture. Mirrors frame.probe_points() in Python; tests compare it with numpy.
vec4 sdf_probe(vec2 pixel) {
    vec3 lo = F.probe[0].xyz;
    vec3 hi = F.probe[1].xyz;
    float slices = F.probe[1].w;
    float ny = floor(F.film.y / slices);
    float row = floor(pixel.y);
    float band = min(floor(row / ny), slices - 1.0);
    vec3 q = vec3(pixel.x / F.film.x, (mod(row, ny) + 0.5) / ny, (band + 0.5) / slices);
    vec3 p = lo + q * (hi - lo);
    sdf_slack = F.probe[0].w;
    SdfSurface surface = sdf_surface(p);
    return vec4(sdf_map(p), float(surface.id), surface.material.base_color.r, 1.0);
}
#endif
