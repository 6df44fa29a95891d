// One pixel: the primary ray, then mirror bounces. Writes the Combined colour (premultiplied
// alpha), the first hit's normal, and (depth, steps, material index, hit) for the passes.
void main() {
    vec2 pixel = gl_FragCoord.xy + tile_offset;
    if (F.probe[0].w > 0.5) {
        out_color = sdf_probe(pixel);
        out_normal = vec4(0.0);
        out_aux = vec4(0.0);
        return;
    }
    vec3 ro, rd;
    float t_start, t_end, depth_per_t;
    sdf_camera_ray(pixel, ro, rd, t_start, t_end, depth_per_t);

    vec3 radiance = vec3(0.0);
    vec3 throughput = vec3(1.0);
    float alpha = 1.0;
    vec4 aux = vec4(SDF_MISS_DEPTH, 0.0, 0.0, 0.0);
    vec3 first_normal = vec3(0.0);
    int bounces = int(F.shading.x);
    for (int bounce = 0; bounce <= bounces; bounce++) {
        SdfHit h = sdf_march(ro, rd, t_start, t_end);
        if (bounce == 0) {
            aux.y = float(h.steps);
        }
        if (!h.hit) {
            if (bounce == 0 && F.shading.z > 0.5) {
                alpha = 0.0;  // Film > Transparent: the background stays empty
            } else {
                radiance += throughput * F.world.rgb;
            }
            break;
        }
        vec3 p = ro + rd * h.t;
        float eps = max(F.march.z * h.t, 1e-6);
        vec3 n = sdf_normal(p, eps);
        SdfSurface surface = sdf_surface(p);
        SdfMaterial m = surface.material;
        int id = surface.id;
        if (bounce == 0) {
            aux = vec4(h.t * depth_per_t, aux.y, float(id), 1.0);
            first_normal = n;
        }
        radiance += throughput * (1.0 - m.reflectivity) * sdf_shade(p, n, -rd, m, eps);
        if (m.reflectivity <= 0.0) {
            break;
        }
        throughput *= m.reflectivity * mix(vec3(1.0), m.base_color, m.metallic);
        if (bounce == bounces) {
            radiance += throughput * F.world.rgb;  // out of bounces: the world stands in
            break;
        }
        rd = reflect(rd, n);
        ro = p + n * (4.0 * eps);
        t_start = 0.0;
        t_end = F.march.y;
    }
    out_color = vec4(radiance * alpha, alpha);
    out_normal = vec4(first_normal, 0.0);
    out_aux = aux;
}
