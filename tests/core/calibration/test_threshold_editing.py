"""Checking samples, undo/redo, and every colour's segmentation at once."""

from __future__ import annotations

import colorsys
import copy
from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.calibration.threshold_editing import (
    OVERLAP_BGR,
    ThresholdHistory,
    all_colors_image,
    check_sample,
    hue_distance,
    one_color_image,
    region_hue,
    segment_colors,
    swatch_bgr,
)
from handle_app.core.calibration.thresholds import centre_region
from handle_app.core.session import CalibrationSet, ColorThresholds, HsvRange, MarkerColor
from handle_app.core.session.color_thresholds import HsvBound

ROOT = Path(__file__).resolve().parents[3]
PLATES = ROOT / "calibration_data" / "color_plates"


@pytest.fixture(scope="module")
def thresholds() -> ColorThresholds:
    return CalibrationSet.load(ROOT / "calibration_data" / "thesis_rig").color_thresholds


def plate_region(folder: str) -> np.ndarray:
    image = cv2.imread(str(sorted((PLATES / folder).glob("*.jpg"))[0]))
    assert image is not None
    return centre_region(image, 50)


def patch(hue: float, saturation: int = 220, value: int = 220, size: int = 20) -> np.ndarray:
    """A uniform BGR patch of OpenCV hue ``hue`` (made with colorsys, not OpenCV)."""
    r, g, b = colorsys.hsv_to_rgb(hue / 180.0, saturation / 255.0, value / 255.0)
    return np.full((size, size, 3), [round(b * 255), round(g * 255), round(r * 255)], np.uint8)


def test_a_plate_of_the_selected_colour_passes(thresholds: ColorThresholds) -> None:
    check = check_sample(plate_region("blue_index"), thresholds, "blue")
    assert check.ok and check.message == ""
    assert check.shares["blue"] > 0.5


def test_a_plate_of_another_colour_is_named(thresholds: ColorThresholds) -> None:
    check = check_sample(plate_region("orange_little"), thresholds, "yellow")
    assert not check.ok
    assert "looks orange, not yellow" in check.message


def test_a_hue_far_from_the_earlier_samples_is_questioned() -> None:
    empty = ColorThresholds([MarkerColor("teal", None, [])])  # no range holds anything
    earlier = [patch(90.0), patch(92.0)]
    assert check_sample(patch(94.0), empty, "teal", earlier).ok
    far = check_sample(patch(120.0), empty, "teal", earlier)
    assert not far.ok and "from teal's other samples" in far.message


@pytest.mark.parametrize("hue", [10.0, 60.0, 115.0, 170.0])
def test_region_hue_matches_colorsys(hue: float) -> None:
    assert region_hue(patch(hue)) == pytest.approx(hue, abs=1.0)


def test_region_hue_wraps_at_red() -> None:
    red = np.concatenate([patch(178.0), patch(2.0)])
    assert hue_distance(region_hue(red), 0.0) < 1.0


def _thresholds() -> ColorThresholds:
    def color(name: str, lo: float, hi: float) -> MarkerColor:
        return MarkerColor(name, None, [HsvRange(HsvBound(lo, 50, 50), HsvBound(hi, 256, 256))])

    return ColorThresholds([color("a", 20, 40), color("b", 35, 60), color("c", 100, 120)])


def test_every_colour_is_segmented_and_overlaps_are_marked() -> None:
    image = np.concatenate([patch(30.0), patch(38.0), patch(50.0), patch(110.0), patch(160.0)], axis=1)
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
    segmentation = segment_colors(hsv, _thresholds())
    assert segmentation.names == ("a", "b", "c")
    columns = [segmentation.labels[10, 10 + 20 * k] for k in range(5)]
    assert columns == [0, 0, 1, 2, -1]  # hue 38 is in a and b: a (first) wins
    assert [bool(segmentation.overlap[10, 10 + 20 * k]) for k in range(5)] == [
        False,
        True,
        False,
        False,
        False,
    ]
    assert segmentation.counts == {"a": 800, "b": 800, "c": 400}
    painted, _ = all_colors_image(image, _thresholds())
    assert tuple(painted[10, 30]) == OVERLAP_BGR
    assert tuple(painted[10, 70]) == swatch_bgr(_thresholds().colors[2])
    assert tuple(painted[10, 90]) == tuple(image[10, 90] // 4)
    one = one_color_image(image, _thresholds().colors[2])
    assert tuple(one[10, 70]) == tuple(image[10, 70]) and not one[10, 10].any()


def test_a_swatch_has_its_colour_s_hue(thresholds: ColorThresholds) -> None:
    for color in thresholds.colors:
        b, g, r = swatch_bgr(color)
        hue = colorsys.rgb_to_hsv(r / 255, g / 255, b / 255)[0] * 180.0
        display = color.display_hue()
        assert display is not None and hue_distance(hue, display) < 1.5, color.name


def test_a_swatch_shows_the_hue_every_view_shows() -> None:
    """Red's two ranges of unequal width: the swatch is red (not the middle of the wider range)."""
    red = MarkerColor(
        "red",
        None,
        [
            HsvRange(HsvBound(0, 80, 80), HsvBound(6, 256, 256)),
            HsvRange(HsvBound(160, 80, 80), HsvBound(180, 256, 256)),
        ],
    )
    b, g, r = swatch_bgr(red)
    hue = colorsys.rgb_to_hsv(r / 255, g / 255, b / 255)[0] * 180.0
    display = red.display_hue()
    assert display is not None and hue_distance(hue, display) < 1.5 and hue_distance(hue, 170.0) > 3.0


def test_undo_redo_and_one_step_per_slider_drag() -> None:
    state = _thresholds()
    history = ThresholdHistory(state)
    assert not history.can_undo and not history.can_redo
    for value in (21, 22, 23):  # one slider dragged
        history.record(state, key=("a", 0, "lower", "hue"))
        state = copy.deepcopy(state)
        state.colors[0].ranges[0] = HsvRange(HsvBound(value, 50, 50), state.colors[0].ranges[0].upper)
    history.record(state)  # another change
    edited = copy.deepcopy(state)
    del edited.colors[2]
    undone = history.undo(edited)
    assert undone is not None and len(undone.colors) == 3 and undone.colors[0].ranges[0].lower.hue == 23
    first = history.undo(undone)
    assert first is not None and first.colors[0].ranges[0].lower.hue == 20  # the whole drag at once
    assert history.undo(first) is None
    again = history.redo(first)
    assert again is not None and again.colors[0].ranges[0].lower.hue == 23
    history.record(again)  # a new change drops the redo steps
    assert not history.can_redo
    assert history.saved.colors[0].ranges[0].lower.hue == 20
    history.mark_saved(again)
    assert history.saved.colors[0].ranges[0].lower.hue == 23
