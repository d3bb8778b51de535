"""Multiple thresholding of an HSV image by a colour's lower/upper pairs (thesis 2.4.1).

The session format's bounds are real numbers, lower inclusive and upper exclusive, hue
on 0-180 and saturation/value on 0-256 (so an upper bound of 256 means "no upper
bound"). An 8-bit HSV image holds integers (hue 0-179), so a pixel value ``p`` lies in
``[lower, upper)`` exactly when ``ceil(lower) <= p <= ceil(upper) - 1``: those
inclusive integer bounds are what ``cv2.inRange`` gets. A hue range across 0 is
written as two pairs (red: 173-180 and 0-8); the colour's mask is the union of its pairs.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import cv2
import numpy as np

from handle_app.core.imaging.coverage import CoverageAxis, coverage_axis
from handle_app.core.session.color_thresholds import ColorThresholds, HsvRange, MarkerColor

_CHANNEL_MAX = (179, 255, 255)  # OpenCV 8-bit HSV: hue 0-179, saturation and value 0-255


@dataclass(frozen=True)
class IntegerRange:
    """Inclusive 8-bit bounds (hue, saturation, value) of one lower/upper pair."""

    lower: tuple[int, int, int]
    upper: tuple[int, int, int]

    @property
    def empty(self) -> bool:
        """True where no 8-bit pixel can lie in the range."""
        return any(lo > hi for lo, hi in zip(self.lower, self.upper, strict=True))


def integer_range(hsv_range: HsvRange) -> IntegerRange:
    """The inclusive 8-bit bounds equal to ``[lower, upper)`` on integer pixel values."""
    return _integer_bounds(hsv_range.lower.as_tuple(), hsv_range.upper.as_tuple())


@functools.lru_cache(maxsize=1024)
def _integer_bounds(lower: tuple[float, float, float], upper: tuple[float, float, float]) -> IntegerRange:
    """:func:`integer_range` of the bounds (cached: the image stage asks for every image)."""
    low = tuple(max(0, math.ceil(v)) for v in lower)
    high = tuple(min(top, math.ceil(v) - 1) for v, top in zip(upper, _CHANNEL_MAX, strict=True))
    return IntegerRange(lower=low, upper=high)  # type: ignore[arg-type]


@dataclass(frozen=True)
class ColorMatcher:
    """A colour's thresholds prepared for 8-bit HSV images, and the projection of linear
    light that measures its markers' coverage (:func:`~handle_app.core.imaging.coverage.coverage_axis`)."""

    name: str
    ranges: tuple[IntegerRange, ...]
    coverage_axis: CoverageAxis = (1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0)

    @classmethod
    def of(cls, color: MarkerColor) -> ColorMatcher:
        """The matcher of ``color`` (ranges no 8-bit pixel can meet are dropped)."""
        return _matcher(*_color_key(color))

    @property
    def min_value(self) -> int:
        """The lowest value (V) any of its ranges accepts; 256 when it accepts nothing."""
        return min((r.lower[2] for r in self.ranges), default=256)

    def mask(self, hsv: np.ndarray) -> np.ndarray:
        """(H, W) uint8 mask, 255 where the (H, W, 3) uint8 HSV pixel is of this colour."""
        if not self.ranges:
            return np.zeros(hsv.shape[:2], dtype=np.uint8)
        out = cv2.inRange(hsv, self.ranges[0].lower, self.ranges[0].upper)
        for r in self.ranges[1:]:
            cv2.bitwise_or(out, cv2.inRange(hsv, r.lower, r.upper), dst=out)
        return out


Bounds = tuple[tuple[float, float, float], tuple[float, float, float]]
"""A range's (lower, upper) as (hue, saturation, value) tuples."""


def _color_key(color: MarkerColor) -> tuple[str, tuple[Bounds, ...]]:
    return color.name, tuple((r.lower.as_tuple(), r.upper.as_tuple()) for r in color.ranges)


def _matcher(name: str, ranges: tuple[Bounds, ...]) -> ColorMatcher:
    integer = (_integer_bounds(lower, upper) for lower, upper in ranges)
    axis = coverage_axis([(lower[0], upper[0], lower[1]) for lower, upper in ranges])
    return ColorMatcher(name=name, ranges=tuple(r for r in integer if not r.empty), coverage_axis=axis)


def color_matchers(thresholds: ColorThresholds) -> tuple[ColorMatcher, ...]:
    """:meth:`ColorMatcher.of` each colour of ``thresholds``, kept for the same names and bounds
    (the image stage asks for every image; the thresholds may change between calls, as
    they do under the GUI's sliders)."""
    return _matchers(tuple(_color_key(c) for c in thresholds.colors))


@functools.lru_cache(maxsize=64)
def _matchers(colors: tuple[tuple[str, tuple[Bounds, ...]], ...]) -> tuple[ColorMatcher, ...]:
    return tuple(_matcher(name, ranges) for name, ranges in colors)


def color_mask(hsv: np.ndarray, color: MarkerColor) -> np.ndarray:
    """(H, W) uint8 mask, 255 where the (H, W, 3) uint8 OpenCV HSV pixel is of ``color``."""
    return ColorMatcher.of(color).mask(hsv)
