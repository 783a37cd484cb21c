"""hid's PNG encoder read back by PIL (an independent decoder) pixel for pixel."""

import io

import numpy as np
import pytest
from PIL import Image

from hid.reports.png_encode import encode_rgb


def _decoded(png: bytes) -> np.ndarray:
    with Image.open(io.BytesIO(png)) as im:
        assert im.mode == "RGB" and im.info.get("interlace", 0) == 0
        return np.asarray(im)


@pytest.mark.parametrize("shape", [(1, 1), (1, 7), (5, 1), (37, 53), (300, 200)])
@pytest.mark.parametrize("level", [1, 3, 9])
def test_random_pixels_round_trip(shape, level):
    px = np.random.default_rng(sum(shape) + level).integers(0, 256, (*shape, 3),
                                                            dtype=np.uint8)
    assert np.array_equal(_decoded(encode_rgb(px, level)), px)


def test_a_plot_like_image_round_trips_and_compresses():
    px = np.full((400, 600, 3), 255, np.uint8)
    px[100:300, 50] = (31, 95, 168)              # an axis line
    px[200, 50:550] = (208, 72, 26)              # a curve's row
    png = encode_rgb(px)
    assert np.array_equal(_decoded(png), px)
    assert len(png) < px.nbytes / 50


def test_wrong_pixels_are_refused():
    with pytest.raises(ValueError, match="pixels"):
        encode_rgb(np.zeros((4, 4, 4), np.uint8))
    with pytest.raises(ValueError, match="pixels"):
        encode_rgb(np.zeros((4, 4, 3), float))
