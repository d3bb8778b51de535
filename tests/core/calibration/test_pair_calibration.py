"""Stereo-pair calibration against the synthetic rig's ground truth, and its checks."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.calibration.checkerboard import BoardDetection, BoardSpec, ViewFolder, detect_folder
from handle_app.core.calibration.stereo_pair import (
    PairCalibrationResult,
    PairOptions,
    calibrate_detected_pair,
    calibrate_pair,
    calibrate_pair_folders,
    write_pair_calibration,
)
from handle_app.core.errors import CalibrationError
from handle_app.core.session.stereo import read_stereo
from handle_app.core.synth.ground_truth import read_ground_truth
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.rig import thesis_rig
from helpers.calibration_data import BOARD_FRAMES, extract_pair_folders, shared_session

pytestmark = pytest.mark.slow

BOARD = BoardSpec(9, 6, 25.0)
Folders = dict[int, tuple[ViewFolder, ViewFolder]]


def _imread(path: Path) -> np.ndarray:
    image = cv2.imread(str(path))
    assert image is not None, path
    return image


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return shared_session(tmp_path_factory, Motion.CHECKERBOARD, BOARD_FRAMES)


@pytest.fixture(scope="module")
def rig_dir(session: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return extract_pair_folders(session, tmp_path_factory.mktemp("rig_layout"))


@pytest.fixture(scope="module")
def detected(rig_dir: Path) -> Folders:
    folders = {}
    for pair in (1, 2):
        base = rig_dir / f"pair_{pair}"
        folders[pair] = (
            detect_folder(base / f"cam_{pair}", BOARD),
            detect_folder(base / f"cam_{pair + 1}", BOARD),
        )
    return folders


@pytest.fixture(scope="module")
def results(detected: Folders) -> dict[int, PairCalibrationResult]:
    return {pair: calibrate_detected_pair(*folders, board=BOARD) for pair, folders in detected.items()}


def noise_floor(session: Path, pair: int, folders: tuple[ViewFolder, ViewFolder]) -> float:
    """RMS of the detected corners about their exact projections: the best any calibration can fit."""
    truth = {f.index: f for f in read_ground_truth(session / "ground_truth.json").frames}
    rig = thesis_rig()
    residuals = []
    for camera, folder in zip((pair, pair + 1), folders, strict=True):
        model = rig.camera(camera)
        for detection in folder.detections:
            board2ref = np.asarray(truth[int(detection.image.stem)].objects["checkerboard"]["board2ref"])
            corners_ref = BOARD.object_points() @ board2ref[:3, :3].T + board2ref[:3, 3]
            projected = model.project(corners_ref)
            found = detection.corners
            assert found is not None
            if np.linalg.norm(found[0] - projected[0]) > np.linalg.norm(found[0] - projected[-1]):
                found = found[::-1]
            residuals.append(found - projected)
    return float(np.sqrt(np.mean(np.sum(np.concatenate(residuals) ** 2, axis=1))))


@pytest.mark.parametrize("pair", [1, 2])
def test_pair_meets_the_accuracy_targets(
    pair: int, session: Path, detected: Folders, results: dict[int, PairCalibrationResult]
) -> None:
    result = results[pair]
    assert result.ok, result.problems
    assert result.calibration is not None
    truth = thesis_rig().stereo_pair(pair)
    c = result.calibration
    for K, K_true in ((c.K_left, truth.K_left), (c.K_right, truth.K_right)):
        np.testing.assert_array_less(np.abs(np.diag(K)[:2] / np.diag(K_true)[:2] - 1.0), 0.005)
        np.testing.assert_array_less(np.abs(K[:2, 2] - K_true[:2, 2]), 2.0)
    assert abs(c.baseline - truth.baseline) < 0.5
    angle = np.degrees(np.linalg.norm(cv2.Rodrigues(c.R @ truth.R.T)[0]))
    assert angle < 0.2  # degrees (no stated target; the baseline target is 0.5 mm)
    floor = noise_floor(session, pair, detected[pair])
    assert abs(result.rms - floor) < 0.1, (result.rms, floor)
    assert result.epipolar_rms < 0.3
    assert len(result.views) == 16 and not result.dropped and not result.reordered


def _reverse_right(folders: tuple[ViewFolder, ViewFolder], views: list[int]) -> list[BoardDetection]:
    right = list(folders[1].detections)
    for k in views:
        corners = right[k].corners
        assert corners is not None
        right[k] = BoardDetection(right[k].image, corners[::-1].copy(), method=right[k].method)
    return right


def test_flipped_corner_order_is_detected_and_fixed(detected: Folders) -> None:
    folders = detected[1]
    flipped = [2, 7, 11]
    right = _reverse_right(folders, flipped)
    objects = [BOARD.object_points()] * 16
    left_corners = [np.asarray(d.corners) for d in folders[0].detections]
    right_corners = [np.asarray(d.corners) for d in right]
    truth = thesis_rig().stereo_pair(1)
    naive = cv2.stereoCalibrate(
        objects, left_corners, right_corners, truth.K_left, truth.D_left, truth.K_right, truth.D_right,
        (640, 480), flags=cv2.CALIB_FIX_INTRINSIC,
    )  # fmt: skip
    assert naive[0] > 10.0  # the failure the check exists for: OpenCV raises nothing
    result = calibrate_pair(folders[0].detections, right, board=BOARD, image_size=(640, 480))
    assert result.ok
    assert len(result.reordered) == 3
    for k in flipped:
        assert any(folders[1].detections[k].image.name in m for m in result.reordered)
    assert result.rms < 0.2
    assert abs(result.baseline - truth.baseline) < 0.5


def test_outlier_view_is_dropped_and_named(detected: Folders) -> None:
    left_folder, right_folder = detected[2]
    left = list(left_folder.detections)
    corners = left[5].corners
    assert corners is not None
    rng = np.random.default_rng(1)
    left[5] = BoardDetection(left[5].image, corners + rng.normal(0.0, 3.0, corners.shape).astype(np.float32))
    result = calibrate_pair(left, right_folder.detections, board=BOARD, image_size=(640, 480))
    assert result.ok
    assert [d.index for d in result.dropped] == [5]
    assert "reprojection error" in result.dropped[0].reason and "above 1 px" in result.dropped[0].reason
    assert result.dropped[0].left == left_folder.detections[5].image
    assert all(v.error <= 1.0 for v in result.views)


def test_a_view_without_board_is_listed_not_fatal(detected: Folders) -> None:
    left_folder, right_folder = detected[1]
    right = list(right_folder.detections)
    right[0] = BoardDetection(right[0].image, None, reason="no 9x6 board found")
    result = calibrate_pair(left_folder.detections, right, board=BOARD, image_size=(640, 480))
    assert result.ok
    assert result.dropped[0].index == 0 and "right image" in result.dropped[0].reason


def test_too_many_outliers_fail_the_checks_and_nothing_is_written(detected: Folders, tmp_path: Path) -> None:
    left_folder, right_folder = detected[1]
    left = list(left_folder.detections)[:10]
    rng = np.random.default_rng(2)
    for k in (1, 4, 8):
        corners = left[k].corners
        assert corners is not None
        left[k] = BoardDetection(
            left[k].image, corners + rng.normal(0, 4.0, corners.shape).astype(np.float32)
        )
    result = calibrate_pair(left, right_folder.detections[:10], board=BOARD, image_size=(640, 480))
    assert not result.ok and not result
    assert any("only 7 views kept" in p for p in result.problems)
    output = tmp_path / "p1_stereo.xml"
    output.write_bytes(b"previous calibration")
    with pytest.raises(CalibrationError, match="failed its checks, nothing was written"):
        write_pair_calibration(output, result)
    assert output.read_bytes() == b"previous calibration"


def test_too_few_views_with_a_board(detected: Folders) -> None:
    left_folder, right_folder = detected[1]
    with pytest.raises(CalibrationError, match=r"only 7 of 7 views .* at least 8 are needed"):
        calibrate_pair(
            left_folder.detections[:7], right_folder.detections[:7], board=BOARD, image_size=(640, 480)
        )
    right = [BoardDetection(d.image, None, reason="x") for d in right_folder.detections[:5]]
    right += right_folder.detections[5:10]
    with pytest.raises(CalibrationError, match=r"only 5 of 10 views.*not found in 000"):
        calibrate_pair(left_folder.detections[:10], right, board=BOARD, image_size=(640, 480))


def test_fewer_left_than_right_images(detected: Folders) -> None:
    left_folder, right_folder = detected[1]
    with pytest.raises(
        CalibrationError, match=r"9 left and 10 right images.*without a partner: 0000\d\d\.jpg"
    ):
        calibrate_pair(
            left_folder.detections[:9], right_folder.detections[:10], board=BOARD, image_size=(640, 480)
        )


def test_board_size_that_matches_no_view(rig_dir: Path, tmp_path: Path) -> None:
    left, right = tmp_path / "left", tmp_path / "right"
    for folder, camera in ((left, 1), (right, 2)):
        folder.mkdir()
        for image in sorted((rig_dir / "pair_1" / f"cam_{camera}").iterdir())[:3]:
            (folder / image.name).write_bytes(image.read_bytes())
    with pytest.raises(
        CalibrationError, match=r"a 10x7 board was found in none of the 3 views; check --board"
    ):
        calibrate_pair_folders(left, right, board=BoardSpec(10, 7, 25.0))


def test_folder_without_images(tmp_path: Path, rig_dir: Path) -> None:
    (tmp_path / "empty").mkdir()
    with pytest.raises(CalibrationError, match="empty: holds no images"):
        calibrate_pair_folders(tmp_path / "empty", rig_dir / "pair_1" / "cam_2", board=BOARD)


def test_images_of_different_sizes_between_cameras(tmp_path: Path, rig_dir: Path) -> None:
    small = tmp_path / "small"
    small.mkdir()
    for image in sorted((rig_dir / "pair_1" / "cam_2").iterdir())[:2]:
        cv2.imwrite(str(small / image.name), cv2.resize(_imread(image), (320, 240)))
    with pytest.raises(CalibrationError, match=r"image is 320x240 but the other camera's images are 640x480"):
        calibrate_pair_folders(rig_dir / "pair_1" / "cam_1", small, board=BOARD)


def test_passing_result_is_written_and_reads_back(
    results: dict[int, PairCalibrationResult], tmp_path: Path
) -> None:
    result = results[2]
    path = tmp_path / "p2_stereo.xml"
    write_pair_calibration(path, result)
    back = read_stereo(path)
    assert result.calibration is not None
    assert back.rms == pytest.approx(result.rms)
    np.testing.assert_allclose(back.K_left, result.calibration.K_left)
    np.testing.assert_allclose(back.T, result.calibration.T)


def test_fixed_intrinsics_only(detected: Folders) -> None:
    result = calibrate_detected_pair(*detected[1], board=BOARD, options=PairOptions(refine=False))
    assert result.ok and not result.refined
    assert result.left is not None and result.calibration is not None
    np.testing.assert_array_equal(result.calibration.K_left, result.left.K)


def test_options_refuse_nonsense() -> None:
    with pytest.raises(CalibrationError):
        PairOptions(max_view_error=0.0)
    with pytest.raises(CalibrationError):
        replace(PairOptions(), min_views=2)
