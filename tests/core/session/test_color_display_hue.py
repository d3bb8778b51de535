"""A marker colour's display hue: one hue per colour for every view (swatches, joints, plots)."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.session import HsvRange, MarkerColor
from handle_app.core.session.color_thresholds import HsvBound


def _color(*hues: tuple[float, float]) -> MarkerColor:
    return MarkerColor("c", None, [HsvRange(HsvBound(lo, 80, 80), HsvBound(hi, 256, 256)) for lo, hi in hues])


def _oracle(*hues: tuple[float, float]) -> float:
    """The circular mean of the ranges' middles by complex numbers (0-180 circle)."""
    middles = np.array([(lo + hi) / 2.0 for lo, hi in hues]) * 2.0 * np.pi / 180.0
    return float(np.degrees(np.angle(np.mean(np.exp(1j * middles)))) % 360.0 / 2.0)


@pytest.mark.parametrize(
    "hues",
    [((100, 130),), ((20, 30), (30, 50)), ((0, 10), (170, 180)), ((0, 6), (160, 180)), ((40, 44), (60, 100))],
)
def test_the_display_hue_is_the_circular_mean_of_the_range_middles(hues) -> None:
    hue = _color(*hues).display_hue()
    assert hue is not None and 0.0 <= hue < 180.0
    expected = _oracle(*hues)
    assert min(abs(hue - expected), 180.0 - abs(hue - expected)) < 1e-9


def test_red_either_side_of_zero_is_red() -> None:
    hue = _color((0, 10), (170, 180)).display_hue()
    assert hue is not None and min(hue, 180.0 - hue) < 1e-9


def test_a_colour_without_ranges_has_no_hue() -> None:
    assert _color().display_hue() is None
