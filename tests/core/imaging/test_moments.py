"""Moments of regions: area, centroid, and eccentricity (thesis eq. 2.16) against analytic shapes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from handle_app.core.imaging.moments import eccentricity, region_moments


def ellipse_mask(
    a: float, b: float, angle: float, centre: tuple[float, float], size: int = 120
) -> np.ndarray:
    """Pixels whose centres lie inside the ellipse of semi-axes a, b rotated by angle (rad)."""
    y, x = np.mgrid[0:size, 0:size].astype(np.float64)
    dx, dy = x - centre[0], y - centre[1]
    c, s = math.cos(angle), math.sin(angle)
    u, v = c * dx + s * dy, -s * dx + c * dy
    return ((u / a) ** 2 + (v / b) ** 2 <= 1.0).astype(np.uint8)


def test_formula_on_analytic_ellipse_moments() -> None:
    """For an ellipse mu20 = pi a^3 b / 4 and mu02 = pi a b^3 / 4: eq. 2.16 gives (a / b)^2,
    whatever its orientation (the moments rotate as a tensor)."""
    a, b = 7.0, 3.0
    lam1, lam2 = math.pi * a**3 * b / 4, math.pi * a * b**3 / 4
    for angle in (0.0, 0.4, 1.2):
        c, s = math.cos(angle), math.sin(angle)
        mu20 = lam1 * c * c + lam2 * s * s
        mu02 = lam1 * s * s + lam2 * c * c
        mu11 = (lam1 - lam2) * c * s
        assert eccentricity(mu20, mu02, mu11) == pytest.approx((a / b) ** 2, rel=1e-12)


def test_circle_is_round() -> None:
    for radius in (2.0, 3.5, 10.0, 30.0):
        centred = region_moments(ellipse_mask(radius, radius, 0.0, (60.0, 60.0)))
        assert centred.eccentricity == pytest.approx(1.0, abs=1e-9)  # symmetric pixel sets
        off_grid = region_moments(ellipse_mask(radius, radius, 0.0, (60.3, 59.6)))
        assert 1.0 <= off_grid.eccentricity < 1.0 + 0.15 / radius**2 * 16  # the pixel grid's own shape
        assert off_grid.area == pytest.approx(math.pi * radius**2, rel=0.2 / radius + 0.01)


@pytest.mark.parametrize(("a", "b", "angle"), [(40.0, 20.0, 0.0), (36.0, 12.0, 0.7), (27.0, 15.0, 2.0)])
def test_rasterised_ellipse(a: float, b: float, angle: float) -> None:
    centre = (97.25, 101.6)
    m = region_moments(ellipse_mask(a, b, angle, centre, size=200))
    assert m.eccentricity == pytest.approx((a / b) ** 2, rel=0.01)
    assert m.centroid == pytest.approx(centre, abs=0.05)


def test_origin_and_weights() -> None:
    mask = np.zeros((10, 10), np.uint8)
    mask[2:5, 3:7] = 1  # x 3..6, y 2..4
    m = region_moments(mask, origin=(100, 200))
    assert m.area == 12
    assert m.centroid == pytest.approx((104.5, 203.0))
    weights = np.zeros((10, 10), np.float32)
    weights[2:5, 6] = 1.0  # all weight on the column x = 6
    weighted = region_moments(mask, origin=(100, 200), weights=weights)
    assert weighted.centroid == pytest.approx((106.0, 203.0))
    assert weighted.area == m.area and weighted.mu20 == m.mu20


def test_degenerate_and_empty() -> None:
    line = np.zeros((5, 9), np.uint8)
    line[2, 1:8] = 1
    m = region_moments(line)
    assert m.eccentricity > 40  # a one-pixel line: only the pixels' own width keeps it finite
    assert math.isinf(eccentricity(4.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="empty"):
        region_moments(np.zeros((4, 4), np.uint8))
