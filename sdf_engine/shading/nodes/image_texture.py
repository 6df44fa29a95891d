"""Image Texture: an image of the pool (shading/images.py) at the node's coordinates, as Cycles
samples it: Closest, Linear or Cubic (a cubic B-spline; Smart is Cubic, as in Cycles' final
renders); Repeat, Extend, Clip or Mirror past the edges; Flat, Box (by the shading normal, its
sides blended over Projection Blend), Sphere or Tube projection. The image is a value (its pool
slot), so another image compiles nothing; the menus are structure. Box reads the world-space
normal (Cycles the object's): the same for a body that is not rotated."""

import math

import numpy as np

from .. import images
from ..images import ASSOCIATED, WIDTH_SHIFT
from ..types import COLOR, FLOAT, UV, VECTOR, In, Menu, Out, glsl_library, shader_node

INTERPOLATIONS = ('Linear', 'Closest', 'Cubic', 'Smart')
PROJECTIONS = ('FLAT', 'BOX', 'SPHERE', 'TUBE')
EXTENSIONS = ('REPEAT', 'EXTEND', 'CLIP', 'MIRROR')

SAMPLING = glsl_library(
    "image_sampling",
    f"""
#define SN_IMAGE_SHIFT {WIDTH_SHIFT}
vec4 sn_image_entry(float slot) {{
    return texelFetch(sdf_image_table, ivec2(int(slot), 0), 0);
}}
// Mip level k of an image: (its first texel, width, height); each level halves the last,
// rounding up, and follows it in the pool.
ivec3 sn_image_level(vec4 e, int k) {{
    ivec3 mip = ivec3(int(e.x) << SN_IMAGE_SHIFT, int(e.y), int(e.z));
    for (int j = 0; j < k; j++) {{
        mip = ivec3(mip.x + mip.y * mip.z, (mip.y + 1) >> 1, (mip.z + 1) >> 1);
    }}
    return mip;
}}
// An index along an axis of n texels near the mip level (sn_image_at reduces the coordinates
// first, so one period added or taken away is enough), extended past the edges; -1 where Clip
// gives transparent black. (Each axis once a lookup, not once a texel: a quarter of the integer
// work of a Linear read, which on a CPU rasterizer was most of its cost.)
int sn_image_wrap(int x, int n, int extension) {{
    if (extension == 0) {{
        return x < 0 ? x + n : (x >= n ? x - n : x);
    }}
    if (extension == 3) {{
        x = x < 0 ? x + 2 * n : (x >= 2 * n ? x - 2 * n : x);
        return x < n ? x : 2 * n - 1 - x;
    }}
    if (extension == 2 && (x < 0 || x >= n)) {{
        return -1;
    }}
    return clamp(x, 0, n - 1);
}}
// The texel at wrapped coordinates (sn_image_wrap's).
vec4 sn_image_texel(vec4 e, ivec3 mip, int x, int y) {{
    if (x < 0 || y < 0) {{
        return vec4(0.0);
    }}
    int i = mip.x + y * mip.y + x;
    ivec2 at = ivec2(i & ((1 << SN_IMAGE_SHIFT) - 1), i >> SN_IMAGE_SHIFT);
    // (a branch, not a select: a select fetched from both textures)
    if ((int(e.w) & {images.BYTES}) != 0) {{
        return texelFetch(sdf_image_bytes, at, 0);
    }}
    return texelFetch(sdf_image_floats, at, 0);
}}
float sn_srgb_decode(float c) {{
    return c < 0.04045 ? max(c, 0.0) / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}}
vec4 sn_bspline(float t) {{
    float s = 1.0 - t;
    return vec4(s * s * s, 3.0 * t * t * t - 6.0 * t * t + 4.0,
                3.0 * s * s * s - 6.0 * s * s + 4.0, t * t * t) / 6.0;
}}
// One mip level at uv: interpolation 0 Linear, 1 Closest, 2 Cubic; extension 0 Repeat, 1 Extend,
// 2 Clip (the texels past the edges transparent black, so an edge fades over a texel),
// 3 Mirror. -> the texels as stored, interpolated.
vec4 sn_image_at(vec4 e, ivec3 mip, vec2 uv, int interpolation, int extension) {{
    // (periodic, or constant beyond one texel past the edges: reduced so ints stay small)
    vec2 r = extension == 0 ? uv - floor(uv) :
             (extension == 3 ? uv - 2.0 * floor(uv * 0.5) : clamp(uv, vec2(-1.0), vec2(2.0)));
    vec2 t = r * vec2(mip.yz);
    if (interpolation == 1) {{
        ivec2 i = ivec2(floor(t));
        return sn_image_texel(e, mip, sn_image_wrap(i.x, mip.y, extension),
                              sn_image_wrap(i.y, mip.z, extension));
    }}
    vec2 x = t - 0.5;
    ivec2 i = ivec2(floor(x));
    vec2 f = x - floor(x);
    if (interpolation == 0) {{
        int x0 = sn_image_wrap(i.x, mip.y, extension);
        int x1 = sn_image_wrap(i.x + 1, mip.y, extension);
        int y0 = sn_image_wrap(i.y, mip.z, extension);
        int y1 = sn_image_wrap(i.y + 1, mip.z, extension);
        return mix(mix(sn_image_texel(e, mip, x0, y0), sn_image_texel(e, mip, x1, y0), f.x),
                   mix(sn_image_texel(e, mip, x0, y1), sn_image_texel(e, mip, x1, y1), f.x), f.y);
    }}
    vec4 wx = sn_bspline(f.x);
    vec4 wy = sn_bspline(f.y);
    ivec4 xs = ivec4(sn_image_wrap(i.x - 1, mip.y, extension),
                     sn_image_wrap(i.x, mip.y, extension),
                     sn_image_wrap(i.x + 1, mip.y, extension),
                     sn_image_wrap(i.x + 2, mip.y, extension));
    vec4 c = vec4(0.0);
    for (int b = 0; b < 4; b++) {{
        int y = sn_image_wrap(i.y + b - 1, mip.z, extension);
        vec4 row = wx.x * sn_image_texel(e, mip, xs.x, y) + wx.y * sn_image_texel(e, mip, xs.y, y)
                 + wx.z * sn_image_texel(e, mip, xs.z, y) + wx.w * sn_image_texel(e, mip, xs.w, y);
        c += wy[b] * row;
    }}
    return c;
}}
// The image at uv ([0, 1] over it), as Cycles reads it; unassociate: the colour divided by
// alpha (where the node's Alpha output is used, as in Cycles). Where the pixel's footprint
// (its sdf_texture_footprint share: camera rays, Filter Textures on) covers over a texel, it is
// averaged instead: up to four taps along the footprint's long axis, each between the two mip
// levels of its short axis, so a tiled floor does not alias at the horizon. -> linear colour
// and alpha.
vec4 sn_image_sample(vec4 e, vec2 uv, int interpolation, int extension, bool unassociate,
                     bool seam) {{
    // (the screen derivatives before any branch: every pixel of the quad computes them)
    sdf_texture_reads += 1;
    float read = float(sdf_texture_reads);
    bool lockstep = abs(dFdx(read)) + abs(dFdy(read)) < 0.5;
    vec2 du = dFdx(uv);
    vec2 dv = dFdy(uv);
    if (seam) {{  // (Sphere and Tube: u wraps from 1 to 0 across the back)
        du.x -= floor(du.x + 0.5);
        dv.x -= floor(dv.x + 0.5);
    }}
    vec2 dx = du * e.yz * sdf_texture_footprint;
    vec2 dy = dv * e.yz * sdf_texture_footprint;
    int levels = int(e.w) >> 3;
    vec2 major = dot(dx, dx) > dot(dy, dy) ? dx : dy;
    float minor = sqrt(min(dot(dx, dx), dot(dy, dy)));
    float taps = clamp(ceil(length(major) / max(minor, 1e-20)), 1.0, 4.0);
    float lod = log2(max(max(length(major) / taps, minor), 1e-20));
    vec4 c;
    if (!lockstep || interpolation == 1 || lod <= 0.0 || levels < 2) {{
        c = sn_image_at(e, sn_image_level(e, 0), uv, interpolation, extension);
    }} else {{
        lod = min(lod, float(levels - 1));
        int k = int(floor(lod));
        ivec3 fine = sn_image_level(e, k);
        ivec3 coarse = sn_image_level(e, min(k + 1, levels - 1));
        vec2 along = major / e.yz;
        c = vec4(0.0);
        for (int j = 0; j < 4; j++) {{
            if (float(j) < taps) {{
                vec2 at = uv + along * ((float(j) + 0.5) / taps - 0.5);
                c += mix(sn_image_at(e, fine, at, 0, extension),
                         sn_image_at(e, coarse, at, 0, extension), lod - float(k));
            }}
        }}
        c /= taps;
    }}
    int flags = int(e.w);
    if (unassociate && (flags & {ASSOCIATED}) != 0 && c.a != 0.0 && c.a != 1.0) {{
        c.rgb /= c.a;
    }}
    if ((flags & {images.SRGB}) != 0) {{
        c.rgb = vec3(sn_srgb_decode(c.r), sn_srgb_decode(c.g), sn_srgb_decode(c.b));
    }}
    return c;
}}
""",
)


_BOX_GLSL = """
    vec3 n = abs(sdf_shading_normal);
    n /= max(n.x + n.y + n.z, 1e-20);
    vec3 w = sn_box_weights(n, blend);
    vec4 c = vec4(0.0);
    if (w.x > 0.0) {
        vec2 uv = vec2(v.y, v.z);
        uv.x = sdf_shading_normal.x < 0.0 ? 1.0 - uv.x : uv.x;
        c += w.x * sn_image_sample(e, uv, I, E);
    }
    if (w.y > 0.0) {
        vec2 uv = vec2(v.x, v.z);
        uv.x = sdf_shading_normal.y > 0.0 ? 1.0 - uv.x : uv.x;
        c += w.y * sn_image_sample(e, uv, I, E);
    }
    if (w.z > 0.0) {
        vec2 uv = vec2(v.y, v.x);
        uv.x = sdf_shading_normal.z > 0.0 ? 1.0 - uv.x : uv.x;
        c += w.z * sn_image_sample(e, uv, I, E);
    }"""

BOX = glsl_library(
    "image_box",
    """
// Box projection's weight of each side for an L1-normalised |normal|: one side where it
// dominates, two blended along an edge, three near a corner (Cycles' rule).
vec3 sn_box_weights(vec3 n, float blend) {
    float limit = 0.5 * (1.0 + blend);
    if (n.x > limit * (n.x + n.y) && n.x > limit * (n.x + n.z)) {
        return vec3(1.0, 0.0, 0.0);
    }
    if (n.y > limit * (n.x + n.y) && n.y > limit * (n.y + n.z)) {
        return vec3(0.0, 1.0, 0.0);
    }
    if (n.z > limit * (n.x + n.z) && n.z > limit * (n.y + n.z)) {
        return vec3(0.0, 0.0, 1.0);
    }
    if (blend <= 0.0) {
        return vec3(1.0, 0.0, 0.0);
    }
    if (n.z < (1.0 - limit) * (n.y + n.x)) {
        float x = clamp((n.x / (n.x + n.y) - 0.5 * (1.0 - blend)) / blend, 0.0, 1.0);
        return vec3(x, 1.0 - x, 0.0);
    }
    if (n.x < (1.0 - limit) * (n.y + n.z)) {
        float y = clamp((n.y / (n.y + n.z) - 0.5 * (1.0 - blend)) / blend, 0.0, 1.0);
        return vec3(0.0, y, 1.0 - y);
    }
    if (n.y < (1.0 - limit) * (n.x + n.z)) {
        float x = clamp((n.x / (n.x + n.z) - 0.5 * (1.0 - blend)) / blend, 0.0, 1.0);
        return vec3(x, 0.0, 1.0 - x);
    }
    return clamp(((2.0 - limit) * n + (limit - 1.0)) / (2.0 * limit - 1.0), 0.0, 1.0);
}""",
)

SPHERE_TUBE = glsl_library(
    "image_sphere_tube",
    """
// Sphere and Tube projections about Z, of coordinates in [0, 1]^3 remapped to [-1, 1]^3.
vec2 sn_map_to_sphere(vec3 d) {
    float len = length(d);
    if (len <= 0.0) {
        return vec2(0.0);
    }
    float u = (d.x == 0.0 && d.y == 0.0) ? 0.0 : (1.0 - atan(d.x, d.y) / 3.14159265358979) * 0.5;
    // (acos as an atan of both sides: llvmpipe's acos is a few 1e-5 off, which a texture
    // of many texels multiplies)
    return vec2(u, 1.0 - atan(length(d.xy), d.z) / 3.14159265358979);
}
vec2 sn_map_to_tube(vec3 d) {
    float len = length(d.xy);
    if (len <= 0.0) {
        return vec2(0.0);
    }
    return vec2((1.0 - atan(d.x / len, d.y / len) / 3.14159265358979) * 0.5, (d.z + 1.0) * 0.5);
}""",
)


def _glsl(interpolation: int, projection: int, extension: int, alpha: int) -> str:
    i = 2 if interpolation == 3 else interpolation  # (Smart: Cubic)
    name = f"sn_image_texture_{interpolation}_{projection}_{extension}_{alpha}"
    seam = "true" if projection in (2, 3) else "false"
    menus = f"{i}, {extension}, {'true' if alpha else 'false'}, {seam}"
    if projection == 1:
        body = _BOX_GLSL.replace("I, E", menus)
    else:
        uv = {
            0: "v.xy",
            2: "sn_map_to_sphere(v * 2.0 - 1.0)",
            3: "sn_map_to_tube(v * 2.0 - 1.0)",
        }[projection]
        body = f"\n    vec4 c = sn_image_sample(e, {uv}, {menus});"
    return f"""
void {name}(vec3 v, float blend, float slot, out vec3 color, out float alpha) {{
    vec4 e = sn_image_entry(slot);{body}
    color = c.rgb;
    alpha = c.a;
}}"""


@shader_node(
    id="image_texture",
    blender="ShaderNodeTexImage",
    label="Image Texture",
    # Box projection reads the shading normal; the others do not pay for it
    shading=lambda menus: menus[1] == 1,
    inputs=[In("Vector", VECTOR, implicit=UV)],
    properties=[In("projection_blend", FLOAT, 0.0), In("image", FLOAT, 0.0)],
    image="image",
    outputs=[Out("Color", COLOR), Out("Alpha", FLOAT)],
    menus=[
        Menu("interpolation", INTERPOLATIONS),
        Menu("projection", PROJECTIONS),
        Menu("extension", EXTENSIONS),
        Menu("alpha", linked="Alpha"),  # the Alpha output is used: the colour unassociated
    ],
    libraries=(SAMPLING, BOX, SPHERE_TUBE),
    per_menus=True,
    glsl=_glsl,
)
def image_texture(
    interpolation, projection, extension, alpha, normal, incoming, backfacing, v, blend, slot
):
    entry = images.POOL.entry(int(slot[0]))
    kind = INTERPOLATIONS[2 if interpolation == 3 else interpolation]
    how = (kind, EXTENSIONS[extension], bool(alpha))
    if projection == 1:
        out = _box(entry, v, blend, normal, how)
    else:
        if projection == 0:
            uv = v[:, :2]
        elif projection == 2:
            uv = _map_to_sphere(v * 2.0 - 1.0)
        else:
            uv = _map_to_tube(v * 2.0 - 1.0)
        out = images.sample(entry, uv, *how)
    return out[:, :3], out[:, 3]


def box_weights(n: np.ndarray, blend: np.ndarray) -> np.ndarray:
    """The twin of sn_box_weights, per point."""
    out = np.zeros_like(n)
    limit = 0.5 * (1.0 + blend)
    x, y, z = n[:, 0], n[:, 1], n[:, 2]
    safe = np.maximum(blend, 1e-20)
    todo = np.ones(len(n), bool)

    def put(mask, value):
        mask = mask & todo
        out[mask] = value[mask] if np.ndim(value) == 2 else value
        todo[mask] = False

    put((x > limit * (x + y)) & (x > limit * (x + z)), np.array([1.0, 0.0, 0.0]))
    put((y > limit * (x + y)) & (y > limit * (y + z)), np.array([0.0, 1.0, 0.0]))
    put((z > limit * (x + z)) & (z > limit * (y + z)), np.array([0.0, 0.0, 1.0]))
    put(blend <= 0.0, np.array([1.0, 0.0, 0.0]))
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.clip((x / (x + y) - 0.5 * (1.0 - blend)) / safe, 0.0, 1.0)
        put(z < (1.0 - limit) * (y + x), np.stack([a, 1.0 - a, 0 * a], -1))
        b = np.clip((y / (y + z) - 0.5 * (1.0 - blend)) / safe, 0.0, 1.0)
        put(x < (1.0 - limit) * (y + z), np.stack([0 * b, b, 1.0 - b], -1))
        c = np.clip((x / (x + z) - 0.5 * (1.0 - blend)) / safe, 0.0, 1.0)
        put(y < (1.0 - limit) * (x + z), np.stack([c, 0 * c, 1.0 - c], -1))
        corner = np.clip(
            ((2.0 - limit)[:, None] * n + (limit - 1.0)[:, None]) / (2.0 * limit - 1.0)[:, None],
            0.0,
            1.0,
        )
    put(np.ones(len(n), bool), corner)
    return out


def _box(entry, v, blend, normal, how):
    n = np.abs(normal)
    n = n / np.maximum(n.sum(-1, keepdims=True), 1e-20)
    w = box_weights(n, blend)
    out = np.zeros((len(v), 4))
    sides = (
        (0, v[:, [1, 2]], normal[:, 0] < 0.0),
        (1, v[:, [0, 2]], normal[:, 1] > 0.0),
        (2, v[:, [1, 0]], normal[:, 2] > 0.0),
    )
    for axis, uv, flip in sides:
        uv = uv.copy()
        uv[flip, 0] = 1.0 - uv[flip, 0]
        used = w[:, axis] > 0.0
        if used.any():
            out[used] += w[used, axis, None] * images.sample(entry, uv[used], *how)
    return out


def _map_to_sphere(d):
    length = np.linalg.norm(d, axis=-1)
    safe = np.maximum(length, 1e-300)
    on_axis = (d[:, 0] == 0.0) & (d[:, 1] == 0.0)
    u = np.where(on_axis, 0.0, (1.0 - np.arctan2(d[:, 0], d[:, 1]) / math.pi) * 0.5)
    v = 1.0 - np.arccos(np.clip(d[:, 2] / safe, -1.0, 1.0)) / math.pi
    zero = length <= 0.0
    return np.stack([np.where(zero, 0.0, u), np.where(zero, 0.0, v)], -1)


def _map_to_tube(d):
    length = np.hypot(d[:, 0], d[:, 1])
    safe = np.maximum(length, 1e-300)
    u = (1.0 - np.arctan2(d[:, 0] / safe, d[:, 1] / safe) / math.pi) * 0.5
    v = (d[:, 2] + 1.0) * 0.5
    zero = length <= 0.0
    return np.stack([np.where(zero, 0.0, u), np.where(zero, 0.0, v)], -1)
