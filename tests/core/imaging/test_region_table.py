"""All regions measured at once equal each region measured alone (moments, coverage centroid)."""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
import pytest

from handle_app.core.imaging.coverage import CoverageImage, coverage_axis
from handle_app.core.imaging.mask_mosaic import MaskWindow, mask_mosaic
from handle_app.core.imaging.moments import PIXEL_SPREAD, region_moments
from handle_app.core.imaging.region_table import region_table
from handle_app.core.imaging.segmentation import _coverage_centroid


def scene(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mask, unclosed, signal): discs, rings and bars, some touching the border, some close
    together, and a random float32 coverage signal."""
    rng = np.random.default_rng(seed)
    height, width = 120, 160
    mask = np.zeros((height, width), np.uint8)
    for _ in range(14):
        centre = (int(rng.integers(-3, width + 3)), int(rng.integers(-3, height + 3)))
        kind = rng.random()
        if kind < 0.6:
            cv2.circle(mask, centre, int(rng.integers(1, 9)), 255, -1)
        elif kind < 0.8:  # a ring: a hole inside its outer contour
            cv2.circle(mask, centre, int(rng.integers(5, 10)), 255, 2)
        else:
            cv2.rectangle(mask, centre, (centre[0] + int(rng.integers(1, 20)), centre[1] + 2), 255, -1)
    unclosed = np.where(rng.random(mask.shape) < 0.9, mask, 0).astype(np.uint8)
    signal = rng.random(mask.shape).astype(np.float32)
    return mask, unclosed, signal


def regions_alone(mask: np.ndarray, unclosed: np.ndarray, signal: np.ndarray) -> list[dict[str, Any]]:
    """The reference: each outer contour drawn filled on its own and measured alone."""
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    padded = cv2.copyMakeBorder(signal, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
    found = []
    for contour in contours:
        x, y, w, h = cv2.boundingRect(contour)
        region = np.zeros((h + 2, w + 2), np.uint8)
        cv2.drawContours(region, [contour], -1, 1, thickness=cv2.FILLED, offset=(1 - x, 1 - y))
        local = region[1:-1, 1:-1]
        moments = region_moments(local, origin=(x, y))
        coverage = _coverage_centroid(region, padded[y : y + h + 2, x : x + w + 2])
        window = unclosed[y : y + h, x : x + w]
        found.append(
            {
                "bbox": (x, y, w, h),
                "area": moments.area,
                "centroid": moments.centroid,
                "mu": (moments.mu20, moments.mu02, moments.mu11),
                "coverage": None if coverage is None else (x - 1 + coverage[0], y - 1 + coverage[1]),
                "inside": cv2.countNonZero(cv2.bitwise_and(window, window, mask=local)),
                "filled": local > 0,
            }
        )
    return found


@pytest.mark.parametrize("seed", range(6))
def test_table_equals_regions_measured_alone(seed: int) -> None:
    mask, unclosed, signal = scene(seed)
    table = region_table(mask, unclosed=unclosed, coverage=signal)
    binary = region_table(mask, unclosed=unclosed)
    reference = {r["bbox"]: r for r in regions_alone(mask, unclosed, signal)}
    assert len(table) == len(reference) > 5
    checked_coverage = 0
    for k in range(len(table)):
        x, y, w, h = (int(v) for v in table.bbox[k])
        alone = reference[(x, y, w, h)]
        assert table.area[k] == alone["area"]
        np.testing.assert_allclose(binary.centroid[k] + (x, y), alone["centroid"], atol=1e-9)
        np.testing.assert_allclose(
            (table.mu20[k], table.mu02[k], table.mu11[k]), alone["mu"], rtol=1e-9, atol=1e-9
        )
        assert table.inside[k] == alone["inside"]
        np.testing.assert_array_equal(table.region(k), alone["filled"])
        if not table.shared[k] and alone["coverage"] is not None:
            np.testing.assert_allclose(table.centroid[k] + (x, y), alone["coverage"], atol=1e-9)
            checked_coverage += 1
    assert checked_coverage >= len(table) // 2


@pytest.mark.parametrize("seed", range(4))
def test_a_coverage_canvas_gives_the_table_of_its_signal_bit_for_bit(seed: int) -> None:
    """The signal computed per colour over the regions' boxes only equals the signal of each
    mosaic tile computed whole first (the mosaic's way before): same table, every bit."""
    rng = np.random.default_rng(100 + seed)
    windows = []
    for key in range(2):
        mask, unclosed, _ = scene(2 * seed + key)
        windows.append(MaskWindow(key, mask, unclosed))
    bgr = rng.integers(0, 256, (*windows[0].closed.shape, 3), dtype=np.uint8)
    axes = [coverage_axis([(25.0, 36.0, 116.0)]), coverage_axis([(169.0, 180.0, 124.0), (0.0, 1.0, 124.0)])]
    image = CoverageImage.of(bgr, axes)
    mosaic = mask_mosaic(windows, coverage=image)
    assert mosaic is not None and mosaic.coverage is not None
    signal = np.zeros(mosaic.closed.shape, dtype=np.float32)
    for tile in mosaic.tiles:
        part = signal[: tile.y1 - tile.y0, tile.canvas_x : tile.canvas_x + tile.x1 - tile.x0]
        part[...] = image.signal(tile.key, tile.x0, tile.y0, tile.x1, tile.y1)
    computed = region_table(mosaic.closed, unclosed=mosaic.unclosed, coverage=mosaic.coverage)
    given = region_table(mosaic.closed, unclosed=mosaic.unclosed, coverage=signal)
    assert len(computed) == len(given) > 10
    for name in ("area", "centroid", "mu20", "mu02", "mu11", "inside", "bbox", "shared"):
        np.testing.assert_array_equal(getattr(computed, name), getattr(given, name), err_msg=name)
    for k in range(len(computed)):
        np.testing.assert_array_equal(computed.region(k), given.region(k))


def test_close_regions_are_flagged_shared() -> None:
    mask = np.zeros((40, 60), np.uint8)
    mask[10:20, 10:20] = 255
    mask[10:20, 21:30] = 255  # one column apart: that column is in both rings
    mask[30:35, 50:55] = 255  # far from both
    table = region_table(mask, unclosed=mask)
    by_left = {int(table.bbox[k, 0]): bool(table.shared[k]) for k in range(len(table))}
    assert by_left == {10: True, 21: True, 50: False}


def test_holes_are_filled_and_a_region_inside_a_hole_belongs_to_it() -> None:
    mask = np.zeros((50, 50), np.uint8)
    cv2.circle(mask, (25, 25), 15, 255, 2)
    mask[24:27, 24:27] = 255  # inside the ring's hole
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    filled = np.zeros_like(mask)
    cv2.drawContours(filled, contours, -1, 255, thickness=cv2.FILLED)
    table = region_table(mask, unclosed=mask)
    assert len(table) == 1
    assert table.area[0] == cv2.countNonZero(filled)
    assert table.inside[0] == cv2.countNonZero(mask)
    # a filled disc's spread: mu20 / area ~ r^2 / 4 (plus the pixel spread, included)
    radius = 16.0
    assert abs(table.mu20[0] / table.area[0] - radius**2 / 4) < 0.1 * radius**2 / 4
    assert PIXEL_SPREAD > 0


def test_empty_mask_gives_an_empty_table() -> None:
    mask = np.zeros((10, 12), np.uint8)
    table = region_table(mask, unclosed=mask, coverage=mask.astype(np.float32))
    assert len(table) == 0
    assert table.centroid.shape == (0, 2)


def test_two_regions_with_two_free_columns_between_are_not_shared() -> None:
    mask = np.zeros((30, 40), np.uint8)
    mask[10:20, 5:15] = 255
    mask[10:20, 17:25] = 255  # columns 15 and 16 free: each in one ring only
    table = region_table(mask, unclosed=mask)
    assert not table.shared.any()
