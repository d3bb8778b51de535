"""A synthetic session is a valid session whose truth matches its images."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.cli.main import main
from handle_app.core.errors import SessionExistsError, SynthError
from handle_app.core.session import Session
from handle_app.core.synth.ground_truth import read_ground_truth
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.synthesize import SynthOptions, synthesize_session


@pytest.fixture(scope="module")
def tip_to_tip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("synth") / "tip"
    synthesize_session(path, SynthOptions(Motion.TIP_TO_TIP, 4, workers=1))
    return path


def test_session_is_valid(tip_to_tip: Path) -> None:
    session = Session.open(tip_to_tip)
    assert session.check() == []
    assert [fs.index for fs in session.frame_sets()] == [0, 1, 2, 3]
    assert session.description.camera(2).device == "synthetic"
    for camera_id in (1, 2, 3):
        frame = session.frames[camera_id].frames[0]
        image = cv2.imread(str(session.image_path(camera_id, frame)))
        assert image is not None and image.shape == (480, 640, 3)


def test_truth_has_every_marker(tip_to_tip: Path) -> None:
    truth = read_ground_truth(tip_to_tip / "ground_truth.json")
    assert truth.motion == "tip-to-tip" and len(truth.frames) == 4
    frame = truth.frames[0]
    assert len(frame.markers) == 23
    assert {m.finger for m in frame.markers} == {"thumb", "index", "middle", "ring", "little", "wrist"}
    assert len(frame.angles_deg) == 23
    assert "index.tip" in frame.joint_centres and "wrist.ru" in frame.joint_centres
    session = Session.open(tip_to_tip)
    assert [f.timestamp for f in truth.frames] == [r.timestamp for r in session.frames[2].frames]


def test_thresholds_segment_visible_markers(tip_to_tip: Path) -> None:
    """The session's own thresholds (cv2.inRange as oracle) cover each visible marker's centre."""
    session = Session.open(tip_to_tip)
    truth = read_ground_truth(tip_to_tip / "ground_truth.json")
    thresholds = session.calibration.color_thresholds
    checked = 0
    for frame in truth.frames:
        for camera_id in (1, 2, 3):
            record = session.frames[camera_id].by_index()[frame.index]
            image = cv2.imread(str(session.image_path(camera_id, record)))
            assert image is not None
            hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)
            for marker in frame.markers:
                if marker.coverage[camera_id - 1] < 0.95 or marker.color is None:
                    continue
                u, v = np.round(marker.pixel[camera_id - 1]).astype(int)
                window = hsv[v - 1 : v + 2, u - 1 : u + 2]
                color = thresholds.by_name(marker.color)
                inside = np.zeros(window.shape[:2], bool)
                for hsv_range in color.ranges:
                    lower = np.array(hsv_range.lower.as_tuple())
                    upper = np.array(hsv_range.upper.as_tuple())
                    inside |= np.all((window >= lower) & (window < upper), axis=-1)
                assert inside.any(), (frame.index, camera_id, marker.key)
                checked += 1
    assert checked > 200


def test_same_result_whatever_the_workers(tmp_path: Path, tip_to_tip: Path) -> None:
    synthesize_session(tmp_path / "two", SynthOptions(Motion.TIP_TO_TIP, 4, workers=2))
    for camera_id in (1, 2, 3):
        a = (tip_to_tip / f"cam_{camera_id}" / "000003.jpg").read_bytes()
        b = (tmp_path / "two" / f"cam_{camera_id}" / "000003.jpg").read_bytes()
        assert a == b


def test_bad_input(tmp_path: Path, tip_to_tip: Path) -> None:
    with pytest.raises(SynthError, match="there is no motion 'wave'"):
        Motion.parse("wave")
    with pytest.raises(SynthError, match="must be positive, is 0"):
        SynthOptions(Motion.FIST, 0)
    before = sorted(p.name for p in tip_to_tip.iterdir())
    with pytest.raises(SessionExistsError, match="nothing was overwritten"):
        synthesize_session(tip_to_tip, SynthOptions(Motion.FIST, 2, workers=1))
    assert sorted(p.name for p in tip_to_tip.iterdir()) == before


def test_cli_errors_are_one_line(
    tmp_path: Path, tip_to_tip: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["synth", "--motion", "wave", "--frames", "3", str(tmp_path / "a")]) == 2
    assert capsys.readouterr().err.startswith(
        "handle-app: error: there is no motion 'wave'; motions are wrist,"
    )
    assert main(["synth", "--motion", "fist", "--frames", "-1", str(tmp_path / "b")]) == 2
    assert "must be positive" in capsys.readouterr().err
    assert main(["synth", "--motion", "fist", "--frames", "2", str(tip_to_tip)]) == 2
    assert "already exists and is not empty" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_cli_writes_a_session(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "rod"
    assert main(["synth", "--motion", "rod", "--frames", "3", "--workers", "1", str(out)]) == 0
    assert "3 frame sets of 'rod'" in capsys.readouterr().out
    truth = read_ground_truth(out / "ground_truth.json")
    assert truth.frames[0].objects["rod"]["length"] == pytest.approx(100.0)
    assert Session.open(out).check() == []
