"""Camera and film on plain data: Blender's view plane (sensor fit, shift, pixel aspect) and
the primary rays through pixel centres, for perspective, orthographic and panoramic cameras.
The GLSL in `glsl/camera.glsl` mirrors `rays()`. The viewport builds its camera from explicit
view and projection matrices (`camera_from_matrices`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

# Cycles' panorama types (Camera.panorama_type), by the code the frame block carries in its
# lens row (0 and 1 are perspective and orthographic)
PANORAMA_TYPES = {
    'EQUIRECTANGULAR': 2,
    'EQUIANGULAR_CUBEMAP_FACE': 3,
    'MIRRORBALL': 4,
    'FISHEYE_EQUIDISTANT': 5,
    'FISHEYE_EQUISOLID': 6,
    'FISHEYE_LENS_POLYNOMIAL': 7,
    'CENTRAL_CYLINDRICAL': 8,
}


@dataclass(frozen=True)
class Panorama:
    """A panoramic camera's mapping, with Blender's property names and defaults (radians, mm).
    Each maps the image to directions as Cycles does (checked against its rays per pixel:
    tests/gpu/test_cameras.py); the shift moves the image by fractions of its own size."""

    type: str = 'FISHEYE_EQUISOLID'
    longitude: tuple[float, float] = (-math.pi, math.pi)  # equirectangular: left, right edge
    latitude: tuple[float, float] = (-0.5 * math.pi, 0.5 * math.pi)  # bottom, top edge
    fisheye_fov: float = math.pi  # the fisheyes' (and the polynomial lens') field of view
    fisheye_lens: float = 10.5  # equisolid: the focal length, on the camera's sensor
    # The polynomial lens: the angle off the axis is -(k0 + k1 r + ... + k4 r^4), r in mm
    polynomial: tuple[float, ...] = (-1.1735e-05, -0.019989, -3.3525e-06, 3.0993e-06, -2.6065e-08)
    # Central cylindrical: the angle around the axis and the height on a cylinder of `radius`
    cylinder_u: tuple[float, float] = (-math.pi, math.pi)
    cylinder_v: tuple[float, float] = (-1.0, 1.0)
    cylinder_radius: float = 1.0


@dataclass(frozen=True)
class Stereo:
    """Omnidirectional stereo (spherical stereo, VR 360) of one eye: each ray starts off the
    camera's centre by `offset` (signed: left eyes negative) across its own direction, turns
    towards the point at `convergence` along the centre ray (0: parallel), and the offset
    fades to 0 between the pole merge angles of elevation (radians; from >= to: no merge)."""

    offset: float
    convergence: float = 0.0
    pole_merge: tuple[float, float] = (math.pi, math.pi)


@dataclass(frozen=True)
class Camera:
    matrix_world: tuple[tuple[float, ...], ...]  # 4x4, camera looks down its local -Z
    type: str = 'PERSP'  # 'PERSP', 'ORTHO' or 'PANO' (then `panorama` says which mapping)
    lens: float = 50.0  # mm
    sensor_width: float = 36.0  # mm
    sensor_height: float = 24.0  # mm
    sensor_fit: str = 'AUTO'  # 'AUTO', 'HORIZONTAL', 'VERTICAL'
    shift_x: float = 0.0  # in units of the fitted sensor dimension
    shift_y: float = 0.0
    ortho_scale: float = 6.0
    clip_start: float = 0.1
    clip_end: float = 1000.0
    # (xmin, xmax, ymin, ymax) given outright (a viewport's projection): lens, sensor and shift
    # are then ignored. On z = -1 for perspective, in scene units for orthographic.
    plane: tuple[float, float, float, float] | None = None
    # Depth of field (a thin lens, as Cycles models it): the lens radius in scene units (0:
    # a pinhole), the distance along the view axis that is in focus (a panorama's lens faces
    # each ray, and the distance is along it), the aperture's blades
    # (under 3: round) and their rotation, and the anamorphic ratio (x shrinks by it)
    aperture_radius: float = 0.0
    focus_distance: float = 10.0
    aperture_blades: int = 0
    aperture_rotation: float = 0.0
    aperture_ratio: float = 1.0
    panorama: Panorama = field(default_factory=Panorama)
    stereo: Stereo | None = None  # a spherical stereo eye (panoramic cameras only)


@dataclass(frozen=True)
class Film:
    width: int  # pixels, after the resolution percentage
    height: int
    pixel_aspect_x: float = 1.0
    pixel_aspect_y: float = 1.0


def _fitted_sensor(cam: Camera, film: Film) -> tuple[float, bool]:
    """The sensor dimension that spans the image, and whether it is the horizontal one."""
    w, h = film.width, film.height
    if cam.sensor_fit == 'AUTO':
        return cam.sensor_width, film.pixel_aspect_x * w >= film.pixel_aspect_y * h
    horizontal = cam.sensor_fit == 'HORIZONTAL'
    return (cam.sensor_width if horizontal else cam.sensor_height), horizontal


def view_plane(cam: Camera, film: Film) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) of the image in camera space: on the plane z = -1 for a
    perspective camera, in scene units for an orthographic one. The fitted sensor dimension
    spans `sensor / lens` (or `ortho_scale`); the other follows the film's physical aspect.
    For a panoramic camera, in the coordinates its mapping takes (`panorama_plane`)."""
    if cam.plane is not None:
        return cam.plane
    if cam.type == 'PANO':
        return panorama_plane(cam, film)
    w, h = film.width, film.height
    ycor = film.pixel_aspect_y / film.pixel_aspect_x
    sensor, horizontal = _fitted_sensor(cam, film)
    extent = cam.ortho_scale if cam.type == 'ORTHO' else sensor / cam.lens
    viewfac = w if horizontal else ycor * h
    pixsize = extent / viewfac
    dx, dy = cam.shift_x * viewfac, cam.shift_y * viewfac
    return (
        (-0.5 * w + dx) * pixsize,
        (0.5 * w + dx) * pixsize,
        (-0.5 * ycor * h + dy) * pixsize,
        (0.5 * ycor * h + dy) * pixsize,
    )


def panorama_plane(cam: Camera, film: Film) -> tuple[float, float, float, float]:
    """The image's extent in the coordinates a panorama maps to directions: longitude and
    latitude (equirectangular), angle and height (cylindrical), millimetres on the sensor
    (equisolid, polynomial; the fitted dimension spans the sensor as for a perspective
    camera), else [-1, 1] on each axis. The shift moves it by fractions of its own size."""
    pano = cam.panorama
    if pano.type == 'EQUIRECTANGULAR':
        (x0, x1), (y0, y1) = pano.longitude, pano.latitude
    elif pano.type == 'CENTRAL_CYLINDRICAL':
        (x0, x1), (y0, y1) = pano.cylinder_u, pano.cylinder_v
    elif pano.type in ('FISHEYE_EQUISOLID', 'FISHEYE_LENS_POLYNOMIAL'):
        sensor, horizontal = _fitted_sensor(cam, film)
        aspect = (film.width * film.pixel_aspect_x) / (film.height * film.pixel_aspect_y)
        sx, sy = (sensor, sensor / aspect) if horizontal else (sensor * aspect, sensor)
        x0, x1, y0, y1 = -0.5 * sx, 0.5 * sx, -0.5 * sy, 0.5 * sy
    else:
        x0, x1, y0, y1 = -1.0, 1.0, -1.0, 1.0
    dx, dy = cam.shift_x * (x1 - x0), cam.shift_y * (y1 - y0)
    return (x0 + dx, x1 + dx, y0 + dy, y1 + dy)


def panorama_directions(pano: Panorama, xy: np.ndarray) -> np.ndarray:
    """(..., 3) camera-space unit directions (-Z ahead, +X right, +Y up) of points `xy`
    (..., 2) of the panorama's plane; zero where the mapping has none (outside a fisheye's
    circle or field of view, or a mirror ball's disc). Mirrored by glsl/camera.glsl."""
    x, y = np.asarray(xy, dtype=np.float64)[..., 0], np.asarray(xy, dtype=np.float64)[..., 1]
    if pano.type == 'EQUIRECTANGULAR':  # longitude to the right, latitude up
        return np.stack([np.sin(x) * np.cos(y), np.sin(y), -np.cos(x) * np.cos(y)], axis=-1)
    if pano.type == 'CENTRAL_CYLINDRICAL':
        d = np.stack([np.sin(x), y / pano.cylinder_radius, -np.cos(x)], axis=-1)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)
    if pano.type == 'EQUIANGULAR_CUBEMAP_FACE':  # equal angles (of 45 degrees at the edges)
        d = np.stack([np.tan(x * math.pi / 4), np.tan(y * math.pi / 4), -np.ones_like(x)], -1)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)
    r = np.hypot(x, y)
    valid = np.ones(r.shape, dtype=bool)
    with np.errstate(invalid="ignore", divide="ignore"):
        if (
            pano.type == 'MIRRORBALL'
        ):  # a ball seen from afar: a normal at asin(r) reflects at twice it
            valid = r <= 1.0
            theta = 2.0 * np.arcsin(np.minimum(r, 1.0))
        elif pano.type == 'FISHEYE_EQUIDISTANT':  # the angle grows with the radius
            valid = r <= 1.0
            theta = r * 0.5 * pano.fisheye_fov
        elif pano.type == 'FISHEYE_EQUISOLID':  # r = 2 f sin(theta / 2): equal areas
            s = r / (2.0 * pano.fisheye_lens)
            theta = 2.0 * np.arcsin(np.minimum(s, 1.0))
            valid = (s <= 1.0) & (theta <= 0.5 * pano.fisheye_fov)
        else:  # FISHEYE_LENS_POLYNOMIAL
            theta = -sum(k * r**i for i, k in enumerate(pano.polynomial))
            valid = theta <= 0.5 * pano.fisheye_fov
        cos_a = np.where(r > 0, x / np.maximum(r, 1e-300), 1.0)
        sin_a = np.where(r > 0, y / np.maximum(r, 1e-300), 0.0)
    d = np.stack([np.sin(theta) * cos_a, np.sin(theta) * sin_a, -np.cos(theta)], axis=-1)
    return np.where(valid[..., None], d, 0.0)


def camera_from_matrices(view_matrix, projection_matrix) -> Camera:
    """The camera of a 4x4 view matrix (world -> camera) and an OpenGL projection matrix, as
    Blender's viewport has them (RegionView3D.view_matrix, window_matrix): the view plane is
    where clip space x, y = -1 and 1 meet z = -1 (perspective) or any z (orthographic), the clip
    range where clip space z = -1 and 1."""
    v = np.asarray(view_matrix, dtype=np.float64)
    p = np.asarray(projection_matrix, dtype=np.float64)
    ortho = abs(p[3, 3]) > 0.5  # w stays 1 in an orthographic projection, -z in a perspective one
    if ortho:  # x_ndc = p00 x + p03
        xs = ((-1 - p[0, 3]) / p[0, 0], (1 - p[0, 3]) / p[0, 0])
        ys = ((-1 - p[1, 3]) / p[1, 1], (1 - p[1, 3]) / p[1, 1])
        near, far = (p[2, 3] + 1) / p[2, 2], (p[2, 3] - 1) / p[2, 2]
    else:  # at z = -1: x_ndc = p00 x - p02
        xs = ((p[0, 2] - 1) / p[0, 0], (p[0, 2] + 1) / p[0, 0])
        ys = ((p[1, 2] - 1) / p[1, 1], (p[1, 2] + 1) / p[1, 1])
        near = p[2, 3] / (p[2, 2] - 1)
        far = p[2, 3] / (p[2, 2] + 1) if abs(p[2, 2] + 1) > 1e-12 else float("inf")
    world = np.linalg.inv(v)
    return Camera(
        matrix_world=tuple(tuple(float(x) for x in row) for row in world),
        type='ORTHO' if ortho else 'PERSP',
        clip_start=float(near),
        clip_end=float(far),
        plane=tuple(float(x) for x in (*xs, *ys)),
    )


def crop_plane(
    plane: tuple[float, float, float, float],
    size: tuple[int, int],
    rect: tuple[int, int, int, int],
) -> tuple[float, float, float, float]:
    """The view plane of the pixels rect = (x, y, width, height) of an image of `size` pixels
    whose view plane is `plane` (a viewport's render border)."""
    xmin, xmax, ymin, ymax = plane
    x, y, w, h = rect
    sx, sy = (xmax - xmin) / size[0], (ymax - ymin) / size[1]
    return (xmin + x * sx, xmin + (x + w) * sx, ymin + y * sy, ymin + (y + h) * sy)


def window_depth(depth: np.ndarray, projection_matrix) -> np.ndarray:
    """Depth-buffer values (0 at the near plane, 1 at the far one) of planar view depths: what
    the viewport writes for overlays. Mirrors the depth pass in blender/display.py."""
    p = np.asarray(projection_matrix, dtype=np.float64)
    z = -np.asarray(depth, dtype=np.float64)
    ndc = (p[2, 2] * z + p[2, 3]) / (p[3, 2] * z + p[3, 3])
    return np.clip(ndc * 0.5 + 0.5, 0.0, 1.0)


def camera_rows(cam: Camera) -> np.ndarray:
    """(3, 4): the camera's orthonormal basis as columns 0..2 (scale removed) and its origin."""
    m = np.asarray(cam.matrix_world, dtype=np.float64)
    basis = m[:3, :3] / np.maximum(np.linalg.norm(m[:3, :3], axis=0), 1e-12)
    return np.concatenate([basis, m[:3, 3:4]], axis=1)


def rays(cam: Camera, film: Film) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Primary rays through pixel centres, rows bottom-up as in Blender's render result.

    -> origins (H, W, 3), unit directions (H, W, 3; zero where a panorama has no ray),
    t_start (H, W) at the near clip plane, and depth_per_t (H, W): the depth pass per unit of
    ray length (planar depth along the view axis; a panorama's depth is the ray's length)."""
    xmin, xmax, ymin, ymax = view_plane(cam, film)
    px = xmin + (np.arange(film.width) + 0.5) / film.width * (xmax - xmin)
    py = ymin + (np.arange(film.height) + 0.5) / film.height * (ymax - ymin)
    x, y = np.meshgrid(px, py)  # (H, W), row 0 = bottom
    rows = camera_rows(cam)
    basis, origin = rows[:, :3], rows[:, 3]
    if cam.type == 'PANO':
        dirs = panorama_directions(cam.panorama, np.stack([x, y], axis=-1)) @ basis.T
        origins = np.broadcast_to(origin, dirs.shape).copy()
        if cam.stereo is not None:
            origins, dirs = stereo_rays(cam.stereo, origins, dirs, basis[:, 1])
        ones = np.ones(x.shape)
        return origins, dirs, cam.clip_start * ones, ones
    if cam.type == 'ORTHO':
        local_o = np.stack([x, y, np.zeros_like(x)], axis=-1)
        local_d = np.broadcast_to(np.array([0.0, 0.0, -1.0]), local_o.shape)
    else:
        local_o = np.zeros(x.shape + (3,))
        local_d = np.stack([x, y, -np.ones_like(x)], axis=-1)
    norm = np.linalg.norm(local_d, axis=-1)
    origins = local_o @ basis.T + origin
    dirs = (local_d / norm[..., None]) @ basis.T
    depth_per_t = 1.0 / norm  # the view-axis component of a unit direction
    return origins, dirs, cam.clip_start * norm, depth_per_t


def stereo_rays(stereo: Stereo, origins: np.ndarray, dirs: np.ndarray, up: np.ndarray):
    """One eye's rays of omnidirectional stereo (world space, `up` the camera's Y axis): each
    starts `offset` along its own right-hand side, d x up, faded out towards the poles, and
    aims at the centre ray's point at the convergence distance. Mirrored by camera.glsl."""
    side = np.cross(dirs, up)
    length = np.linalg.norm(side, axis=-1, keepdims=True)
    side = np.where(length > 1e-9, side / np.maximum(length, 1e-12), 0.0)
    elevation = np.arcsin(np.clip(np.abs(dirs @ up), 0.0, 1.0))
    lo, hi = stereo.pole_merge
    fade = np.clip((hi - elevation) / max(hi - lo, 1e-6), 0.0, 1.0) if lo < hi else 1.0
    moved = origins + side * (stereo.offset * np.asarray(fade))[..., None]
    if stereo.convergence > 0.0:
        target = origins + dirs * stereo.convergence - moved
        dirs = np.where(np.any(dirs != 0, axis=-1, keepdims=True),
                        target / np.linalg.norm(target, axis=-1, keepdims=True), 0.0)  # fmt: skip
    return moved, dirs
