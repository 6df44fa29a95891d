// Primary ray through a full-frame pixel position; mirrors camera.rays() in Python (a pinhole:
// depth of field is the GPU's alone). With an aperture (a perspective camera's Depth of
// Field) the ray starts on a thin lens and passes through the pixel's point on the focal
// plane, so points off that plane blur over a disc whose size the thin-lens formula gives.

// A point on the aperture, uniform over its area: a disc, or a regular polygon of `blades`
// corners on the unit circle, turned by `rotation`; x shrinks by the anamorphic ratio.
vec2 sdf_aperture_point(vec2 u) {
    vec4 a = F.aperture[0];
    int blades = int(a.z);
    vec2 point;
    if (blades < 3) {
        float r = sqrt(u.x);
        point = r * vec2(cos(2.0 * SDF_PI * u.y), sin(2.0 * SDF_PI * u.y));
    } else {  // one of the polygon's triangles around the centre, then a point within it
        float sector = u.x * float(blades);
        float k = floor(sector);
        float s = sqrt(sector - k);
        float step = 2.0 * SDF_PI / float(blades);
        float angle = a.w + k * step;
        vec2 p0 = vec2(cos(angle), sin(angle));
        vec2 p1 = vec2(cos(angle + step), sin(angle + step));
        point = s * mix(p0, p1, u.y);
    }
    return point * vec2(1.0 / max(F.aperture[1].x, 1e-6), 1.0);
}

void sdf_camera_ray(vec2 pixel, out vec3 ro, out vec3 rd, out float t_start, out float t_end,
                    out float depth_per_t) {
    vec2 uv = pixel / F.film.xy;
    vec2 xy = vec2(mix(F.view_plane.x, F.view_plane.y, uv.x), mix(F.view_plane.z, F.view_plane.w, uv.y));
    bool ortho = F.lens.x > 0.5;
    vec3 local_o = ortho ? vec3(xy, 0.0) : vec3(0.0);
    vec3 local_d = ortho ? vec3(0.0, 0.0, -1.0) : vec3(xy, -1.0);
    if (!ortho && F.aperture[0].x > 0.0) {
        local_o = vec3(sdf_aperture_point(sdf_random2()) * F.aperture[0].x, 0.0);
        local_d = local_d * F.aperture[0].y - local_o;  // towards the point in focus
        local_d /= -local_d.z;
    }
    float norm = length(local_d);
    local_d /= norm;
    // a moving camera (motion blur): its rows mixed at the sample's time
    vec4 c0 = mix(F.camera[0], F.camera_end[0], sdf_time);
    vec4 c1 = mix(F.camera[1], F.camera_end[1], sdf_time);
    vec4 c2 = mix(F.camera[2], F.camera_end[2], sdf_time);
    ro = vec3(dot(c0.xyz, local_o), dot(c1.xyz, local_o), dot(c2.xyz, local_o)) + vec3(c0.w, c1.w, c2.w);
    rd = normalize(vec3(dot(c0.xyz, local_d), dot(c1.xyz, local_d), dot(c2.xyz, local_d)));
    depth_per_t = 1.0 / norm;
    t_start = F.lens.y * norm;
    t_end = min(F.lens.z * norm, F.march.y);
}
