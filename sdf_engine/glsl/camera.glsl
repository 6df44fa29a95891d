// Primary ray through a full-frame pixel position; mirrors camera.rays() in Python (a pinhole:
// depth of field is the GPU's alone). Panoramic cameras map the view plane to directions as
// Cycles' panorama types do (camera.panorama_directions). With an aperture (a perspective camera's Depth of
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

// A panoramic camera's direction (camera space: -Z ahead) of the view plane point `xy`, or
// zero where its mapping has none (outside a fisheye's field of view or a mirror ball's disc).
vec3 sdf_panorama_direction(vec2 xy) {
    int kind = int(F.lens.x);
    vec4 a = F.panorama[0];  // field of view, equisolid lens, cylinder radius, k0
    if (kind == 2) {  // equirectangular: longitude, latitude
        return vec3(sin(xy.x) * cos(xy.y), sin(xy.y), -cos(xy.x) * cos(xy.y));
    }
    if (kind == 8) {  // central cylindrical: angle around the axis, height on the cylinder
        return normalize(vec3(sin(xy.x), xy.y / a.z, -cos(xy.x)));
    }
    if (kind == 3) {  // equiangular cube face: 45 degrees at the edges
        return normalize(vec3(tan(xy * (0.25 * SDF_PI)), -1.0));
    }
    float r = length(xy);
    float theta;
    if (kind == 4) {  // mirror ball: the normal at asin(r) reflects the view at twice it
        theta = r <= 1.0 ? 2.0 * asin(r) : -1.0;
    } else if (kind == 5) {  // equidistant
        theta = r <= 1.0 ? r * 0.5 * a.x : -1.0;
    } else if (kind == 6) {  // equisolid: r = 2 f sin(theta / 2)
        float s = r / (2.0 * a.y);
        theta = s <= 1.0 ? 2.0 * asin(s) : -1.0;
    } else {  // lens polynomial, r in mm
        vec4 k = F.panorama[1];
        theta = -(a.w + r * (k.x + r * (k.y + r * (k.z + r * k.w))));
    }
    if (theta < 0.0 || (kind >= 6 && theta > 0.5 * a.x)) {
        return vec3(0.0);
    }
    vec2 around = r > 0.0 ? xy / r : vec2(1.0, 0.0);
    return vec3(sin(theta) * around, -cos(theta));
}

// How far apart (radians) the directions of two neighbouring points are; 0 if one has none
float sdf_ray_spread(vec2 a, vec2 b) {
    vec3 u = sdf_panorama_direction(a), v = sdf_panorama_direction(b);
    return dot(u, u) > 0.5 && dot(v, v) > 0.5 ? 2.0 * asin(min(0.5 * length(u - v), 1.0)) : 0.0;
}

// Omnidirectional stereo (a spherical stereo eye, camera.stereo_rays): the ray starts off the
// centre across its own direction, less towards the poles, and aims where the centre ray
// meets the convergence distance.
void sdf_stereo_ray(inout vec3 ro, inout vec3 rd, vec3 up) {
    vec4 s = F.stereo;
    vec3 side = cross(rd, up);
    float size = length(side);
    side = size > 1e-9 ? side / size : vec3(0.0);
    float elevation = asin(clamp(abs(dot(rd, up)), 0.0, 1.0));
    float fade = s.z < s.w ? clamp((s.w - elevation) / max(s.w - s.z, 1e-6), 0.0, 1.0) : 1.0;
    vec3 moved = ro + side * s.x * fade;
    if (s.y > 0.0) {
        rd = normalize(ro + rd * s.y - moved);
    }
    ro = moved;
}

// -> false where a panorama has no ray (the pixel stays black, as in Cycles)
bool sdf_camera_ray(vec2 pixel, out vec3 ro, out vec3 rd, out float t_start, out float t_end,
                    out float depth_per_t) {
    vec2 uv = pixel / F.film.xy;
    vec2 xy = vec2(mix(F.view_plane.x, F.view_plane.y, uv.x), mix(F.view_plane.z, F.view_plane.w, uv.y));
    // a moving camera (motion blur): its rows mixed at the sample's time
    vec4 c0 = mix(F.camera[0], F.camera_end[0], sdf_time);
    vec4 c1 = mix(F.camera[1], F.camera_end[1], sdf_time);
    vec4 c2 = mix(F.camera[2], F.camera_end[2], sdf_time);
    vec3 origin = vec3(c0.w, c1.w, c2.w);
    if (F.lens.x > 1.5) {  // panoramic
        vec3 local_d = sdf_panorama_direction(xy);
        vec3 local_o = vec3(0.0);
        if (F.aperture[0].x > 0.0 && dot(local_d, local_d) > 0.5) {
            // depth of field: a thin lens facing the ray, in focus at the focus distance on it
            vec3 across = normalize(cross(abs(local_d.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0), local_d));
            vec2 a = sdf_aperture_point(sdf_random2()) * F.aperture[0].x;
            local_o = a.x * across + a.y * cross(local_d, across);
            local_d = normalize(local_d * F.aperture[0].y - local_o);
        }
        ro = origin + vec3(dot(c0.xyz, local_o), dot(c1.xyz, local_o), dot(c2.xyz, local_o));
        rd = vec3(dot(c0.xyz, local_d), dot(c1.xyz, local_d), dot(c2.xyz, local_d));
        // the pixel's own cone: its neighbours' directions half a pixel away on each axis
        vec2 half_pixel = 0.5 * vec2(F.view_plane.y - F.view_plane.x, F.view_plane.w - F.view_plane.z) / F.film.xy;
        float across = sdf_ray_spread(xy - vec2(half_pixel.x, 0.0), xy + vec2(half_pixel.x, 0.0));
        float along = sdf_ray_spread(xy - vec2(0.0, half_pixel.y), xy + vec2(0.0, half_pixel.y));
        sdf_cone = max(across, along) > 0.0 ? max(across, along) : F.film.z;
        if (F.stereo.x != 0.0 && dot(rd, rd) > 0.5) {
            sdf_stereo_ray(ro, rd, vec3(c0.y, c1.y, c2.y));
        }
        depth_per_t = 1.0;  // a panorama's depth is the distance along the ray
        t_start = F.lens.y;
        t_end = min(F.lens.z, F.march.y);
        return dot(local_d, local_d) > 0.5;
    }
    sdf_cone = F.film.z;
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
    ro = vec3(dot(c0.xyz, local_o), dot(c1.xyz, local_o), dot(c2.xyz, local_o)) + origin;
    rd = normalize(vec3(dot(c0.xyz, local_d), dot(c1.xyz, local_d), dot(c2.xyz, local_d)));
    depth_per_t = 1.0 / norm;
    t_start = F.lens.y * norm;
    t_end = min(F.lens.z * norm, F.march.y);
    return true;
}
