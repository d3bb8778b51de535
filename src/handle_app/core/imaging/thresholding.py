"""Multiple thresholding of an HSV image by a colour's lower/upper pairs (thesis 2.4.1).

The session format's bounds are real numbers, lower inclusive and upper exclusive, hue
on 0-180 and saturation/value on 0-256 (so an upper bound of 256 means "no upper
bound"). An 8-bit HSV image holds integers (hue 0-179), so a pixel value ``p`` lies in
``[lower, upper)`` exactly when ``ceil(lower) <= p <= ceil(upper) - 1``: those
inclusive integer bounds are what ``cv2.inRange`` gets. A hue range across 0 is
written as two pairs (red: 173-180 and 0-8); the colour's mask is the union of its pairs.

A pair's mask is tested channel by channel on the image's three planes
(:class:`HsvPlanes`): ``cv2.inRange`` on one channel, or ``cv2.threshold`` where a bound
is the channel's end, and the tests AND-ed. That is the three-channel ``cv2.inRange``'s
rule, at about a third of its cost (the three-channel form is not vectorised as well),
and colours that share a saturation or value bound share its test.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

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

    def mask(self, hsv: np.ndarray | HsvPlanes) -> np.ndarray:
        """(H, W) uint8 mask, 255 where the (H, W, 3) uint8 HSV pixel is of this colour
        (``hsv`` the image or its :class:`HsvPlanes`, which several colours can share)."""
        planes = hsv if isinstance(hsv, HsvPlanes) else HsvPlanes.of(hsv)
        if not self.ranges:
            return np.zeros(planes.shape, dtype=np.uint8)
        out = planes.within(self.ranges[0])
        for r in self.ranges[1:]:
            cv2.bitwise_or(out, planes.within(r), dst=out)
        return out


@dataclass(eq=False)
class HsvPlanes:
    """The planes of one (H, W, 3) uint8 HSV image and the channel tests made on them
    (several colours' ranges share a bound: each test is made once).

    Attributes:
        planes: (hue, saturation, value), each (H, W) uint8.
    """

    planes: tuple[np.ndarray, np.ndarray, np.ndarray]
    _tests: dict[tuple[int, int, int], np.ndarray | None] = field(default_factory=dict, repr=False)

    @classmethod
    def of(cls, hsv: np.ndarray) -> HsvPlanes:
        """The planes of the (H, W, 3) uint8 HSV image ``hsv``."""
        hue, saturation, value = cv2.split(hsv)
        return cls((hue, saturation, value))

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) of the image."""
        height, width = self.planes[0].shape[:2]
        return height, width

    def channel_test(self, channel: int, lower: int, upper: int) -> np.ndarray | None:
        """(H, W) uint8, 255 where ``lower <= plane <= upper`` on ``channel`` (0 hue, 1
        saturation, 2 value); None where every 8-bit value passes (saturation or value
        0-255). The array is kept for other ranges: do not write to it."""
        key = (channel, lower, upper)
        if key not in self._tests:
            plane = self.planes[channel]
            test: np.ndarray | None
            if channel > 0 and lower <= 0 and upper >= 255:
                test = None
            elif channel > 0 and upper >= 255:  # ``plane > lower - 1``: cheaper than inRange
                test = cv2.threshold(plane, lower - 1, 255, cv2.THRESH_BINARY)[1]
            else:  # the hue always: an image may hold hues past 179
                test = cv2.inRange(plane, lower, upper)
            self._tests[key] = test
        return self._tests[key]

    def within(self, bounds: IntegerRange) -> np.ndarray:
        """(H, W) uint8, 255 where the pixel lies in ``bounds`` on all three channels (a new
        array: the caller may write to it)."""
        tests = [
            test
            for channel in range(3)
            if (test := self.channel_test(channel, bounds.lower[channel], bounds.upper[channel])) is not None
        ]
        if not tests:
            return np.full(self.shape, 255, dtype=np.uint8)
        if len(tests) == 1:
            return tests[0].copy()
        out = cv2.bitwise_and(tests[0], tests[1])
        for test in tests[2:]:
            cv2.bitwise_and(out, test, dst=out)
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
