"""``calibrate-pair``, ``calibrate-rig``, ``calibrate-thresholds`` and ``evaluate-rod`` end to end."""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.cli.exit_codes import ExitCode
from handle_app.cli.main import main
from handle_app.core.session.color_thresholds import read_color_thresholds
from handle_app.core.session.stereo import read_stereo
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.rig import thesis_rig
from helpers.calibration_data import (
    BOARD_FRAMES,
    PLATE_FRAMES,
    extract_pair_folders,
    extract_plate_folders,
    shared_session,
)

pytestmark = pytest.mark.slow

BOARD_ARGS = ["--board", "9x6", "--square", "25"]
OLD = b"a calibration that must survive"


def _imread(path: Path) -> np.ndarray:
    image = cv2.imread(str(path))
    assert image is not None, path
    return image


@pytest.fixture(scope="module")
def rig_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    session = shared_session(tmp_path_factory, Motion.CHECKERBOARD, BOARD_FRAMES)
    return extract_pair_folders(session, tmp_path_factory.mktemp("rig_layout"))


@pytest.fixture(scope="module")
def plates_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    session = shared_session(tmp_path_factory, Motion.COLOR_PLATES, PLATE_FRAMES)
    return extract_plate_folders(session, tmp_path_factory.mktemp("plates"))


def _old_file(path: Path) -> Path:
    path.write_bytes(OLD)
    return path


def _one_line_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("handle-app: error: "), err
    return lines[0]


def test_calibrate_pair(rig_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    output = tmp_path / "p1_stereo.xml"
    code = main(["calibrate-pair", str(rig_dir / "pair_1" / "cam_1"), str(rig_dir / "pair_1" / "cam_2"),
                 *BOARD_ARGS, "--output", str(output)])  # fmt: skip
    out = capsys.readouterr().out
    assert code == ExitCode.OK
    for text in (
        "stereo RMS",
        "baseline",
        "focal length",
        "principal point",
        "per-view reprojection",
        "wrote",
    ):
        assert text in out
    written = read_stereo(output)
    assert written.rms is not None and written.rms < 0.2
    assert abs(written.baseline - thesis_rig().stereo_pair(1).baseline) < 0.5


def test_calibrate_pair_fewer_left_than_right(
    rig_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    left = tmp_path / "left"
    shutil.copytree(rig_dir / "pair_1" / "cam_1", left)
    removed = sorted(left.iterdir())[-1]
    removed.unlink()
    output = _old_file(tmp_path / "p1_stereo.xml")
    code = main(
        ["calibrate-pair", str(left), str(rig_dir / "pair_1" / "cam_2"), *BOARD_ARGS, "--output", str(output)]
    )
    assert code == ExitCode.ERROR
    line = _one_line_error(capsys.readouterr().err)
    assert "15 left and 16 right images" in line and removed.name in line
    assert output.read_bytes() == OLD


def test_calibrate_pair_empty_folder(
    rig_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "left").mkdir()
    output = _old_file(tmp_path / "p1_stereo.xml")
    code = main(["calibrate-pair", str(tmp_path / "left"), str(rig_dir / "pair_1" / "cam_2"), *BOARD_ARGS,
                 "--output", str(output)])  # fmt: skip
    assert code == ExitCode.ERROR
    assert "left: holds no images" in _one_line_error(capsys.readouterr().err)
    assert output.read_bytes() == OLD


def test_calibrate_pair_wrong_board(
    rig_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    left, right = tmp_path / "left", tmp_path / "right"
    for folder, source in ((left, "cam_1"), (right, "cam_2")):
        folder.mkdir()
        for image in sorted((rig_dir / "pair_1" / source).iterdir())[:4]:
            shutil.copyfile(image, folder / image.name)
    output = _old_file(tmp_path / "p1_stereo.xml")
    code = main(
        ["calibrate-pair", str(left), str(right), "--board", "8x5", "--square", "25", "--output", str(output)]
    )
    assert code == ExitCode.ERROR
    line = _one_line_error(capsys.readouterr().err)
    assert "8x5 board was found in none of the 4 views (a larger board was seen in" in line
    assert output.read_bytes() == OLD


def test_calibrate_pair_images_of_different_sizes(
    rig_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    right = tmp_path / "right"
    shutil.copytree(rig_dir / "pair_1" / "cam_2", right)
    odd = sorted(right.iterdir())[3]
    cv2.imwrite(str(odd), cv2.resize(_imread(odd), (320, 240)))
    output = _old_file(tmp_path / "p1_stereo.xml")
    code = main(
        [
            "calibrate-pair",
            str(rig_dir / "pair_1" / "cam_1"),
            str(right),
            *BOARD_ARGS,
            "--output",
            str(output),
        ]
    )
    assert code == ExitCode.ERROR
    assert f"{odd.name}: image is 320x240" in _one_line_error(capsys.readouterr().err)
    assert output.read_bytes() == OLD


def test_calibrate_pair_too_few_views(
    rig_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    output = _old_file(tmp_path / "p1_stereo.xml")
    code = main(["calibrate-pair", str(rig_dir / "pair_1" / "cam_1"), str(rig_dir / "pair_1" / "cam_2"),
                 *BOARD_ARGS, "--min-views", "20", "--output", str(output)])  # fmt: skip
    assert code == ExitCode.ERROR
    assert "only 16 of 16 views" in _one_line_error(capsys.readouterr().err)
    assert output.read_bytes() == OLD


def test_calibrate_rig(rig_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["calibrate-rig", str(rig_dir), *BOARD_ARGS, "--output-dir", str(tmp_path), "--multiview"])
    out = capsys.readouterr().out
    assert code == ExitCode.OK
    assert "camera 2 between the pairs" in out and "three-camera refinement" in out
    rig = thesis_rig()
    for pair in (1, 2):
        written = read_stereo(tmp_path / f"p{pair}_stereo.xml")
        assert abs(written.baseline - rig.stereo_pair(pair).baseline) < 0.5


def test_calibrate_rig_missing_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "pair_1" / "cam_1").mkdir(parents=True)
    code = main(["calibrate-rig", str(tmp_path), *BOARD_ARGS])
    assert code == ExitCode.ERROR
    assert "pair_1/cam_2: missing" in _one_line_error(capsys.readouterr().err)
    assert not (tmp_path / "p1_stereo.xml").exists()


def test_calibrate_thresholds(plates_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    output = tmp_path / "color_thresholds.xml"
    code = main(["calibrate-thresholds", str(plates_dir), "--output", str(output)])
    out = capsys.readouterr().out
    assert code == ExitCode.OK, out
    assert "red (middle)" in out and "wrote" in out
    thresholds = read_color_thresholds(output)
    assert thresholds.wrist_color.name == "yellow"
    assert len(thresholds.by_name("red").ranges) == 2


def test_calibrate_thresholds_missing_finger(
    plates_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plates = tmp_path / "plates"
    shutil.copytree(plates_dir, plates)
    shutil.rmtree(plates / "green_ring")
    output = _old_file(tmp_path / "color_thresholds.xml")
    code = main(["calibrate-thresholds", str(plates), "--output", str(output)])
    assert code == ExitCode.ERROR
    assert "no plate folder for the finger(s) ring" in _one_line_error(capsys.readouterr().err)
    assert output.read_bytes() == OLD


def test_evaluate_rod(
    tmp_path_factory: pytest.TempPathFactory, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("handle_app.core.stereo.reconstruct")
    session = shared_session(tmp_path_factory, Motion.ROD, 8, workers=1)
    plot = tmp_path / "rod.png"
    code = main(["evaluate-rod", str(session), "--plot", str(plot)])
    out = capsys.readouterr().out
    assert code == ExitCode.OK, out
    assert "8 of 8 frame sets measured" in out
    for text in ("first pair", "second pair", "both pairs", "suggested merge thresholds"):
        assert text in out
    image = _imread(plot)
    assert image is not None and image.shape[2] == 3


def test_evaluate_rod_not_a_session(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["evaluate-rod", str(tmp_path / "nowhere")])
    assert code == ExitCode.ERROR
    assert "no such session folder" in _one_line_error(capsys.readouterr().err)
