"""The centre of one disc in the union of two, against a rasterised union (oracle)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from handle_app.core.stereo.overlapping_discs import lens, target_centre, union_centroid

STEP = 0.02
"""Grid spacing (px) of the rasterised oracle."""


def raster(centres: list[np.ndarray], radii: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """(M, 2) grid points inside each disc, per disc (a boolean (M,) mask) and the points."""
    low = np.min([c - r for c, r in zip(centres, radii, strict=True)], axis=0)
    high = np.max([c + r for c, r in zip(centres, radii, strict=True)], axis=0)
    xs, ys = np.meshgrid(np.arange(low[0], high[0], STEP), np.arange(low[1], high[1], STEP))
    grid = np.column_stack([xs.ravel(), ys.ravel()]) + STEP / 2
    inside = np.array([np.hypot(*(grid - c).T) < r for c, r in zip(centres, radii, strict=True)])
    return grid, inside


@pytest.mark.parametrize(
    ("distance", "radius_a", "radius_b"), [(5.0, 7.0, 6.0), (10.0, 7.0, 7.0), (2.0, 7.0, 4.0)]
)
def test_lens_area_and_centroid(distance: float, radius_a: float, radius_b: float) -> None:
    a, b = np.zeros(2), np.array([distance, 0.0])
    grid, inside = raster([a, b], [radius_a, radius_b])
    both = inside[0] & inside[1]
    area, along = lens(distance, radius_a, radius_b)
    assert area == pytest.approx(both.sum() * STEP**2, rel=2e-3)
    assert along == pytest.approx(grid[both, 0].mean(), abs=0.01)
    assert lens(radius_a + radius_b + 0.1, radius_a, radius_b) == (0.0, 0.0)


@pytest.mark.parametrize("distance", [3.0, 6.0, 9.0, 13.0, 16.0])
def test_target_centre_of_a_rasterised_union(distance: float) -> None:
    """Two wrist markers' images a few pixels apart, as the fist's wrist fixture shows them
    side on: the union's centroid lies pixels off the target's centre; solved back, the
    centre is within a few hundredths of a pixel."""
    target, other = np.array([3.0, -2.0]), np.array([3.0, -2.0]) + distance * np.array([0.8, 0.6])
    radii = [7.3, 6.8]
    grid, inside = raster([target, other], radii)
    observed = grid[inside[0] | inside[1]].mean(axis=0)
    if distance < 14.0:
        assert np.hypot(*(observed - target)) > 1.0  # the bias this removes
    np.testing.assert_allclose(union_centroid(target, radii[0], other, radii[1]), observed, atol=0.01)
    np.testing.assert_allclose(target_centre(observed, radii[0], other, radii[1]), target, atol=0.03)


def test_disjoint_discs_keep_the_observed_centroid() -> None:
    other = np.array([40.0, 0.0])
    observed = (math.pi * 49 * np.zeros(2) + math.pi * 36 * other) / (math.pi * 85)
    np.testing.assert_allclose(target_centre(observed, 7.0, other, 6.0), np.zeros(2), atol=1e-9)
