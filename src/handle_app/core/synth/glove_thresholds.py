"""Colour thresholds that segment the synthetic glove's markers.

A synthetic session needs a ``color_thresholds.xml`` for its glove colours. It is
derived here from what the camera would deliver: each colour's albedo under every
shading the scene's light gives (ambient only to fully lit), mixed with the black
background the way a marker's edge pixels are (area sampling, then the 4:2:2 chroma
subsampling that halves the saturation of a pixel next to black), gamma-encoded and
converted to OpenCV's HSV. The hue range of those pixels, widened by the thesis's
offset (+-5 on OpenCV's scale, thesis 2.4.2), and lower bounds of saturation and value
(upper bounds at 256, as the thesis keeps them) make each colour's thresholds; a hue
range crossing 0 becomes two pairs, as red's does in thesis listing 1.

Under a tinted light or several lights (:class:`~handle_app.core.synth.scene.Lighting`)
the samples are the albedo times every mix of the light the scene's lights give.

This is the synthetic rig's own ground truth of its colours, not a calibration: the
calibration module computes thresholds from sample-plate images as the thesis does.
"""

from __future__ import annotations

import cv2
import numpy as np

from handle_app.core.session.color_thresholds import ColorThresholds, HsvBound, HsvRange, MarkerColor
from handle_app.core.synth.glove import GLOVE_COLORS
from handle_app.core.synth.scene import Lighting
from handle_app.core.synth.sensor import encode_srgb_8bit

HUE_OFFSET = 5.0
"""+-10 degrees of hue, on OpenCV's 0-180 scale (thesis 2.4.2)."""
MIN_EDGE_COVER = 0.5
"""The smallest fraction of a pixel a marker may cover and still count as marker."""
SATURATION_FLOOR = 0.55
"""Lower saturation bound as a fraction of the least saturated sample (chroma blur)."""


def _light_samples(lighting: Lighting) -> np.ndarray:
    """(N, 3) linear-RGB light a surface receives: ambient plus every light's Lambert
    factor from 0 (the unlit side) to 1 (fully lit), further lights at 0, 1/2 and 1."""
    lights = lighting.lights()
    received = lighting.ambient_rgb()[None, :] + np.linspace(0.0, 1.0, 24)[:, None] * lights[0][1][None, :]
    for _, rgb in lights[1:]:
        received = (received[:, None, :] + np.array([0.0, 0.5, 1.0])[None, :, None] * rgb).reshape(-1, 3)
    return received


def _hsv_samples(albedo: np.ndarray, lighting: Lighting) -> np.ndarray:
    """(N, 3) OpenCV HSV of the colour under the shadings and edge mixes a marker shows."""
    cover = np.linspace(MIN_EDGE_COVER, 1.0, 6)
    if lighting.is_plain:
        full = lighting.ambient + lighting.intensity
        shading = np.linspace(lighting.ambient, full, 24)  # the unlit side to fully lit
        linear = albedo[None, None, :] * shading[:, None, None] * cover[None, :, None]
    else:
        received = _light_samples(lighting)  # (L, 3)
        linear = albedo[None, None, :] * received[:, None, :] * cover[None, :, None]
    rgb = encode_srgb_8bit(np.clip(linear.reshape(-1, 1, 3), 0.0, 1.0))
    bgr = np.ascontiguousarray(np.clip(np.round(rgb[..., ::-1]), 0, 255).astype(np.uint8))
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV).reshape(-1, 3).astype(np.float64)


def _hue_ranges(hues: np.ndarray) -> list[tuple[float, float]]:
    """Hue interval(s) covering ``hues`` (0-180 circle) widened by HUE_OFFSET."""
    # centre the circle on the samples' circular mean so a red hue near 0/180 stays whole
    angles = hues / 180.0 * 2.0 * np.pi
    centre = float(np.arctan2(np.sin(angles).mean(), np.cos(angles).mean()) / (2.0 * np.pi) * 180.0) % 180.0
    offsets = (hues - centre + 90.0) % 180.0 - 90.0
    low = centre + offsets.min() - HUE_OFFSET
    high = centre + offsets.max() + HUE_OFFSET + 1.0  # the upper bound is exclusive
    if low < 0.0:
        return [(low + 180.0, 180.0), (0.0, high)]
    if high > 180.0:
        return [(low, 180.0), (0.0, high - 180.0)]
    return [(low, high)]


def glove_color_thresholds(lighting: Lighting | None = None) -> ColorThresholds:
    """Thresholds of every glove colour, for a synthetic session's color_thresholds.xml."""
    lighting = lighting or Lighting()
    colors: list[MarkerColor] = []
    for glove_color in GLOVE_COLORS.values():
        hsv = _hsv_samples(np.asarray(glove_color.albedo, dtype=np.float64), lighting)
        saturation = float(np.floor(SATURATION_FLOOR * hsv[:, 1].min()))
        value = float(np.floor(0.9 * hsv[:, 2].min()))
        ranges = [
            HsvRange(
                HsvBound(float(round(max(lo, 0.0), 1)), saturation, value),
                HsvBound(float(round(min(hi, 180.0), 1)), 256.0, 256.0),
            )
            for lo, hi in _hue_ranges(hsv[:, 0])
        ]
        colors.append(
            MarkerColor(
                name=glove_color.name,
                finger=glove_color.finger,
                ranges=ranges,
                wrist=glove_color.wrist,
            )
        )
    return ColorThresholds(colors=colors)
