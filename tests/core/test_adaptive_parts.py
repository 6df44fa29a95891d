"""The pure parts of adaptive sampling (sdf_engine/adaptive.py): which frames take two passes,
the tile apron, and how the passes combine."""

import numpy as np
from spheretracer.sdf_engine import adaptive, frame, shader
from spheretracer.sdf_engine.camera import Camera, Film
from spheretracer.sdf_engine.frame import Frame, Settings

CAMERA = Camera(((1, 0, 0, 0), (0, 0, -1, -5), (0, 1, 0, 0), (0, 0, 0, 1)))


def test_only_frames_with_samples_and_a_threshold_take_two_passes():
    def frame(**settings):
        return Frame(CAMERA, Film(8, 8), Settings(**settings))

    assert adaptive.passes(frame(samples=1)) is None
    assert adaptive.passes(frame(samples=4, adaptive_threshold=0.0)) is None
    assert adaptive.passes(frame(samples=4, probe_slices=2)) is None  # the probe: no picture
    first, rest = adaptive.passes(frame(samples=4))
    assert (first.settings.samples, first.sample_index, first.masked) == (1, 0, False)
    assert (rest.settings.samples, rest.masked) == (4, True)


def test_many_samples_are_drawn_a_range_at_a_time_that_covers_each_once():
    few = Frame(CAMERA, Film(8, 8), Settings(samples=frame.SAMPLES_PER_DRAW))
    assert frame.draws(few) == (few,)
    many = Frame(CAMERA, Film(8, 8), Settings(samples=2 * frame.SAMPLES_PER_DRAW + 3))
    ranges = [d.sample_range for d in frame.draws(many)]
    edges = [0, frame.SAMPLES_PER_DRAW, 2 * frame.SAMPLES_PER_DRAW, many.settings.samples]
    assert ranges == list(zip(edges, edges[1:], strict=False))
    names = [name for name, _ in frame.FIELDS]
    row = sum(count for _, count in frame.FIELDS[: names.index("draw")])
    assert tuple(frame.pack(frame.draws(many)[1])[row][:2]) == ranges[1]
    assert tuple(frame.pack(few)[row][:2]) == (0, few.settings.samples)


def test_the_apron_grows_a_tile_inside_the_film():
    # (two pixels a side, its corner on even coordinates: the film's 2 x 2 quads)
    assert adaptive.apron(0, 0, 16, 16, (40, 20)) == ((0, 0, 18, 18), (0, 0))
    assert adaptive.apron(16, 16, 16, 4, (40, 20)) == ((14, 14, 20, 6), (2, 2))
    assert adaptive.apron(32, 0, 8, 16, (40, 20)) == ((30, 0, 10, 18), (2, 0))
    assert adaptive.apron(7, 5, 8, 8, (40, 20)) == ((6, 4, 11, 11), (1, 1))


def test_marked_pixels_take_the_second_pass_averages_and_keep_the_centre_hit():
    rng = np.random.default_rng(1)
    first = {name: rng.random((3, 4, 4), dtype=np.float32) for name in shader.OUTPUTS}
    rest = {name: rng.random((3, 4, 4), dtype=np.float32) for name in adaptive.SAMPLED}
    mask = np.zeros((3, 4), dtype=np.float32)
    mask[1, 2] = 1.0
    out = adaptive.combine(first, rest, mask)
    for name in shader.OUTPUTS:
        averaged = list(adaptive.SAMPLED.get(name, ()))
        kept = [c for c in range(4) if c not in averaged]
        if name == "emission":
            kept.remove(3)  # the counting build's evaluations: both passes' sum
            np.testing.assert_array_equal(
                out[name][..., 3], first[name][..., 3] + rest[name][..., 3]
            )
        np.testing.assert_array_equal(out[name][..., kept], first[name][..., kept])
        unmarked = mask == 0.0
        np.testing.assert_array_equal(
            out[name][unmarked][:, averaged], first[name][unmarked][:, averaged]
        )
        if averaged:
            np.testing.assert_array_equal(out[name][1, 2, averaged], rest[name][1, 2, averaged])
    assert set(adaptive.SAMPLED) <= set(shader.OUTPUTS)


def test_path_tracing_checks_noise_at_16_samples_and_each_double():
    assert list(adaptive.checkpoints(256)) == [16, 32, 64, 128]
    assert list(adaptive.checkpoints(16)) == []


def test_a_pixel_is_done_when_its_two_halves_agree_and_its_neighbours_too():
    rng = np.random.default_rng(1)
    h, w = 12, 12
    count_then, count = np.full((h, w), 16.0), np.full((h, w), 32.0)
    truth = np.full((h, w, 3), 0.5)
    spread = np.full((h, w, 1), 0.002)  # nearly converged everywhere ...
    spread[6, 6] = 0.3  # ... but one pixel
    then = (truth + spread * rng.standard_normal((h, w, 3))) * 16
    late = (truth + spread * rng.standard_normal((h, w, 3))) * 16
    noisy = adaptive.still_noisy(then + late, count, then, count_then, 0.01)
    assert noisy[6, 6] and noisy[5:8, 5:8].all()  # the noisy pixel and its neighbours
    assert noisy.sum() == 9
    # as Monte Carlo noise, relative to the square root of brightness: 100 times as bright
    # with 10 times the spread reads the same
    bright_then = (100 * truth + 10 * (then / 16 - truth)) * 16
    bright_late = (100 * truth + 10 * (late / 16 - truth)) * 16
    bright = adaptive.still_noisy(bright_then + bright_late, count, bright_then, count_then, 0.01)
    assert np.array_equal(bright, noisy)
