"""bright_blocks against the block means of the bright mask (the direct definition)."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from handle_app.core.imaging.roi import BLOCK_PX, bright_blocks, bright_mask


def _block_means_nonzero(image: np.ndarray, v_min: int) -> np.ndarray:
    height, width = image.shape[:2]
    rows, cols = math.ceil(height / BLOCK_PX), math.ceil(width / BLOCK_PX)
    mask = bright_mask(image, v_min)
    padded = np.zeros((rows * BLOCK_PX, cols * BLOCK_PX), np.uint8)
    padded[:height, :width] = mask
    return cv2.resize(padded, (cols, rows), interpolation=cv2.INTER_AREA) > 0


def _sparse_image(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    image = np.zeros((height, width, 3), np.uint8)
    for _ in range(int(rng.integers(0, 6))):  # single bright channels of single pixels
        image[rng.integers(height), rng.integers(width), rng.integers(3)] = rng.integers(1, 256)
    return image


@pytest.mark.parametrize("v_min", [-1, 0, 1, 40, 128, 255, 256])
def test_blocks_hold_the_bright_pixels(v_min: int) -> None:
    rng = np.random.default_rng(v_min + 10)
    for _ in range(150):
        height, width = (int(v) for v in rng.integers(1, 70, 2))
        image = _sparse_image(rng, height, width)
        np.testing.assert_array_equal(bright_blocks(image, v_min), _block_means_nonzero(image, v_min))
        noisy = rng.integers(0, 256, (height, width, 3), dtype=np.uint8)
        np.testing.assert_array_equal(bright_blocks(noisy, v_min), _block_means_nonzero(noisy, v_min))


def test_a_camera_image_and_a_view_of_one() -> None:
    rng = np.random.default_rng(5)
    image = rng.integers(0, 60, (480, 640, 3), dtype=np.uint8)
    image[100:110, 200:207, 1] = 200
    for array in (image, image[3:400, 5:601]):  # a non-contiguous view, not whole blocks
        blocks = bright_blocks(array, 100)
        np.testing.assert_array_equal(blocks, _block_means_nonzero(array, 100))
        assert blocks.sum() > 0
