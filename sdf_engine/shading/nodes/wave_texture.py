"""Wave Texture: bands or rings along an axis, their phase moved by a Noise (fBM) where
Distortion is set, profiled as a sine, a saw or a triangle, as Blender's."""

import numpy as np

from ..types import COLOR, FLOAT, GENERATED, VECTOR, In, Menu, Out, shader_node
from .noise_texture import FRACTAL, fractal
from .noise_texture import TYPES as NOISE_TYPES

KINDS = ("BANDS", "RINGS")
BANDS = ("X", "Y", "Z", "DIAGONAL")
RINGS = ("X", "Y", "Z", "SPHERICAL")
PROFILES = ("SIN", "SAW", "TRI")
FBM = NOISE_TYPES.index("FBM")


@shader_node(
    id="wave_texture",
    blender="ShaderNodeTexWave",
    label="Wave Texture",
    inputs=[
        In("Vector", VECTOR, implicit=GENERATED),
        In("Scale", FLOAT, 5.0),
        In("Distortion", FLOAT, 0.0),
        In("Detail", FLOAT, 2.0),
        In("Detail Scale", FLOAT, 1.0),
        In("Detail Roughness", FLOAT, 0.5),
        In("Phase Offset", FLOAT, 0.0),
    ],
    outputs=[Out("Color", COLOR), Out("Fac", FLOAT)],
    menus=[
        Menu("wave_type", KINDS),
        Menu("bands_direction", BANDS),
        Menu("rings_direction", RINGS),
        Menu("wave_profile", PROFILES),
    ],
    libraries=(FRACTAL,),
    glsl=f"""
void sn_wave_texture(int kind, int bands, int rings, int profile, vec3 v, float scale,
                     float distortion, float detail, float detail_scale,
                     float detail_roughness, float phase, out vec3 color, out float fac) {{
    // nudged, as Blender does, so that whole coordinates do not sit on a band's edge
    vec3 p = (v * scale + vec3(0.000001)) * 0.999999;
    float n;
    if (kind == 0) {{
        n = bands == 3 ? (p.x + p.y + p.z) * 10.0 : p[bands] * 20.0;
    }} else {{
        vec3 r = p;
        if (rings == 0) r.x = 0.0;
        if (rings == 1) r.y = 0.0;
        if (rings == 2) r.z = 0.0;
        n = length(r) * 20.0;
    }}
    n += phase;
    if (distortion != 0.0) {{
        float d = clamp(detail, 0.0, 15.0);
        n += distortion * (sn_fractal({FBM}, 1, p * detail_scale, d, max(detail_roughness, 0.0),
                                      2.0, 0.0, 1.0) * 2.0 - 1.0);
    }}
    if (profile == 0) {{
        fac = 0.5 + 0.5 * sin(n - 0.5 * SDF_PI);
    }} else if (profile == 1) {{
        n /= 2.0 * SDF_PI;
        fac = n - floor(n);
    }} else {{
        n /= 2.0 * SDF_PI;
        fac = abs(n - floor(n + 0.5)) * 2.0;
    }}
    color = vec3(fac);
}}""",
)
def wave_texture(kind, bands, rings, profile, v, scale, distortion, detail, dscale, rough, phase):
    p = (v * scale[:, None] + 0.000001) * 0.999999
    if kind == 0:
        n = (p.sum(-1) * 10.0) if bands == 3 else p[:, bands] * 20.0
    else:
        r = p.copy()
        if rings < 3:
            r[:, rings] = 0.0
        n = np.linalg.norm(r, axis=-1) * 20.0
    n = n + phase
    if np.any(distortion != 0.0):
        d = np.clip(detail, 0.0, 15.0)
        ones, zeros = np.ones(len(p)), np.zeros(len(p))
        noise = fractal(FBM, 1, p * dscale[:, None], d, np.maximum(rough, 0.0), 2.0 * ones,
                        zeros, ones)  # fmt: skip
        n = np.where(distortion != 0.0, n + distortion * (noise * 2.0 - 1.0), n)
    if profile == 0:
        fac = 0.5 + 0.5 * np.sin(n - 0.5 * np.pi)
    elif profile == 1:
        n = n / (2.0 * np.pi)
        fac = n - np.floor(n)
    else:
        n = n / (2.0 * np.pi)
        fac = np.abs(n - np.floor(n + 0.5)) * 2.0
    return np.repeat(fac[:, None], 3, axis=-1), fac
