"""How much of each pixel a marker covers: the weights of the coverage-weighted centroid.

An edge pixel of a marker mixes the marker's light with the light of what lies behind
it, in linear light: ``P = a * M + (1 - a) * B`` (``a`` the share the marker covers).
The image says neither ``M`` (the marker is shaded) nor ``B`` (black cloth, a grey or
checked wall, a table, the glove beside the marker). What is known is the colour: the
session's thresholds give each colour's hue. The pixel's *signal* is its linear light
projected onto that hue's axis in the chroma plane (:func:`coverage_signal`). Grey light
of any brightness (a black, grey or white background, the glove, a highlight) projects
to zero and light of another hue to less than nothing (clipped), so for a marker over
any neutral background ``signal(P) = a * signal(M)`` exactly; the marker's own signal
``signal(M)`` nearby is the brightest signal of the region in the pixel's 3 x 3
neighbourhood, and ``a`` their ratio (:func:`coverage_weights`).

A colour whose thresholds admit nearly grey pixels (saturation below
:data:`MIN_HUE_SATURATION`, a white marker) has no hue to project on: its signal is the
pixel's brightness (the mean of its linear channels), right over a black background.

Colour space: the recorded 8-bit BGR is taken as gamma encoded,
``linear = (v / 255) ** LINEAR_GAMMA`` (sRGB and the usual webcam are near 2.2).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

LINEAR_GAMMA = 2.2
"""Encoded 8-bit value to linear light: ``(v / 255) ** LINEAR_GAMMA``."""
MIN_HUE_SATURATION = 64.0
"""The least saturation (0-256) a colour's thresholds must demand for its hue to tell the
marker from a neutral background (a quarter of full saturation: the marker's chroma is
then at least a quarter of its brightness)."""
HUE_SCALE = 180.0
"""OpenCV's hue scale: 180 is the full circle."""

_RING = np.ones((3, 3), dtype=np.uint8)

CoverageAxis = tuple[float, float, float]
"""The (b, g, r) coefficients that project linear BGR light onto a colour's signal."""

HueRange = tuple[float, float, float]
"""One threshold pair's (lower hue, upper hue, lower saturation), OpenCV scales."""


@functools.cache
def _linear_table() -> np.ndarray:
    """(256,) float32: encoded 8-bit value -> linear light 0-1."""
    return ((np.arange(256, dtype=np.float64) / 255.0) ** LINEAR_GAMMA).astype(np.float32)


def linear_light(bgr: np.ndarray) -> np.ndarray:
    """(h, w, 3) float32 linear light 0-1 of the (h, w, 3) uint8 gamma-encoded BGR ``bgr``."""
    return cv2.LUT(bgr, _linear_table()).reshape(bgr.shape)


def coverage_axis(ranges: Sequence[HueRange]) -> CoverageAxis:
    """The projection of a colour whose threshold pairs are ``ranges`` (module doc).

    The hue is the circular mean of the pairs' middle hues, each weighted by its width
    (red's 173-180 and 0-8 average to about 0). Hue ``h`` points along
    ``(cos h, sin h)`` in the chroma plane ``(R - (G + B) / 2, sqrt(3) / 2 (G - B))``.
    A colour admitting saturation below :data:`MIN_HUE_SATURATION`, or whose pairs
    cover no hue, gets the brightness axis (1/3, 1/3, 1/3).
    """
    brightness = (1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0)
    if not ranges or min(r[2] for r in ranges) < MIN_HUE_SATURATION:
        return brightness
    x = y = 0.0
    for lower, upper, _ in ranges:
        width = max(0.0, upper - lower)
        angle = math.pi * (lower + upper) / HUE_SCALE  # the middle, 2 pi / HUE_SCALE per unit
        x += width * math.cos(angle)
        y += width * math.sin(angle)
    if math.hypot(x, y) < 1e-9:
        return brightness
    hue = math.atan2(y, x)
    c, s = math.cos(hue), math.sin(hue)
    half_root3 = math.sqrt(3.0) / 2.0
    return (-0.5 * c - half_root3 * s, -0.5 * c + half_root3 * s, c)


def coverage_signal(linear: np.ndarray, axis: CoverageAxis) -> np.ndarray:
    """(h, w) float32, the (h, w, 3) float32 linear BGR ``linear`` projected on ``axis``, at least 0."""
    signal = cv2.transform(linear, np.array([axis], dtype=np.float32)).reshape(linear.shape[:2])
    return np.maximum(signal, np.float32(0.0))  # not cv2.max: it takes a 1 x 1 array for a scalar


def coverage_reference(signal: np.ndarray, filled: np.ndarray) -> np.ndarray:
    """(h, w) float32: the largest ``signal`` of a pixel of the regions ``filled`` in each
    pixel's 3 x 3 neighbourhood (0 where there is none: outside the regions and their
    one-pixel ring).

    Args:
        signal: (h, w) float32 :func:`coverage_signal`.
        filled: (h, w) uint8, 1 (or any nonzero) inside the regions.
    """
    inside = np.zeros(signal.shape, dtype=np.float32)
    cv2.copyTo(signal, filled, inside)  # ``np.where(filled > 0, signal, 0)`` at a fifth of its cost
    return cv2.dilate(inside, _RING)


def coverage_ratio(signal: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """float32 estimated coverage ``min(1, signal / reference)`` (0 where ``reference`` is 0)."""
    ratio = np.divide(signal, reference, out=np.zeros_like(signal), where=reference > 0)
    return np.minimum(ratio, np.float32(1.0))


def coverage_weights(signal: np.ndarray, filled: np.ndarray) -> np.ndarray:
    """(h, w) float32 estimated marker coverage of each pixel of the regions ``filled`` and
    of the one-pixel ring around them (:func:`coverage_ratio` of the pixel's signal and
    its :func:`coverage_reference`); 0 elsewhere.

    Args:
        signal: (h, w) float32 :func:`coverage_signal`.
        filled: (h, w) uint8, nonzero inside the regions.
    """
    return coverage_ratio(signal, coverage_reference(signal, filled))


@dataclass(frozen=True)
class CoverageImage:
    """What the coverage signals of one region of interest are computed from.

    Attributes:
        padded_bgr: (h + 2, w + 2, 3) uint8, the region's filtered BGR image with a
            border of one black pixel.
        axes: each colour's :func:`coverage_axis`, by the caller's colour index.
    """

    padded_bgr: np.ndarray
    axes: tuple[CoverageAxis, ...]

    @classmethod
    def of(cls, bgr: np.ndarray, axes: Sequence[CoverageAxis]) -> CoverageImage:
        """The coverage image of the (h, w, 3) uint8 filtered BGR ``bgr``."""
        return cls(cv2.copyMakeBorder(bgr, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0), tuple(axes))

    def window(self, x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
        """(y1 - y0, x1 - x0, 3) uint8 view of the region's filtered BGR ``[y0:y1, x0:x1]`` (up
        to one pixel beyond the region: black there)."""
        return self.padded_bgr[y0 + 1 : y1 + 1, x0 + 1 : x1 + 1]

    def signal(self, key: int, x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
        """(y1 - y0, x1 - x0) float32 :func:`coverage_signal` of colour ``key`` over the
        region's pixels ``[y0:y1, x0:x1]`` (up to one pixel beyond the region: 0 there)."""
        return coverage_signal(linear_light(self.window(x0, y0, x1, y1)), self.axes[key])


@dataclass(frozen=True)
class CoverageCanvas:
    """What the coverage signals over a canvas of several colours' windows are computed from
    (:class:`~handle_app.core.imaging.mask_mosaic.MaskMosaic`): the filtered BGR under the
    windows, 0 between them, and each column's colour. A signal computed from it on demand,
    over only the pixels measured, equals :meth:`CoverageImage.signal` of the window there.

    Attributes:
        bgr: (h, w, 3) uint8 filtered BGR.
        column_key: (w,) int64, the colour index (into ``axes``) of each column's window
            (any index where no window lies).
        axes: each colour's :func:`coverage_axis`, by the caller's colour index.
    """

    bgr: np.ndarray
    column_key: np.ndarray
    axes: tuple[CoverageAxis, ...]
