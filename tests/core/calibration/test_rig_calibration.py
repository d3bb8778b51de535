"""Both pairs of the rig, the middle-camera check and the three-camera refinement."""

from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from handle_app.core.calibration.checkerboard import BoardSpec
from handle_app.core.calibration.report import rig_report
from handle_app.core.calibration.rig import (
    RigCalibrationResult,
    RigOptions,
    calibrate_rig,
    check_middle_camera,
    write_rig_calibration,
)
from handle_app.core.errors import CalibrationError
from handle_app.core.session.stereo import read_stereo
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.rig import thesis_rig
from helpers.calibration_data import BOARD_FRAMES, extract_pair_folders, shared_session

pytestmark = pytest.mark.slow

BOARD = BoardSpec(9, 6, 25.0)


@pytest.fixture(scope="module")
def rig_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    session = shared_session(tmp_path_factory, Motion.CHECKERBOARD, BOARD_FRAMES)
    return extract_pair_folders(session, tmp_path_factory.mktemp("rig_layout"))


@pytest.fixture(scope="module")
def pairwise(rig_dir: Path) -> RigCalibrationResult:
    return calibrate_rig(rig_dir, board=BOARD)


@pytest.fixture(scope="module")
def multiview(rig_dir: Path) -> RigCalibrationResult:
    return calibrate_rig(rig_dir, board=BOARD, options=RigOptions(multiview=True))


def _assert_close_to_truth(result: RigCalibrationResult) -> None:
    rig = thesis_rig()
    for pair in (1, 2):
        truth, c = rig.stereo_pair(pair), result.final[pair]
        for K, K_true in ((c.K_left, truth.K_left), (c.K_right, truth.K_right)):
            np.testing.assert_array_less(np.abs(np.diag(K)[:2] / np.diag(K_true)[:2] - 1.0), 0.005)
            np.testing.assert_array_less(np.abs(K[:2, 2] - K_true[:2, 2]), 2.0)
        assert abs(c.baseline - truth.baseline) < 0.5


def test_rig_passes_and_the_middle_camera_agrees(pairwise: RigCalibrationResult, tmp_path: Path) -> None:
    assert pairwise.ok, pairwise.failure()
    assert pairwise.middle_focal_difference.max() < 0.002
    assert pairwise.middle_principal_difference < 2.0
    _assert_close_to_truth(pairwise)
    p1, p2 = write_rig_calibration(tmp_path, pairwise)
    assert (p1.name, p2.name) == ("p1_stereo.xml", "p2_stereo.xml")
    assert read_stereo(p1).rms == pytest.approx(pairwise.pairs[1].rms)
    assert read_stereo(p2).baseline == pytest.approx(pairwise.final[2].baseline)
    report = rig_report(pairwise)
    assert "camera 2 between the pairs" in report and "passed every check" in report


def test_rig_calibration_is_written_into_the_files_named(
    pairwise: RigCalibrationResult, tmp_path: Path
) -> None:
    p1, p2 = write_rig_calibration(tmp_path, pairwise, files={1: "rig/left_pair.xml", 2: "right_pair.xml"})
    assert (p1, p2) == (tmp_path / "rig" / "left_pair.xml", tmp_path / "right_pair.xml")
    assert read_stereo(p1).baseline == pytest.approx(pairwise.final[1].baseline)
    assert read_stereo(p2).baseline == pytest.approx(pairwise.final[2].baseline)
    assert not (tmp_path / "p1_stereo.xml").exists() and not (tmp_path / "p2_stereo.xml").exists()


def test_multiview_refinement(multiview: RigCalibrationResult) -> None:
    assert multiview.ok
    assert multiview.multiview is not None
    assert multiview.multiview.ok, multiview.multiview.problem
    assert all(multiview.final[p] is multiview.multiview.pairs[p] for p in (1, 2)), multiview.warnings
    # one camera 2 for both pairs
    np.testing.assert_array_equal(multiview.final[1].K_right, multiview.final[2].K_left)
    np.testing.assert_array_equal(multiview.final[1].D_right, multiview.final[2].D_left)
    _assert_close_to_truth(multiview)
    assert "three-camera refinement: RMS" in rig_report(multiview)


def test_middle_camera_disagreement_blocks_writing(pairwise: RigCalibrationResult, tmp_path: Path) -> None:
    second = pairwise.pairs[2]
    assert second.calibration is not None
    K = second.calibration.K_left.copy()
    K[0, 0] *= 1.03
    K[1, 1] *= 1.03
    changed = replace(second, calibration=replace(second.calibration, K_left=K))
    result = RigCalibrationResult(pairs={1: pairwise.pairs[1], 2: changed}, final=dict(pairwise.final))
    check_middle_camera(result, RigOptions())
    assert not result.ok
    assert "camera 2 disagrees with itself" in result.problems[0]
    (tmp_path / "p1_stereo.xml").write_bytes(b"old pair 1")
    with pytest.raises(CalibrationError, match="camera 2 disagrees"):
        write_rig_calibration(tmp_path, result)
    assert (tmp_path / "p1_stereo.xml").read_bytes() == b"old pair 1"
    assert not (tmp_path / "p2_stereo.xml").exists()


def test_missing_pair_folder(rig_dir: Path, tmp_path: Path) -> None:
    partial = tmp_path / "captures"
    shutil.copytree(rig_dir / "pair_1", partial / "pair_1")
    with pytest.raises(CalibrationError, match=r"pair_2/cam_2: missing; a rig folder holds"):
        calibrate_rig(partial, board=BOARD)


def test_a_pair_with_too_few_views_fails_the_rig(rig_dir: Path, tmp_path: Path) -> None:
    captures = tmp_path / "captures"
    shutil.copytree(rig_dir, captures)
    for camera in (2, 3):
        for image in sorted((captures / "pair_2" / f"cam_{camera}").iterdir())[5:]:
            image.unlink()
    with pytest.raises(
        CalibrationError, match=r"pair 2: only 5 of 5 views .* at least 8 are needed\. Record"
    ):
        calibrate_rig(captures, board=BOARD)
