"""Colour thresholds from plates: against colorsys, against a synthetic hand session, bad input."""

from __future__ import annotations

import colorsys
import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.calibration.thresholds import (
    ThresholdCalibration,
    ThresholdOptions,
    calibrate_thresholds,
    threshold_report,
    write_threshold_calibration,
)
from handle_app.core.errors import CalibrationError
from handle_app.core.hand.anatomy import Finger
from handle_app.core.session.color_thresholds import ColorThresholds, read_color_thresholds
from handle_app.core.synth.ground_truth import read_ground_truth
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.rig import thesis_rig
from helpers.calibration_data import PLATE_FRAMES, extract_plate_folders, shared_session

FOLDERS = {"yellow": "thumb", "blue": "index", "red": "middle", "green": "ring", "orange": "little"}


def _imread(path: Path) -> np.ndarray:
    image = cv2.imread(str(path))
    assert image is not None, path
    return image


# drawn plates, checked against colorsys ---------------------------------------------------


def _plate(path: Path, hsv: tuple[int, int, int], size: tuple[int, int] = (120, 100)) -> None:
    pixel = np.array([[hsv]], np.uint8)
    bgr = cv2.cvtColor(pixel, cv2.COLOR_HSV2BGR)[0, 0]
    image = np.zeros((size[1], size[0], 3), np.uint8)
    image[:] = bgr
    cv2.imwrite(str(path), image)


def _plates(root: Path, colours: dict[str, list[tuple[int, int, int]]]) -> Path:
    for name, samples in colours.items():
        folder = root / f"{name}_{FOLDERS[name]}"
        folder.mkdir(parents=True)
        for k, hsv in enumerate(samples):
            _plate(folder / f"{k:06d}.png", hsv)
    return root


def _colorsys_hsv(path: Path) -> tuple[float, float, float, float]:
    """(hue low, hue high, saturation low, value low) of an image by colorsys (OpenCV scales)."""
    b, g, r = (float(c) / 255.0 for c in _imread(path)[50, 60])
    h, s, v = colorsys.rgb_to_hsv(r, g, b)
    hue = h * 180.0
    return hue, hue, s * 255.0, v * 255.0


DISTINCT = {
    "yellow": [(30, 220, 200), (31, 210, 180), (29, 230, 210), (30, 200, 190), (30, 215, 220)],
    "blue": [(110, 200, 180), (112, 210, 170), (114, 220, 200), (111, 205, 160), (113, 215, 190)],
    "red": [(178, 220, 200), (179, 210, 190), (1, 230, 180), (177, 215, 170), (0, 225, 210)],
    "green": [(60, 190, 150), (62, 200, 160), (64, 180, 170), (61, 195, 140), (63, 185, 155)],
    "orange": [(14, 220, 210), (15, 225, 200), (16, 230, 190), (15, 215, 220), (14, 228, 205)],
}


@pytest.fixture
def distinct(tmp_path: Path) -> Path:
    return _plates(tmp_path / "plates", DISTINCT)


THESIS_OFFSETS = ThresholdOptions(tail_fraction=0.0, edge_saturation_factor=1.0, value_offset=0.15)


def test_thresholds_follow_the_thesis_method(distinct: Path) -> None:
    result = calibrate_thresholds(distinct, options=THESIS_OFFSETS)
    for color in result.colors:
        samples = [
            _colorsys_hsv(p) for p in sorted((distinct / f"{color.name}_{FOLDERS[color.name]}").iterdir())
        ]
        if color.name == "red":  # across 0/180: unwrap about 180
            hues = [h if h > 90 else h + 180.0 for h, *_ in samples]
        else:
            hues = [h for h, *_ in samples]
        lo, hi = min(hues) - 5.0, max(hues) + 5.0 + 1.0
        assert color.hue[0] == pytest.approx(lo if lo < 180 else lo - 180, abs=1.0)
        assert color.hue[1] - color.hue[0] == pytest.approx(hi - lo, abs=1.0)
        assert color.saturation_low == pytest.approx(math.floor(0.9 * min(s[2] for s in samples)), abs=1.0)
        assert color.value_low == pytest.approx(math.floor(0.85 * min(s[3] for s in samples)), abs=1.0)
        for hsv_range in color.ranges():
            assert hsv_range.upper.saturation == 256.0 and hsv_range.upper.value == 256.0
    red = next(c for c in result.colors if c.name == "red")
    ranges = red.ranges()
    assert len(ranges) == 2  # the hue wraps: two lower/upper pairs, as thesis listing 1
    assert ranges[0].upper.hue == 180.0 and ranges[1].lower.hue == 0.0
    thresholds = result.thresholds
    assert thresholds.wrist_color.name == "yellow"  # the thumb's colour marks the wrist
    assert not thresholds.problems_for_session()
    assert not thresholds.overlaps()


def test_overlapping_hue_ranges_are_trimmed_and_warned(tmp_path: Path) -> None:
    colours = dict(DISTINCT)
    colours["orange"] = [(8, 220, 210)] * 5  # red ends at 1 (+5), orange starts at 8 (-5): overlap
    root = _plates(tmp_path / "plates", colours)
    result = calibrate_thresholds(root)
    assert any("'orange'" in w and "'red'" in w and "trimmed" in w for w in result.warnings)
    assert not result.thresholds.overlaps()
    # every measured hue still lies in its own colour
    red = result.thresholds.by_name("red")
    orange = result.thresholds.by_name("orange")
    assert any(r.lower.hue <= 8 < r.upper.hue for r in orange.ranges)
    assert any(r.lower.hue <= 1 < r.upper.hue for r in red.ranges)
    kept = calibrate_thresholds(root, options=ThresholdOptions(resolve_overlaps=False))
    assert kept.thresholds.overlaps() == [("orange", "red")]


def test_colours_that_cannot_be_told_apart_are_warned(tmp_path: Path) -> None:
    colours = dict(DISTINCT)
    colours["orange"] = [(1, 220, 210), (2, 200, 200)] + [(3, 220, 210)] * 3
    result = calibrate_thresholds(_plates(tmp_path / "plates", colours))
    assert any("cannot be told apart by hue" in w for w in result.warnings)
    assert result.thresholds.overlaps()


def test_wrist_colour_override(distinct: Path) -> None:
    result = calibrate_thresholds(distinct, options=ThresholdOptions(wrist_color="green"))
    assert result.thresholds.wrist_color.name == "green"
    with pytest.raises(CalibrationError, match="wrist colour 'purple' has no plate folder"):
        calibrate_thresholds(distinct, options=ThresholdOptions(wrist_color="purple"))


def test_written_file_reads_back(distinct: Path, tmp_path: Path) -> None:
    result = calibrate_thresholds(distinct)
    path = tmp_path / "color_thresholds.xml"
    write_threshold_calibration(path, result)
    back = read_color_thresholds(path)
    assert [c.name for c in back.colors] == [c.name for c in result.colors]
    assert back.for_finger(Finger.MIDDLE).name == "red"
    assert "red (middle)" in threshold_report(result)


def test_five_samples_are_expected(tmp_path: Path) -> None:
    colours = dict(DISTINCT)
    colours["blue"] = DISTINCT["blue"][:3]
    result = calibrate_thresholds(_plates(tmp_path / "plates", colours))
    assert any("blue_index: 3 sample images" in w for w in result.warnings)


# bad input ---------------------------------------------------------------------------------


def test_no_colour_folders(tmp_path: Path) -> None:
    with pytest.raises(CalibrationError, match="holds no colour folders"):
        calibrate_thresholds(tmp_path)
    with pytest.raises(CalibrationError, match="no such folder"):
        calibrate_thresholds(tmp_path / "missing")


def test_badly_named_folder(distinct: Path) -> None:
    (distinct / "purple_toe").mkdir()
    with pytest.raises(CalibrationError, match="'toe' is not a finger"):
        calibrate_thresholds(distinct)


def test_missing_finger(tmp_path: Path) -> None:
    colours = {k: v for k, v in DISTINCT.items() if k != "green"}
    with pytest.raises(CalibrationError, match=r"no plate folder for the finger\(s\) ring"):
        calibrate_thresholds(_plates(tmp_path / "plates", colours))


def test_finger_given_twice(distinct: Path) -> None:
    (distinct / "purple_ring").mkdir()
    with pytest.raises(CalibrationError, match="both are for the ring finger"):
        calibrate_thresholds(distinct)


def test_folder_without_images(distinct: Path) -> None:
    for image in (distinct / "green_ring").iterdir():
        image.unlink()
    with pytest.raises(CalibrationError, match="green_ring: holds no images"):
        calibrate_thresholds(distinct)


def test_plate_not_covering_the_centre(distinct: Path) -> None:
    cv2.imwrite(str(distinct / "blue_index" / "000009.png"), np.zeros((100, 120, 3), np.uint8))
    with pytest.raises(CalibrationError, match=r"000009\.png: 100% of the 50x50 centre region is grey"):
        calibrate_thresholds(distinct)


def test_image_smaller_than_the_region(distinct: Path) -> None:
    _plate(distinct / "blue_index" / "000009.png", (110, 200, 180), size=(40, 30))
    with pytest.raises(CalibrationError, match=r"000009\.png: image of 40x30 is smaller than the 50x50"):
        calibrate_thresholds(distinct)


def test_nonsense_options() -> None:
    with pytest.raises(CalibrationError):
        ThresholdOptions(roi_size=2)
    with pytest.raises(CalibrationError):
        ThresholdOptions(hue_offset=-1.0)


# the synthetic rig: plates calibrate, a hand session is segmented ----------------------------


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory: pytest.TempPathFactory) -> tuple[ThresholdCalibration, Path]:
    plates = shared_session(tmp_path_factory, Motion.COLOR_PLATES, PLATE_FRAMES)
    folders = extract_plate_folders(plates, tmp_path_factory.mktemp("plates"))
    hand = shared_session(tmp_path_factory, Motion.TIP_TO_TIP, 3, workers=1)
    return calibrate_thresholds(folders), hand


def _oracle_masks(bgr: np.ndarray, thresholds: ColorThresholds) -> dict[str, np.ndarray]:
    """cv2.inRange per lower/upper pair ([lower, upper) on integer pixel values), one mask per colour."""
    hsv = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)
    masks = {}
    for color in thresholds.colors:
        mask = np.zeros(hsv.shape[:2], np.uint8)
        for r in color.ranges:
            lower = np.array([math.ceil(v) for v in r.lower.as_tuple()])
            upper = np.minimum([math.ceil(v) - 1 for v in r.upper.as_tuple()], [179, 255, 255])
            mask |= cv2.inRange(hsv, lower, upper)
        masks[color.name] = mask
    return masks


@pytest.mark.slow
def test_plate_thresholds_segment_every_marker_of_a_hand_session(
    synthetic: tuple[ThresholdCalibration, Path],
) -> None:
    calibration, hand = synthetic
    thresholds = calibration.thresholds
    truth = read_ground_truth(hand / "ground_truth.json")
    rig = thesis_rig()
    found = visible = wrong = 0
    for frame in truth.frames:
        for camera in (1, 2, 3):
            image = _imread(hand / f"cam_{camera}" / f"{frame.index:06d}.jpg")
            masks = _oracle_masks(image, thresholds)
            labels = {name: cv2.connectedComponents(mask)[1] for name, mask in masks.items()}
            model = rig.camera(camera)
            for marker in frame.markers:
                if not marker.visible[camera - 1]:
                    continue
                visible += 1
                depth = float(model.to_camera(marker.centre)[0, 2])
                radius_px = marker.radius * model.K[0, 0] / depth
                u, v = marker.pixel[camera - 1]
                ys, xs = np.mgrid[0 : image.shape[0], 0 : image.shape[1]]
                distance = np.hypot(xs - u, ys - v)
                disc = distance <= radius_px + 1.0
                core = distance <= max(1.0, 0.5 * radius_px)
                assert marker.color is not None
                if np.any(labels[marker.color][disc] > 0):
                    found += 1
                wrong += sum(int(np.any(masks[name][core] > 0)) for name in masks if name != marker.color)
    assert visible > 100
    assert found / visible >= 0.99, (found, visible)
    assert wrong == 0


def _image_stage_recall(hand: Path, thresholds: ColorThresholds) -> tuple[int, int]:
    """(found, visible) markers: a blob of the marker's colour within 3 px of its projected centre."""
    from handle_app.core.imaging.segmentation import detect_markers

    truth = read_ground_truth(hand / "ground_truth.json")
    found = visible = 0
    for frame in truth.frames:
        for camera in (1, 2, 3):
            image = _imread(hand / f"cam_{camera}" / f"{frame.index:06d}.jpg")
            detections = detect_markers(image, thresholds, camera=camera)
            for marker in frame.markers:
                if not marker.visible[camera - 1]:
                    continue
                visible += 1
                blobs = detections.blobs.get(str(marker.color), [])
                found += any(np.linalg.norm(b.centroid - marker.pixel[camera - 1]) < 3.0 for b in blobs)
    return found, visible


@pytest.mark.slow
def test_plate_thresholds_with_the_image_stage(synthetic: tuple[ThresholdCalibration, Path]) -> None:
    """The image stage finds as many markers with the calibrated thresholds as with the
    synthetic glove's exact ones (what it misses either way is not the thresholds')."""
    pytest.importorskip("handle_app.core.imaging.segmentation")
    from handle_app.core.synth.glove_thresholds import glove_color_thresholds

    calibration, hand = synthetic
    found, visible = _image_stage_recall(hand, calibration.thresholds)
    exact, _ = _image_stage_recall(hand, glove_color_thresholds())
    assert found >= exact - 0.01 * visible, (found, exact, visible)
    assert found / visible >= 0.95
