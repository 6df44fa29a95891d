"""What a viewport looks at: View (matrices, size, border, panorama, lens) and its maths from
Blender's region data. Imports the core's camera maths and extract; no GPU."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..camera import Film, view_plane
from . import extract


@dataclass(frozen=True)
class View:
    """What to draw: matrices as nested tuples (rows), the framebuffer size, and the part of it
    to trace (a render border) at 1/pixel_size of its resolution."""

    view_matrix: tuple  # 4x4, world -> camera
    projection: tuple  # 4x4 OpenGL projection (RegionView3D.window_matrix)
    width: int
    height: int
    border: tuple[int, int, int, int] | None = None  # (x, y, w, h) in framebuffer pixels
    pixel_size: int = 1
    # Looking through a panoramic camera: that camera, and its frame (x0, y0, x1, y1) in
    # framebuffer pixels, which its image fills as a final render's; the pixels around the
    # frame continue its mapping (as Cycles draws them). The matrices then only place overlays.
    panorama: tuple | None = None
    # Looking through a camera with Depth of Field (depth_of_field()): its lens, as Cycles'
    # viewport blurs it; the progressive samples converge the blur.
    lens: tuple | None = None

    @property
    def rect(self) -> tuple[int, int, int, int]:
        return self.border or (0, 0, self.width, self.height)

    def target_size(self, scale: float = 1.0) -> tuple[int, int]:
        _, _, w, h = self.rect
        f = self.pixel_size * scale
        return max(1, math.ceil(w / f)), max(1, math.ceil(h / f))


def _rows(matrix) -> tuple:
    return tuple(tuple(float(v) for v in row) for row in matrix)


def border_rect(frame, border, size) -> tuple[int, int, int, int] | None:
    """Region pixels (x, y, w, h) of `border` = (min x, min y, max x, max y), fractions of the
    pixel rectangle `frame` = (x0, y0, x1, y1), clipped to a region of `size`; None if empty."""
    x0, y0, x1, y1 = frame
    lo_x = max(0, round(x0 + border[0] * (x1 - x0)))
    lo_y = max(0, round(y0 + border[1] * (y1 - y0)))
    hi_x = min(size[0], round(x0 + border[2] * (x1 - x0)))
    hi_y = min(size[1], round(y0 + border[3] * (y1 - y0)))
    if hi_x <= lo_x or hi_y <= lo_y:
        return None
    return (lo_x, lo_y, hi_x - lo_x, hi_y - lo_y)


def _camera_frame(scene, rv3d, size) -> tuple[float, float, float, float]:
    """The scene camera's frame in region pixels, as camera view draws it."""
    cam = scene.camera
    corners = [cam.matrix_world @ v for v in cam.data.view_frame(scene=scene)]
    xs, ys = [], []
    for corner in corners:
        clip = rv3d.perspective_matrix @ corner.to_4d()
        xs.append((clip.x / clip.w * 0.5 + 0.5) * size[0])
        ys.append((clip.y / clip.w * 0.5 + 0.5) * size[1])
    return min(xs), min(ys), max(xs), max(ys)


def panorama_region_plane(camera, frame, size) -> tuple[float, float, float, float]:
    """The view plane over a region of `size` pixels of a panoramic camera whose image fills
    the region's rectangle `frame` = (x0, y0, x1, y1): the image's plane, extended linearly."""
    x0, y0, x1, y1 = frame
    film = Film(max(1, round(x1 - x0)), max(1, round(y1 - y0)))
    xmin, xmax, ymin, ymax = view_plane(camera, film)
    sx, sy = (xmax - xmin) / max(x1 - x0, 1e-9), (ymax - ymin) / max(y1 - y0, 1e-9)
    return (xmin - x0 * sx, xmin + (size[0] - x0) * sx, ymin - y0 * sy, ymin + (size[1] - y0) * sy)


def depth_of_field(camera) -> tuple | None:
    """A camera's thin lens (aperture radius, focus distance, blades, rotation, ratio), or None
    without Depth of Field."""
    if camera.aperture_radius <= 0.0:
        return None
    return (
        camera.aperture_radius,
        camera.focus_distance,
        camera.aperture_blades,
        camera.aperture_rotation,
        camera.aperture_ratio,
    )


def view_from_context(context, scene, pixel_size: int = 1) -> View:
    """The View of a 3D viewport region: its matrices; a render border in camera view (the
    scene's Render Region) or in other views (the viewport's own); a panoramic camera looked
    through."""
    region, rv3d, space = context.region, context.region_data, context.space_data
    size = (region.width, region.height)
    border = panorama = lens = None
    if rv3d.view_perspective == 'CAMERA' and scene.camera is not None:
        r = scene.render
        is_camera = scene.camera.type == 'CAMERA'
        pano = is_camera and scene.camera.data.type == 'PANO'
        frame = _camera_frame(scene, rv3d, size) if r.use_border or pano else None
        if r.use_border:
            border = border_rect(
                frame, (r.border_min_x, r.border_min_y, r.border_max_x, r.border_max_y), size
            )
        if pano:
            panorama = (extract.camera_of(context.evaluated_depsgraph_get()), frame)
        elif is_camera and scene.camera.data.dof.use_dof:
            lens = depth_of_field(extract.camera_of(context.evaluated_depsgraph_get()))
    elif rv3d.view_perspective != 'CAMERA' and space.use_render_border:
        border = border_rect(
            (0, 0, *size),
            (
                space.render_border_min_x,
                space.render_border_min_y,
                space.render_border_max_x,
                space.render_border_max_y,
            ),
            size,
        )
    return View(
        _rows(rv3d.view_matrix),
        _rows(rv3d.window_matrix),
        *size,
        border,
        max(1, pixel_size),
        panorama,
        lens,
    )
