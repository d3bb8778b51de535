"""Coverage signal and weights: colour against an independent oracle (``colorsys``), centroids
of discs drawn with exact coverage over black, grey and checked backgrounds against their
true centres."""

from __future__ import annotations

import colorsys

import numpy as np
import pytest

from handle_app.core.imaging.coverage import (
    LINEAR_GAMMA,
    MIN_HUE_SATURATION,
    coverage_axis,
    coverage_signal,
    coverage_weights,
    linear_light,
)
from handle_app.core.imaging.parameters import CentroidMethod, ImagingParameters
from handle_app.core.imaging.segmentation import detect_markers
from handle_app.core.session import ColorThresholds, HsvBound, HsvRange, MarkerColor


def _bgr_of_hue(hue_deg: float, saturation: float = 1.0, value: float = 1.0) -> np.ndarray:
    """(3,) linear BGR of an HSV colour (``colorsys``: the oracle, independent of OpenCV)."""
    r, g, b = colorsys.hsv_to_rgb((hue_deg % 360.0) / 360.0, saturation, value)
    return np.array([b, g, r], dtype=np.float32)


def _signal_of(axis: tuple[float, float, float], bgr: np.ndarray) -> float:
    return float(coverage_signal(np.asarray(bgr, np.float32).reshape(1, 1, 3), axis)[0, 0])


@pytest.mark.parametrize("hue", [0.0, 15.0, 30.0, 60.0, 90.0, 112.0, 150.0, 175.0])
def test_the_axis_points_at_the_thresholds_hue(hue: float) -> None:
    """A colour of the thresholds' hue gives the largest signal; hues 40 degrees away less;
    the opposite hue and grey of any brightness nothing."""
    lo, hi = hue - 5.0, hue + 5.0
    ranges = [(lo, hi, 100.0)] if lo >= 0 else [(lo + 180.0, 180.0, 100.0), (0.0, hi, 100.0)]
    axis = coverage_axis(ranges)
    degrees = 2.0 * hue  # OpenCV hue is half the angle
    own = _signal_of(axis, _bgr_of_hue(degrees))
    assert own > 0.5
    for offset in (-40.0, 40.0):
        assert _signal_of(axis, _bgr_of_hue(degrees + offset)) < own
    assert _signal_of(axis, _bgr_of_hue(degrees + 180.0)) == 0.0
    for grey in (0.0, 0.05, 0.3, 1.0):
        assert abs(_signal_of(axis, np.full(3, grey, np.float32))) < 1e-6


def test_a_mix_with_grey_scales_the_signal() -> None:
    """Linear mixes ``a * marker + (1 - a) * grey`` give ``a`` times the marker's signal."""
    axis = coverage_axis([(25.0, 36.0, 116.0)])  # yellow
    marker = _bgr_of_hue(60.0, 0.9, 0.7)
    for grey in (0.0, 0.1, 0.5):
        for share in (0.0, 0.25, 0.6, 1.0):
            mixed = share * marker + (1.0 - share) * grey
            assert _signal_of(axis, mixed) == pytest.approx(share * _signal_of(axis, marker), abs=1e-6)


def test_a_colour_that_admits_grey_is_told_by_brightness() -> None:
    axis = coverage_axis([(0.0, 180.0, MIN_HUE_SATURATION - 1.0)])
    assert axis == pytest.approx((1 / 3, 1 / 3, 1 / 3))
    assert coverage_axis([]) == pytest.approx((1 / 3, 1 / 3, 1 / 3))
    assert _signal_of(axis, np.full(3, 0.6, np.float32)) == pytest.approx(0.6)


def test_linear_light_inverts_the_encoding() -> None:
    encoded = np.arange(256, dtype=np.uint8).reshape(16, 16, 1).repeat(3, axis=2)
    linear = linear_light(encoded)
    np.testing.assert_allclose(linear[..., 0].ravel(), (np.arange(256) / 255.0) ** LINEAR_GAMMA, rtol=1e-5)


def test_weights_are_the_coverage_of_ring_pixels() -> None:
    signal = np.zeros((5, 5), np.float32)
    signal[1:4, 1:4] = 0.8
    signal[2, 4] = 0.2  # a quarter covered
    signal[0, 0] = 1.5  # brighter than the region: capped at full coverage
    filled = np.zeros((5, 5), np.uint8)
    filled[1:4, 1:4] = 1
    weights = coverage_weights(signal, filled)
    assert weights[2, 2] == pytest.approx(1.0)
    assert weights[2, 4] == pytest.approx(0.25)
    assert weights[0, 0] == pytest.approx(1.0)


YELLOW = _bgr_of_hue(60.0, 0.92, 0.8)
"""Linear BGR of the discs' colour (a yellow marker)."""
YELLOW_THRESHOLDS = ColorThresholds(
    [
        MarkerColor(
            "yellow",
            None,
            [HsvRange(HsvBound(25.0, 116.0, 100.0), HsvBound(36.0, 256.0, 256.0))],
        )
    ]
)


def _background(kind: str, shape: tuple[int, int]) -> np.ndarray:
    """(H, W, 3) linear light: black cloth, a grey wall, a checked wall, or half grey and
    half black (a wall beside the glove)."""
    height, width = shape
    if kind == "black":
        return np.full((height, width, 3), 0.004, np.float32)
    if kind == "grey":
        return np.full((height, width, 3), 0.22, np.float32)
    ys, xs = np.mgrid[0:height, 0:width]
    if kind == "checked":
        light = ((xs // 13 + ys // 13) % 2).astype(np.float32)
        return np.repeat((0.06 + 0.24 * light)[..., None], 3, axis=2)
    half = (xs < width // 2).astype(np.float32)  # the wall left, the glove right
    return np.repeat((0.004 + 0.25 * half)[..., None], 3, axis=2)


def _discs_image(kind: str, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(H, W, 3) uint8 BGR of yellow discs of 3-7 px radius over ``kind``, each pixel mixing
    disc and background by its exact share (16 x 16 samples), and the (n, 2) true centres."""
    rng = np.random.default_rng(seed)
    height, width = 96, 160
    centres, radii = [], []
    for row in range(2):
        for col in range(5):
            centres.append((16 + 32 * col + rng.uniform(-2, 2), 24 + 48 * row + rng.uniform(-2, 2)))
            radii.append(rng.uniform(3.0, 7.0))
    if kind == "wall-and-glove":  # the discs on the wall's edge
        centres = [(width / 2 + rng.uniform(-3, 3), y) for _, y in centres[:3]]
        centres = [(x, 16 + 30 * k) for k, (x, _) in enumerate(centres)]
        radii = radii[:3]
    samples = 16
    offsets = (np.arange(samples) + 0.5) / samples - 0.5
    ys, xs = np.mgrid[0:height, 0:width].astype(np.float64)
    share = np.zeros((height, width))
    for (cx, cy), radius in zip(centres, radii, strict=True):
        for dy in offsets:
            for dx in offsets:
                share += ((xs + dx - cx) ** 2 + (ys + dy - cy) ** 2 <= radius**2) / samples**2
    share = np.clip(share, 0.0, 1.0)[..., None]
    linear = share * YELLOW + (1.0 - share) * _background(kind, (height, width))
    encoded = np.round(255.0 * np.clip(linear, 0.0, 1.0) ** (1.0 / LINEAR_GAMMA)).astype(np.uint8)
    return encoded, np.array(centres)


def _errors(image: np.ndarray, centres: np.ndarray, method: CentroidMethod) -> np.ndarray:
    parameters = ImagingParameters(centroid=method, median_passes=0, split_merged=False)
    found = detect_markers(image, YELLOW_THRESHOLDS, camera=1, parameters=parameters).blobs["yellow"]
    assert len(found) == len(centres)
    blobs = np.array([b.centroid for b in found])
    return np.array([np.min(np.linalg.norm(blobs - c, axis=1)) for c in centres])


@pytest.mark.parametrize("kind", ["black", "grey", "checked", "wall-and-glove"])
def test_coverage_centroid_is_right_on_any_background(kind: str) -> None:
    image, centres = _discs_image(kind, seed=4)
    coverage = _errors(image, centres, CentroidMethod.COVERAGE_WEIGHTED)
    binary = _errors(image, centres, CentroidMethod.BINARY)
    assert coverage.max() < 0.03, coverage  # the V-ratio weights of before: 0.12-0.32 px off on walls
    assert np.median(coverage) <= np.median(binary)


@pytest.mark.parametrize("shape", [(1, 1), (1, 4), (4, 1), (3, 5)])
def test_signals_of_tiny_windows_keep_their_shape(shape: tuple[int, int]) -> None:
    """A tile of one pixel or one row (OpenCV takes a 1 x 1 array for a scalar)."""
    bgr = np.full((*shape, 3), 200, np.uint8)
    bgr[..., 0] = 10
    signal = coverage_signal(linear_light(bgr), coverage_axis([(25.0, 36.0, 116.0)]))
    assert signal.shape == shape and signal.dtype == np.float32
    assert np.all(signal > 0)
