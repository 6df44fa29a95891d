"""Camera and film on plain data: Blender's view plane (sensor fit, shift, pixel aspect) and
the primary rays through pixel centres. The GLSL in `glsl/camera.glsl` mirrors `rays()`. The
viewport builds its camera from explicit view and projection matrices (`camera_from_matrices`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Camera:
    matrix_world: tuple[tuple[float, ...], ...]  # 4x4, camera looks down its local -Z
    type: str = 'PERSP'  # 'PERSP' or 'ORTHO'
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
    # a pinhole), the distance along the view axis that is in focus, the aperture's blades
    # (under 3: round) and their rotation, and the anamorphic ratio (x shrinks by it)
    aperture_radius: float = 0.0
    focus_distance: float = 10.0
    aperture_blades: int = 0
    aperture_rotation: float = 0.0
    aperture_ratio: float = 1.0


@dataclass(frozen=True)
class Film:
    width: int  # pixels, after the resolution percentage
    height: int
    pixel_aspect_x: float = 1.0
    pixel_aspect_y: float = 1.0


def view_plane(cam: Camera, film: Film) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) of the image in camera space: on the plane z = -1 for a
    perspective camera, in scene units for an orthographic one. The fitted sensor dimension
    spans `sensor / lens` (or `ortho_scale`); the other follows the film's physical aspect."""
    if cam.plane is not None:
        return cam.plane
    w, h = film.width, film.height
    ycor = film.pixel_aspect_y / film.pixel_aspect_x
    if cam.sensor_fit == 'AUTO':
        sensor = cam.sensor_width
        horizontal = film.pixel_aspect_x * w >= film.pixel_aspect_y * h
    else:
        horizontal = cam.sensor_fit == 'HORIZONTAL'
        sensor = cam.sensor_width if horizontal else cam.sensor_height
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
    the viewport writes for overlays. Mirrors the depth pass in blender/viewport.py."""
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

    -> origins (H, W, 3), unit directions (H, W, 3), t_start (H, W) at the near clip plane,
    and depth_per_t (H, W): planar depth along the view axis per unit of ray length."""
    xmin, xmax, ymin, ymax = view_plane(cam, film)
    px = xmin + (np.arange(film.width) + 0.5) / film.width * (xmax - xmin)
    py = ymin + (np.arange(film.height) + 0.5) / film.height * (ymax - ymin)
    x, y = np.meshgrid(px, py)  # (H, W), row 0 = bottom
    rows = camera_rows(cam)
    basis, origin = rows[:, :3], rows[:, 3]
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
