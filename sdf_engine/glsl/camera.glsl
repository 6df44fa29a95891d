// Primary ray through a full-frame pixel position; mirrors camera.rays() in Python.
void sdf_camera_ray(vec2 pixel, out vec3 ro, out vec3 rd, out float t_start, out float t_end,
                    out float depth_per_t) {
    vec2 uv = pixel / F.film.xy;
    vec2 xy = vec2(mix(F.view_plane.x, F.view_plane.y, uv.x), mix(F.view_plane.z, F.view_plane.w, uv.y));
    bool ortho = F.lens.x > 0.5;
    vec3 local_o = ortho ? vec3(xy, 0.0) : vec3(0.0);
    vec3 local_d = ortho ? vec3(0.0, 0.0, -1.0) : vec3(xy, -1.0);
    float norm = length(local_d);
    local_d /= norm;
    ro = vec3(dot(F.camera[0].xyz, local_o), dot(F.camera[1].xyz, local_o), dot(F.camera[2].xyz, local_o))
       + vec3(F.camera[0].w, F.camera[1].w, F.camera[2].w);
    rd = vec3(dot(F.camera[0].xyz, local_d), dot(F.camera[1].xyz, local_d), dot(F.camera[2].xyz, local_d));
    depth_per_t = 1.0 / norm;
    t_start = F.lens.y * norm;
    t_end = min(F.lens.z * norm, F.march.y);
}
