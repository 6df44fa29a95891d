"""The numpy reference tracer against closed-form ray-sphere intersections."""

import numpy as np
from spheretracer.sdf_engine.camera import Camera, Film, rays
from spheretracer.sdf_engine.frame import Settings
from spheretracer.sdf_engine.ir import node
from spheretracer.sdf_engine.reference import MISS_DEPTH, trace

LOOK_Y = ((1, 0, 0, 0), (0, 0, -1, -5), (0, 1, 0, 0), (0, 0, 0, 1))  # at y = -5, looking at +Y


def test_sphere_hits_and_depths_match_the_analytic_intersection():
    cam, film = Camera(LOOK_Y, lens=35.0), Film(48, 27)
    result = trace(node("sphere", radius=1.3), cam, film, Settings(epsilon=1e-5))
    origins, dirs, _, depth_per_t = rays(cam, film)
    b = np.sum(origins * dirs, axis=-1)
    disc = b * b - (np.sum(origins * origins, axis=-1) - 1.3**2)
    analytic_hit = disc > 0
    t = -b - np.sqrt(np.maximum(disc, 0))
    # Pixels whose rays only graze the sphere may take the whole step budget; allow a rim.
    agree = result.hit == analytic_hit
    assert agree.mean() > 0.99
    both = result.hit & analytic_hit
    # A hit stops within eps * t of the surface; along a grazing ray that is eps * t / cos,
    # so the rim is looser than the centre.
    error = np.abs(result.depth[both] / (t * depth_per_t)[both] - 1)
    assert error.max() < 1e-3 and np.median(error) < 2e-5
    assert np.all(result.depth[~result.hit] == np.float32(MISS_DEPTH))
    assert result.hit.sum() > 100


def test_materials_follow_the_nearer_body_of_a_union():
    red = node(
        "material", node("transform", node("sphere"), location=(-0.8, 0, 0)), base_color=(1, 0, 0)
    )
    blue = node(
        "material", node("transform", node("sphere"), location=(0.8, 0, 0)), base_color=(0, 0, 1)
    )
    result = trace(node("union", red, blue), Camera(LOOK_Y), Film(40, 20))
    left, right = result.material[:, :20], result.material[:, 20:]
    assert set(np.unique(left[result.hit[:, :20]])) == {1}
    assert set(np.unique(right[result.hit[:, 20:]])) == {2}
