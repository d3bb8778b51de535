"""Captured views: listing, deleting, board detection per camera, errors per view, coverage."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from handle_app.core.calibration.captured_views import (
    ViewDetection,
    camera_coverage,
    clear_views,
    coverage_image,
    coverage_map,
    coverage_share,
    delete_view,
    detect_view,
    findings,
    list_views,
    view_errors,
)
from handle_app.core.calibration.checkerboard import BoardSpec
from handle_app.core.calibration.rig import pair_folders
from handle_app.core.calibration.stereo_pair import calibrate_pair_folders
from handle_app.core.severity import Severity

ROOT = Path(__file__).resolve().parents[3]
BOARD_VIEWS = ROOT / "calibration_data" / "checkerboard"
BOARD = BoardSpec.parse("9x6", 25.0)


@pytest.fixture
def views(tmp_path: Path) -> Path:
    shutil.copytree(BOARD_VIEWS, tmp_path / "views")
    return tmp_path / "views"


def test_views_are_listed_by_number_with_each_camera_s_file(views: Path) -> None:
    listed = list_views(views)
    pair_1 = {int(p.stem) for p in (views / "pair_1" / "cam_1").glob("*.jpg")}
    pair_2 = {int(p.stem) for p in (views / "pair_2" / "cam_3").glob("*.jpg")}
    assert [v.number for v in listed] == sorted(pair_1 | pair_2)
    both = next(v for v in listed if v.number in pair_1 & pair_2)
    assert sorted(both.files) == [1, 2, 3] and both.pairs == (1, 2)
    assert both.files[2].parent == views / "pair_1" / "cam_2"
    assert list_views(views / "nowhere") == []


def test_a_deleted_view_is_gone_from_every_pair_and_clear_empties_the_folder(views: Path) -> None:
    number = list_views(views)[0].number
    removed = delete_view(views, number)
    assert removed >= 2 and number not in [v.number for v in list_views(views)]
    clear_views(views)
    assert list_views(views) == [] and not (views / "pair_1").exists()


def test_the_board_is_found_in_each_camera_or_the_reason_given(views: Path, tmp_path: Path) -> None:
    view = next(v for v in list_views(views) if 1 in v.pairs)
    detection = detect_view(view.files, BOARD)
    assert all(detection.found.values()) and detection.image_size[1] == (640, 480)
    assert detection.corners[1] is not None and detection.corners[1].shape == (54, 2)
    blank = tmp_path / "blank.jpg"
    import cv2

    cv2.imwrite(str(blank), np.full((480, 640), 128, np.uint8))
    missing = detect_view({1: view.files[1], 2: blank}, BOARD)
    assert missing.found == {1: True, 2: False} and missing.reasons[2]


def test_coverage_counts_the_cells_under_each_board() -> None:
    left_half = np.array([[0, 0], [319, 0], [319, 479], [0, 479]], np.float32)
    top_left = np.array([[0, 0], [159, 0], [159, 119], [0, 119]], np.float32)
    grid = coverage_map([left_half, top_left], (640, 480), cells=(4, 4))
    expected = np.array([[2, 1, 0, 0], [1, 1, 0, 0], [1, 1, 0, 0], [1, 1, 0, 0]])
    np.testing.assert_array_equal(grid, expected)
    assert coverage_share(grid) == 0.5
    image = coverage_image(grid, (160, 120))
    assert image.shape == (120, 160, 3)
    assert image[5, 5, 1] > image[50, 5, 1] > 0 and image[50, 150, 2] > image[50, 150, 1]


def test_a_camera_s_coverage_gathers_the_boards_of_every_view_that_saw_it() -> None:
    left_half = np.array([[0, 0], [319, 0], [319, 479], [0, 479]], np.float32)
    top_left = np.array([[0, 0], [159, 0], [159, 119], [0, 119]], np.float32)
    sizes = {1: (640, 480), 2: (640, 480)}
    detections = [
        ViewDetection({1: left_half, 2: None}, {1: "", 2: "no board found"}, sizes),
        ViewDetection({1: None, 2: None}, {1: "no board found", 2: "no board found"}, sizes),
        ViewDetection({1: top_left, 2: None}, {1: "", 2: "no board found"}, sizes),
    ]
    coverage = camera_coverage(detections, 1, cells=(4, 4))
    assert coverage is not None and coverage.views == 2
    expected = np.array([[2, 1, 0, 0], [1, 1, 0, 0], [1, 1, 0, 0], [1, 1, 0, 0]])  # as drawn above
    np.testing.assert_array_equal(coverage.grid, expected)
    assert coverage.share == 0.5
    assert camera_coverage(detections, 2) is None and camera_coverage([], 1) is None


def test_errors_per_view_and_findings_of_a_calibration(views: Path) -> None:
    result = calibrate_pair_folders(*pair_folders(views, 1), board=BOARD, label="pair 1")
    errors = view_errors(result, (1,))
    kept = {int(v.left.stem): v for v in result.views}
    assert set(errors) == set(kept) | {int(d.left.stem) for d in result.dropped}
    number, view = next(iter(kept.items()))
    assert errors[number][1].rms == pytest.approx(view.left_error)
    assert errors[number][2].rms == pytest.approx(view.right_error)
    result.problems.append("epipolar error too large")
    result.warnings.append("the board covers 20 % of the image")
    found = findings(result)
    assert found[0] == found[0].__class__(Severity.ERROR, "pair 1: epipolar error too large")
    assert all(f.severity is Severity.WARNING for f in found[1:])
    assert "pair 1: the board covers 20 % of the image" in [f.text for f in found[1:]]
