"""The image pool (sdf_engine/shading/images.py): slots that stay put while the texels move,
a memory limit that says what is needed, the texels as the GPU reads them, and Cycles'
sampling rules at a few points worked out by hand."""

import numpy as np
import pytest
from spheretracer.sdf_engine.shading import images
from spheretracer.sdf_engine.shading.images import ImageError, ImagePool


def _pixels(width, height, value=0.5):
    out = np.full((height, width, 4), value, np.float32)
    out[..., 3] = 1.0
    return out


def test_an_image_is_held_once_and_its_slot_names_it():
    pool = ImagePool()
    a = pool.add("a", "A", _pixels(3, 2))
    assert pool.add("a", "A", _pixels(3, 2)) == a
    assert pool.name_of(a) == "A" and pool.name_of(pool.missing) is None
    table, as_bytes, floats = pool.arrays()
    # (after the missing image's row; straight alpha, Blender's default, held premultiplied)
    # (and its mip levels, 3 x 2, 2 x 1, 1 x 1: their count above the flags' bits)
    assert table[0, a].tolist() == [1.0, 3.0, 2.0, float(images.ASSOCIATED | 3 << 3)]
    assert floats.shape[1:] == (images.WIDTH, 4) and as_bytes.dtype == np.uint8


def test_eight_bit_images_keep_their_values_exactly_and_premultiply_as_integers():
    pool = ImagePool()
    pixels = np.array([[[200 / 255, 100 / 255, 3 / 255, 128 / 255]]], np.float32)
    slot = pool.add("b", "B", pixels, srgb=True, alpha='STRAIGHT', byte=True)
    entry = pool.entry(slot)
    assert entry.flags == images.SRGB | images.ASSOCIATED | images.BYTES | 1 << 3
    # floor(200 * 128 / 255) = 100, floor(100 * 128 / 255) = 50, floor(3 * 128 / 255) = 1
    assert np.allclose(entry.pixels[0, 0] * 255, [100, 50, 1, 128])
    _, as_bytes, _ = pool.arrays()
    assert as_bytes[entry.row, 0].tolist() == [100, 50, 1, 128]


def test_images_nobody_asks_for_again_make_room_and_the_others_keep_their_slots():
    side = 256  # (256 x 256 floats and their mip levels: 4/3 MiB)
    pool = ImagePool(limit_bytes=4 * 2**20 + 2**18)  # (three, and the missing image's row)
    first = pool.add("1", "one", _pixels(side, side, 0.1))
    second = pool.add("2", "two", _pixels(side, side, 0.2))
    pool.begin()  # a new reading asks for the second only
    assert pool.slot("2") == second
    third = pool.add("3", "three", _pixels(side, side, 0.3))
    fourth = pool.add("4", "four", _pixels(side, side, 0.4))
    assert pool.slot("1") is None, "the first gave its room"
    assert len({second, third, fourth}) == 3
    assert first in (third, fourth), "and its slot"
    table, _, floats = pool.arrays()
    for slot, value in ((second, 0.2), (third, 0.3), (fourth, 0.4)):
        row = int(table[0, slot, 0])
        assert floats[row, 0, 0] == pytest.approx(value), "each slot finds its own texels"
    with pytest.raises(ImageError, match=r"\"five\" \(256 x 256, 1 MiB\) does not fit in the 4"):
        pool.add("5", "five", _pixels(side, side))


def test_a_painted_image_replaces_its_earlier_state_and_the_others_keep_their_texels():
    pool = ImagePool()
    old = pool.add(("paint", 0), "Canvas", _pixels(2, 2, 0.1))
    after = pool.add("after", "After", _pixels(3, 3, 0.5))  # (its rows follow the canvas's)
    pool.begin()
    assert pool.slot("after") == after
    new = pool.add(("paint", 1), "Canvas", _pixels(2, 2, 0.9))
    assert new == old and pool.slot(("paint", 0)) is None
    assert pool.entry(new).pixels[0, 0, 0] == pytest.approx(0.9)
    table, _, floats = pool.arrays()  # (the canvas's old rows a gap: the others stay put)
    for slot, value in ((after, 0.5), (new, 0.9)):
        assert floats[int(table[0, slot, 0]), 0, 0] == pytest.approx(value)


def test_a_slot_that_holds_nothing_reads_magenta():
    pool = ImagePool()
    magenta = images.sample(pool.entry(41), np.array([[0.5, 0.5]]), 'Linear', 'REPEAT')
    assert magenta[0].tolist() == [1.0, 0.0, 1.0, 1.0]


def test_sampling_follows_cycles_rules_at_points_worked_by_hand():
    pool = ImagePool()
    row = np.array([[[0.0, 0, 0, 1], [1.0, 0, 0, 1]]], np.float32)  # two texels, 0 and 1
    e = pool.entry(pool.add("row", "row", row))
    at = np.array([[0.25, 0.5], [0.5, 0.5], [0.875, 0.5], [-0.25, 0.5]])

    def red(interpolation, extension):
        return images.sample(e, at, interpolation, extension)[:, 0].round(6).tolist()

    assert red('Closest', 'REPEAT') == [0.0, 1.0, 1.0, 1.0]
    # texel centres at 0.25 and 0.75: halfway at 0.5; Repeat takes -0.25 to 0.75
    assert red('Linear', 'REPEAT') == [0.0, 0.5, 0.75, 1.0]
    assert red('Linear', 'EXTEND') == [0.0, 0.5, 1.0, 0.0]
    assert red('Linear', 'CLIP')[:3] == [0.0, 0.5, 0.75] and red('Linear', 'CLIP')[3] == 0.0
    assert red('Linear', 'MIRROR') == [0.0, 0.5, 1.0, 0.0]
    # the cubic B-spline at a texel centre: 1/6 of each neighbour, 2/3 of its own
    assert red('Cubic', 'REPEAT')[0] == pytest.approx(1 / 6 + 1 / 6)


def test_mip_levels_halve_to_one_texel_and_average_in_linear_light():
    pixels = np.zeros((4, 5, 4), np.float32)
    pixels[:, ::2, :3] = 1.0  # white and black columns
    pixels[..., 3] = 1.0
    levels = images.mip_levels(pixels, srgb=True, byte=True)
    assert [level.shape[:2] for level in levels] == [(4, 5), (2, 3), (1, 2), (1, 1)]
    # half white in linear light is sRGB 0.735 (188 / 255), not 0.5
    assert levels[1][0, 0, 0] * 255 == pytest.approx(188)
