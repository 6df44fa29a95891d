"""Blender's camera conventions on plain data: sensor fit, shift, pixel aspect, orthographic."""

import math

import numpy as np
import pytest
from spheretracer.sdf_engine.camera import Camera, Film, rays, view_plane

IDENTITY = ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))


def test_a_50mm_lens_on_a_36mm_sensor_spans_36_over_50_horizontally():
    xmin, xmax, ymin, ymax = view_plane(Camera(IDENTITY), Film(1920, 1080))
    assert xmax - xmin == pytest.approx(36 / 50)
    assert ymax - ymin == pytest.approx(36 / 50 * 1080 / 1920)


def test_auto_fit_uses_the_longer_side_of_a_portrait_frame():
    xmin, xmax, ymin, ymax = view_plane(Camera(IDENTITY), Film(1080, 1920))
    assert ymax - ymin == pytest.approx(36 / 50)


def test_vertical_fit_uses_the_sensor_height():
    cam = Camera(IDENTITY, sensor_fit='VERTICAL', sensor_height=24.0)
    xmin, xmax, ymin, ymax = view_plane(cam, Film(1920, 1080))
    assert ymax - ymin == pytest.approx(24 / 50)


def test_shift_moves_the_frame_by_a_fraction_of_the_fitted_width():
    base = view_plane(Camera(IDENTITY), Film(200, 100))
    shifted = view_plane(Camera(IDENTITY, shift_x=0.25, shift_y=-0.1), Film(200, 100))
    width = base[1] - base[0]
    assert shifted[0] - base[0] == pytest.approx(0.25 * width)
    assert shifted[2] - base[2] == pytest.approx(-0.1 * width)


def test_wide_pixels_squeeze_the_vertical_extent():
    square = view_plane(Camera(IDENTITY), Film(200, 100))
    wide = view_plane(Camera(IDENTITY), Film(200, 100, pixel_aspect_x=2.0))
    assert (wide[3] - wide[2]) == pytest.approx((square[3] - square[2]) / 2)


def test_orthographic_scale_is_the_fitted_extent_in_scene_units():
    xmin, xmax, _, _ = view_plane(Camera(IDENTITY, type='ORTHO', ortho_scale=7.0), Film(64, 32))
    assert xmax - xmin == pytest.approx(7.0)


def test_rays_are_unit_length_and_the_centre_ray_looks_down_minus_z():
    origins, dirs, t_start, depth_per_t = rays(Camera(IDENTITY), Film(65, 33))
    assert np.allclose(np.linalg.norm(dirs, axis=-1), 1.0)
    assert np.allclose(dirs[16, 32], (0, 0, -1))
    assert t_start[16, 32] == pytest.approx(0.1)
    assert np.all(depth_per_t <= 1.0)


def test_camera_rotation_and_scale_in_the_world_matrix():
    # Rotated 90 degrees about X: -Z turns into +Y. A scale of 2 must not stretch the rays.
    c, s = math.cos(math.pi / 2), math.sin(math.pi / 2)
    m = ((2, 0, 0, 1), (0, 2 * c, -2 * s, 2), (0, 2 * s, 2 * c, 3), (0, 0, 0, 1))
    origins, dirs, _, _ = rays(Camera(m), Film(3, 3))
    assert np.allclose(origins[1, 1], (1, 2, 3))
    assert np.allclose(dirs[1, 1], (0, 1, 0), atol=1e-9)
