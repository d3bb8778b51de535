"""Multiple thresholding against a per-pixel oracle: lower inclusive, upper exclusive, hue wrap."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handle_app.core.imaging.thresholding import (
    ColorMatcher,
    HsvPlanes,
    color_mask,
    color_matchers,
    integer_range,
)
from handle_app.core.session.color_thresholds import HsvBound, HsvRange, MarkerColor
from handle_app.core.synth.glove_thresholds import glove_color_thresholds


def _pair(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> HsvRange:
    return HsvRange(HsvBound(*lo), HsvBound(*hi))


def oracle(hsv: np.ndarray, color: MarkerColor) -> np.ndarray:
    """The format's rule, pixel by pixel in plain Python."""
    out = np.zeros(hsv.shape[:2], dtype=bool)
    for (i, j), _ in np.ndenumerate(out):
        pixel = [float(v) for v in hsv[i, j]]
        out[i, j] = any(
            all(lo <= p < hi for p, lo, hi in zip(pixel, r.lower.as_tuple(), r.upper.as_tuple(), strict=True))
            for r in color.ranges
        )
    return out


COLORS = [
    MarkerColor("red", None, [_pair((173, 118, 85), (180, 256, 256)), _pair((0, 118, 85), (8, 256, 256))]),
    MarkerColor("blue", None, [_pair((107, 200, 50), (118, 256, 256))]),
    MarkerColor("fractional", None, [_pair((20.5, 100.2, 60.7), (30.5, 200.5, 250.0))]),
    MarkerColor("exact", None, [_pair((20, 100, 60), (30, 200, 250))]),
    MarkerColor("nothing", None, [_pair((50.2, 0, 0), (50.9, 256, 256))]),
]


@pytest.mark.parametrize("color", COLORS, ids=lambda c: c.name)
def test_mask_matches_oracle(color: MarkerColor) -> None:
    rng = np.random.default_rng(11)
    hsv = np.stack(
        [rng.integers(0, 180, (60, 60)), rng.integers(0, 256, (60, 60)), rng.integers(0, 256, (60, 60))],
        axis=-1,
    ).astype(np.uint8)
    # the bounds themselves and their neighbours, where off-by-one errors live
    for r in color.ranges:
        for k, (lo, hi) in enumerate(zip(r.lower.as_tuple(), r.upper.as_tuple(), strict=True)):
            edges = np.array([np.floor(lo), np.ceil(lo), np.floor(hi) - 1, np.floor(hi), np.ceil(hi)])
            top = 179 if k == 0 else 255
            hsv[: len(edges) * 4 : 4, :, k] = np.clip(edges, 0, top)[:, None]
    mask = color_mask(hsv, color)
    assert mask.dtype == np.uint8 and set(np.unique(mask)) <= {0, 255}
    np.testing.assert_array_equal(mask > 0, oracle(hsv, color))


def test_upper_256_means_no_upper_bound() -> None:
    bounds = integer_range(_pair((0, 118, 85), (8, 256, 256)))
    assert bounds.upper == (7, 255, 255)
    assert integer_range(_pair((173, 0, 0), (180, 10, 10))).upper == (179, 9, 9)


def test_empty_range_matches_nothing() -> None:
    hsv = np.full((5, 5, 3), 50, dtype=np.uint8)
    assert not color_mask(hsv, COLORS[-1]).any()


def test_prepared_matchers_follow_changed_thresholds() -> None:
    thresholds = glove_color_thresholds()
    first = color_matchers(thresholds)
    assert first == tuple(ColorMatcher.of(c) for c in thresholds.colors)
    assert color_matchers(thresholds) is first  # prepared once for the same bounds
    color = thresholds.colors[0]
    moved = HsvRange(HsvBound(color.ranges[0].lower.hue + 3, 50, 60), color.ranges[0].upper)
    color.ranges[0] = moved  # as the GUI's sliders edit it in place
    changed = color_matchers(thresholds)
    assert changed[0] == ColorMatcher.of(color) != first[0]


def test_shared_planes_give_each_colours_own_mask() -> None:
    """Colours measured on one HsvPlanes (their channel tests shared, kept between colours)
    get the same masks as each alone, and as the three-channel ``cv2.inRange`` of each pair;
    hues past 179 (not from cv2.cvtColor, but an 8-bit image may hold them) stay outside."""
    rng = np.random.default_rng(3)
    hsv = rng.integers(0, 256, (40, 70, 3), dtype=np.uint8)
    colors = [
        *COLORS,
        MarkerColor("all", None, [_pair((0, 0, 0), (180, 256, 256))]),
        MarkerColor("value-only", None, [_pair((0, 0, 90), (180, 256, 256))]),
        MarkerColor(
            "same-sv", None, [_pair((173, 118, 85), (180, 256, 256)), _pair((100, 118, 85), (110, 256, 256))]
        ),
    ]
    planes = HsvPlanes.of(hsv)
    for color in colors:
        matcher = ColorMatcher.of(color)
        shared = matcher.mask(planes)
        three_channel = np.zeros(hsv.shape[:2], np.uint8)
        for r in matcher.ranges:
            cv2.bitwise_or(three_channel, cv2.inRange(hsv, r.lower, r.upper), dst=three_channel)
        np.testing.assert_array_equal(shared, three_channel, err_msg=color.name)
        np.testing.assert_array_equal(shared, matcher.mask(hsv), err_msg=color.name)
    assert not ColorMatcher.of(colors[-3]).mask(planes)[hsv[..., 0] > 179].any()
    # the masks handed out are the caller's own: writing to one changes no other
    for color in colors[-3:-1]:  # one channel test (kept, handed out as a copy), and two
        first = ColorMatcher.of(color).mask(planes)
        first[:] = 0
        assert ColorMatcher.of(color).mask(planes).any()
