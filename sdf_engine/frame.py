"""The per-frame block: camera, film, tracing settings, lights and world, packed into std140
vec4s. The GLSL struct is generated from `FIELDS`, so the layout is written in one place."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from .camera import PANORAMA_TYPES, Camera, Film, camera_rows, panorama_directions, view_plane
from .registry import FrameContext

MAX_LIGHTS = (
    32  # why: the light loop has a fixed bound; more lights are reported, not dropped silently
)
LIGHT_TYPES = {'POINT': 0, 'SUN': 1, 'SPOT': 2, 'AREA': 3}
LIGHT_ROWS = 5  # vec4s a light (see pack())
INTEGRATORS = ('DIRECT', 'PATH')

# fmt: off
FIELDS = (                 # name, vec4 count
    ("camera", 3),         # camera-to-world rows: basis columns xyz, origin w
    ("camera_end", 3),     # the same at the shutter's close (motion blur), else the same
    ("view_plane", 1),     # xmin, xmax, ymin, ymax
    ("lens", 1),           # projection (0 perspective, 1 orthographic, else camera.
                           # PANORAMA_TYPES), clip_start, clip_end, acceleration (0/1)
    ("film", 1),           # width, height (pixels), pixel angle (radians; 0: ortho), masked (0/1)
    ("panorama", 2),       # (fisheye fov, equisolid lens, cylinder radius, k0), (k1..k4)
    ("stereo", 1),         # spherical stereo: eye offset, convergence, pole merge from, to
    ("march", 1),          # max_steps, max_distance, epsilon, step scale (1 / Lipschitz bound)
    ("shading", 1),        # bounces, shadows (0/1), film transparent (0/1), light count
    ("sampling", 1),       # samples per pixel, soft shadows (0/1), AO distance, sample index
    ("draw", 1),           # the samples [first, end) this draw traces (draws()), the
                           # footprint share a sample's textures average (texture_filter), -
    ("world", 1),          # background (horizon) radiance rgb, ambient occlusion strength
    ("sky", 1),            # zenith radiance rgb, sky gradient (0/1)
    ("probe", 2),          # field probe: (min xyz, slack), (max xyz, slices); see probe.glsl
    ("paths", 2),          # bounces (max, diffuse, glossy, transmission), (clamp direct,
                           # clamp indirect, -, -); the integrator is compiled in
    ("aperture", 2),       # (lens radius, focus distance along the view axis, blades,
                           # rotation), (ratio, -, -, -); see camera.glsl
    ("light", MAX_LIGHTS * LIGHT_ROWS),
)
# fmt: on


@dataclass(frozen=True)
class Light:
    type: str  # 'POINT', 'SUN', 'SPOT' or 'AREA'
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    power: float = 1000.0  # W for point and spot lights, W/m^2 (strength) for the sun
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    direction: tuple[float, float, float] = (0.0, 0.0, -1.0)  # where the light points
    size: float = 0.0  # radius (point, spot, half the area's size) or angular diameter (sun)
    spot_size: float = math.pi  # full cone angle
    spot_blend: float = 0.15
    # An area light's extent, for the path tracer: half its sides (or semi-axes) along its own
    # X axis (`axis_x`) and the Y axis, and whether it is a disk or ellipse
    half_size: tuple[float, float] = (0.0, 0.0)
    axis_x: tuple[float, float, float] = (1.0, 0.0, 0.0)
    round: bool = False
    visible_camera: bool = False  # seen by camera rays (path tracing; Blender's lights: off)


@dataclass(frozen=True)
class Settings:
    max_steps: int = 256
    # 'DIRECT': direct light with soft shadows, AO, mirror reflections and one refracted ray
    # (the fast preview). 'PATH': Monte Carlo path tracing of the BSDF (glsl/bsdf.glsl) with
    # light sampling and multiple importance sampling; converges to Cycles.
    integrator: str = 'DIRECT'  # (compiled in: codegen.generate(path_tracing=...))
    # The path tracer's bounce limits, as Cycles' Light Paths names them; transmission also
    # limits the Direct integrator's refractions
    max_bounces: int = 12
    diffuse_bounces: int = 4
    glossy_bounces: int = 4
    transmission_bounces: int = 12
    clamp_direct: float = 0.0  # largest sample value of direct light; 0: no clamp
    clamp_indirect: float = 10.0  # and of indirect light
    # Path tracing's adaptive sampling: a pixel stops once its noise is below this (final
    # renders; adaptive.still_noisy); 0 gives every pixel every sample
    noise_threshold: float = 0.01
    max_distance: float = 100.0
    epsilon: float = 1e-4  # hit threshold relative to the distance travelled
    bounces: int = 1
    shadows: bool = True
    ao_strength: float = 1.0
    ao_distance: float = 0.75
    samples: int = 1  # per pixel; the passes' first-hit data always come from the centre
    # Adaptive anti-aliasing (adaptive.py): after a first sample at the pixel centre, only
    # pixels whose neighbourhood differs by more than this get the other samples; 0: all do.
    adaptive_threshold: float = 0.02
    soft_shadows: bool = True  # off: every light casts a hard shadow, whatever its size
    # Image Textures average a camera ray's footprint from their mip levels (glsl prelude's
    # sdf_texture_footprint); off: every texel as Cycles reads it
    texture_filter: bool = True
    film_transparent: bool = False
    lod_scale: float = 1.0  # engine-wide factor on every LOD node's p; 0 turns LOD off
    # Over-relaxed steps, bounding boxes, pixel-footprint hits, shorter secondary rays (see
    # glsl/march.glsl). Off: plain sphere tracing (Hart 1996), the benchmark's baseline.
    accelerate: bool = True
    # Coverage tracing (glsl/main.glsl, sdf_coverage; compiled in: codegen.generate(coverage=
    # ...)): a camera ray composites each surface it meets within its pixel's cone by the
    # share of the pixel it covers and goes on behind it (Direct, with acceleration)
    coverage: bool = False
    # Debug output "field slices": the distance and material on a grid instead of a picture.
    probe_slices: int = 0  # 0 = off; else the image holds this many Z slices stacked in Y
    # (< 0: the points of the sdf_points texture, one a pixel, and probe_max holds the
    # gradient's difference step and whether to draw it; see glsl/probe.glsl and bake.py)
    probe_min: tuple[float, float, float] = (-1.0, -1.0, -1.0)
    probe_max: tuple[float, float, float] = (1.0, 1.0, 1.0)
    # How close to the true field the probe needs values (glsl/prelude.glsl, sdf_slack): the
    # default evaluates everything; 0 shows what a camera ray's step sees (grids, boxes).
    probe_slack: float = 1e30

    @property
    def coverage_traced(self) -> bool:
        """Whether camera rays are coverage traced: Coverage asks for it, and it needs the
        accelerated hits (the pixel's cone) and the Direct integrator."""
        return self.coverage and self.accelerate and self.integrator == 'DIRECT'


@dataclass(frozen=True)
class Frame:
    camera: Camera
    film: Film
    settings: Settings = Settings()
    lights: tuple[Light, ...] = ()
    world_color: tuple[float, float, float] = (0.05, 0.05, 0.05)
    zenith_color: tuple[float, float, float] | None = None  # a sky gradient from the horizon
    step_scale: float = 1.0
    # With 1 sample per pixel: which one, for a progressive viewport that adds one per frame.
    # Sample 0 is the pixel centre (what a 1-sample final render traces).
    sample_index: int = 0
    # Trace only the pixels the bound mask texture marks (the adaptive pass, adaptive.py).
    masked: bool = False
    # The samples [first, end) of each pixel's `samples` this draw traces; None: all of them.
    # The draws of a split frame (draws()) add up in their target.
    sample_range: tuple[int, int] | None = None
    # Motion blur: the camera at the shutter's close (`camera` is the one at its open)
    camera_end: Camera | None = None


# Mesa's llvmpipe ends every loop of a shader invocation once all its loops together have run
# 65535 iterations (gallivm's LP_MAX_TGSI_LOOP_ITERATIONS, one counter per invocation). A
# fractal's pixel passes that near 64 samples (the march's steps times the fractal's own
# iterations), and its last samples come out dark: measured, the face-on sponge at 256 samples
# 35% darker than at 16. So a frame's samples are drawn at most this many at a time, which
# also bounds a draw's time under a GPU driver's watchdog.
SAMPLES_PER_DRAW = 8


def draws(frame: Frame) -> tuple[Frame, ...]:
    """The draws whose sums (additive blending onto one target) make the frame: its samples,
    SAMPLES_PER_DRAW at a time. The first draw writes the passes' first-hit data; the later
    ones add colour, AO, shadow and emission only (glsl/main.glsl)."""
    n = frame.settings.samples
    if n <= SAMPLES_PER_DRAW:
        return (frame,)
    return tuple(
        replace(frame, sample_range=(a, min(a + SAMPLES_PER_DRAW, n)))
        for a in range(0, n, SAMPLES_PER_DRAW)
    )


def glsl_struct() -> str:
    body = "".join(f"    vec4 {n}[{c}];\n" if c > 1 else f"    vec4 {n};\n" for n, c in FIELDS)
    return "struct SdfFrame {\n" + body + "};\n"


def n_vec4() -> int:
    return sum(c for _, c in FIELDS)


def radiance_scale(light: Light) -> float:
    """Blender's light units: the sun's strength is irradiance in W/m^2; a point or spot light of
    P watts has intensity P / (4 pi) W/sr (checked against Cycles: a 100 W point light 2 m above
    a white diffuse plane gives 100 / (4 pi^2 2^2) = 0.633, Cycles 0.628); a one-sided area
    light of P watts emits P / pi W/sr along its normal, falling off with the cosine."""
    if light.type == 'SUN':
        return light.power
    return light.power / (math.pi if light.type == 'AREA' else 4.0 * math.pi)


def pack(frame: Frame) -> np.ndarray:
    """(n_vec4(), 4) float32 in the order of FIELDS."""
    s, cam, film = frame.settings, frame.camera, frame.film
    pano, stereo = cam.panorama, cam.stereo if cam.type == 'PANO' else None
    lights = frame.lights[:MAX_LIGHTS]
    light_rows = np.zeros((MAX_LIGHTS * LIGHT_ROWS, 4))
    for i, light in enumerate(lights):
        direction = _unit(light.direction)
        cos_outer = math.cos(min(light.spot_size, math.pi) * 0.5)
        blend = max(light.spot_blend, 1e-4) * (1.0 - cos_outer)
        rows = light_rows[LIGHT_ROWS * i :]
        rows[0] = (*light.position, LIGHT_TYPES[light.type])
        rows[1] = (*(np.asarray(light.color) * radiance_scale(light)), light.size)
        rows[2] = (*direction, cos_outer)
        rows[3] = (blend, *light.half_size, float(light.round))
        rows[4] = (*_unit(light.axis_x), float(light.visible_camera))
    parts = {
        "camera": camera_rows(cam),
        "camera_end": camera_rows(frame.camera_end or cam),
        "view_plane": view_plane(cam, film),
        "lens": (
            projection(cam),
            cam.clip_start,
            cam.clip_end,
            float(s.accelerate),
        ),
        "film": (film.width, film.height, pixel_angle(cam, film), float(frame.masked)),
        "panorama": (
            (pano.fisheye_fov, pano.fisheye_lens, pano.cylinder_radius, pano.polynomial[0]),
            pano.polynomial[1:5],
        ),
        "stereo": (stereo.offset, stereo.convergence, *stereo.pole_merge) if stereo else (0,) * 4,
        "march": (s.max_steps, s.max_distance, s.epsilon, frame.step_scale),
        "shading": (s.bounces, float(s.shadows), float(s.film_transparent), len(lights)),
        "sampling": (s.samples, float(s.soft_shadows), s.ao_distance, frame.sample_index),
        "draw": (
            *(frame.sample_range or (0, max(s.samples, 1))),
            float(s.texture_filter) / math.sqrt(max(s.samples, 1)),  # (each sample's share)
            0.0,
        ),
        "world": (*frame.world_color, s.ao_strength),
        "sky": (*(frame.zenith_color or frame.world_color), float(frame.zenith_color is not None)),
        "probe": ((*s.probe_min, s.probe_slack), (*s.probe_max, s.probe_slices)),
        "paths": (
            (s.max_bounces, s.diffuse_bounces, s.glossy_bounces, s.transmission_bounces),
            (s.clamp_direct, s.clamp_indirect, 0.0, 0.0),
        ),
        "aperture": (
            (cam.aperture_radius, cam.focus_distance, cam.aperture_blades, cam.aperture_rotation),
            (cam.aperture_ratio, 0.0, 0.0, 0.0),
        ),
        "light": light_rows,
    }
    rows = [np.asarray(parts[name], dtype=np.float64).reshape(count, 4) for name, count in FIELDS]
    return np.concatenate(rows).astype(np.float32)


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / max(float(np.linalg.norm(v)), 1e-12)


def projection(camera: Camera) -> float:
    """The lens row's projection code (see FIELDS)."""
    if camera.type == 'PANO':
        return float(PANORAMA_TYPES[camera.panorama.type])
    return 1.0 if camera.type == 'ORTHO' else 0.0


def pixel_angle(camera: Camera, film: Film) -> float:
    """Radians one pixel covers at the image centre (0 for orthographic cameras). For a
    panorama, whose pixels cover different angles, the widest pixel's: the LOD operator's p
    is packed for it, and each ray takes its own share (glsl/prelude.glsl, sdf_lod_share)."""
    xmin, xmax, ymin, ymax = view_plane(camera, film)
    if camera.type == 'PANO':
        return panorama_pixel_angle(camera, film, (xmin, xmax, ymin, ymax))
    return 0.0 if camera.type == 'ORTHO' else (xmax - xmin) / film.width


@lru_cache(maxsize=8)
def panorama_pixel_angle(camera: Camera, film: Film, plane, samples: int = 65) -> float:
    """The widest pixel of a panorama, over a grid of pixels across the image: the angle
    between the directions half a pixel either side of its centre, on either axis. Cached:
    every frame packs it twice (pack, frame_context), the viewport's at its frame rate."""
    xmin, xmax, ymin, ymax = plane
    step = np.array([(xmax - xmin) / film.width, (ymax - ymin) / film.height])
    u = (np.linspace(0.0, film.width - 1, samples) + 0.5) / film.width
    v = (np.linspace(0.0, film.height - 1, samples) + 0.5) / film.height
    uu, vv = np.meshgrid(xmin + u * (xmax - xmin), ymin + v * (ymax - ymin))
    centre = np.stack([uu, vv], axis=-1)
    widest = 0.0
    for axis in (np.array([0.5, 0.0]), np.array([0.0, 0.5])):
        a = panorama_directions(camera.panorama, centre - axis * step)
        b = panorama_directions(camera.panorama, centre + axis * step)
        valid = (np.linalg.norm(a, axis=-1) > 0.5) & (np.linalg.norm(b, axis=-1) > 0.5)
        chord = np.minimum(0.5 * np.linalg.norm(a - b, axis=-1)[valid], 1.0)
        widest = max(widest, float(2.0 * np.arcsin(chord).max(initial=0.0)))
    return widest if widest > 0.0 else float(step.max())


def frame_context(camera: Camera, film: Film, settings: Settings) -> FrameContext:
    """The viewer and pixel footprint that packing needs (the LOD operator's o and p)."""
    angle = pixel_angle(camera, film)
    origin = tuple(float(v) for v in camera_rows(camera)[:, 3])
    # why twice the range: a shadow or reflected ray starts up to max_distance away
    rows = tuple(tuple(float(v) for v in row) for row in camera_rows(camera))
    return FrameContext(
        view_origin=origin,
        pixel_angle=angle,
        lod_scale=settings.lod_scale,
        view_range=2.0 * settings.max_distance,
        camera=(rows, tuple(view_plane(camera, film)), projection(camera)),
    )


def probe_points(film: Film, settings: Settings) -> np.ndarray:
    """(H, W, 3) the grid points the field probe evaluates per pixel (rows bottom-up): W along
    X, and Y within each of `probe_slices` bands stacked upwards, one band per Z slice."""
    slices = settings.probe_slices
    ny = film.height // slices
    lo, hi = np.asarray(settings.probe_min), np.asarray(settings.probe_max)
    i = (np.arange(film.width) + 0.5) / film.width
    j = np.arange(film.height)
    band, row = np.minimum(j // ny, slices - 1), j % ny
    x = lo[0] + i * (hi[0] - lo[0])
    y = lo[1] + (row + 0.5) / ny * (hi[1] - lo[1])
    z = lo[2] + (band + 0.5) / slices * (hi[2] - lo[2])
    xx, yy = np.meshgrid(x, y)
    zz = np.broadcast_to(z[:, None], xx.shape)
    return np.stack([xx, yy, zz], axis=-1)
