"""``handle-app record`` end to end with the synthetic and replay sources."""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import pytest

from handle_app.cli.main import main
from handle_app.core.capture.calibration import DEFAULT_CALIBRATION
from handle_app.core.capture.camera_mapping import read_camera_mapping
from handle_app.core.session import CalibrationSet, Session
from handle_app.core.session.lock import session_lock


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    base = tmp_path_factory.mktemp("record")
    cache = base / "cache"
    mp = pytest.MonkeyPatch()
    mp.setenv("XDG_CACHE_HOME", str(cache))
    try:
        assert (
            main(
                [
                    "record",
                    "--source",
                    "synthetic",
                    "--loop-frames",
                    "2",
                    "--seconds",
                    "1",
                    "--output",
                    str(base / "s"),
                ]
            )
            == 0
        )
    finally:
        mp.undo()
    return base / "s"


def test_synthetic_recording(recorded: Path, capsys: pytest.CaptureFixture[str]) -> None:
    session = Session.open(recorded)
    assert all(len(f.frames) >= 50 for f in session.frames.values())
    assert session.description.camera(1).device == "synthetic:tip-to-tip"


def test_an_existing_session_is_never_overwritten(recorded: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = sorted(p.name for p in (recorded / "cam_1").iterdir())
    assert main(["record", "--source", "synthetic", "--seconds", "1", "--output", str(recorded)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert sorted(p.name for p in (recorded / "cam_1").iterdir()) == before


def test_replay_recording(recorded: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["record", "--source", f"replay:{recorded}", "--output", str(tmp_path / "r")]) in (0, 1)
    out = capsys.readouterr().out
    assert "camera 3 (replay:" in out and "fps" in out
    assert len(Session.open(tmp_path / "r").frames[2].frames) >= 40


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--source", "v4l2", "--devices", "/dev/nonexistent0,/dev/nonexistent1"],
            "three cameras are needed, found 2",
        ),
        (["--source", "webcam"], "--source webcam: use v4l2, synthetic or replay:SESSION"),
        (["--source", "synthetic", "--seconds", "0"], "--seconds: must be positive"),
        (["--source", "synthetic", "--seconds", "inf"], "--seconds: 'inf' is not a finite number"),
        (["--source", "synthetic", "--jpeg-quality", "500"], "--jpeg-quality: 500 is not from 1 to 100"),
        (
            [
                "--source",
                "v4l2",
                "--devices",
                "/dev/nonexistent0,/dev/nonexistent1,/dev/nonexistent2",
                "--calibration",
                "/nonexistent",
            ],
            "no such calibration folder",
        ),
    ],
)
def test_bad_input(args: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["record", *args, "--output", str(tmp_path / "x")]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_the_default_calibration_names_what_is_missing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = [
        "record",
        "--source",
        "v4l2",
        "--devices",
        "/dev/nonexistent0,/dev/nonexistent1,/dev/nonexistent2",
    ]
    assert main([*args, "--output", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "hand_dimensions.xml" in err or "no such camera" in err


def test_list_says_what_it_finds(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["record", "--list"]) in (0, 1)
    assert capsys.readouterr().out


@pytest.fixture
def cache(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.getbasetemp() / "record-cache"))


SYNTHETIC = ["record", "--source", "synthetic", "--loop-frames", "2"]


def test_a_simulated_stall_is_reported_by_camera_and_time_and_exits_1(
    cache: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(
        [*SYNTHETIC, "--seconds", "2.5", "--simulate", "stall=2@1+0.8", "--output", str(tmp_path / "s")]
    )
    captured = capsys.readouterr()
    assert code == 1
    assert re.search(r"fault: camera 2 at 1\.0\d s: stall \(ongoing\)", captured.err)
    assert "fault ended: camera 2 stall" in captured.err and "lasted 0.8" in captured.err
    assert "1 camera fault(s)" in captured.out
    assert '<fault camera="2" kind="stall"' in (tmp_path / "s" / "recording.xml").read_text()
    session = Session.open(tmp_path / "s")
    # camera 2 lacks the 48 frames of its stall; cameras 1 and 3 none (but what a busy machine discards)
    stalled = len(session.frames[2].frames)
    assert len(session.frames[1].frames) > stalled + 40 and len(session.frames[3].frames) > stalled + 40


def test_a_rate_the_driver_does_not_grant_is_refused_before_recording(
    cache: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([*SYNTHETIC, "--simulate", "fps=2:30", "--output", str(tmp_path / "s")]) == 2
    assert "camera 2 (synthetic:tip-to-tip) runs at 30 fps, not the 60 fps asked" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--simulate", "stall=4@1+1"], "--simulate stall=4@1+1: not a fault"),
        (["--simulate", "jitter=20"], "jitter must be 0-8 ms"),
        (["--source", "v4l2", "--simulate", "jitter=1"], "use it with --source synthetic"),
    ],
)
def test_bad_faults_are_refused(
    args: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["record", "--source", "synthetic", *args, "--output", str(tmp_path / "s")]) == 2
    assert message in capsys.readouterr().err


def test_an_unplugged_camera_leaves_a_processable_session(
    cache: None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    session_path = tmp_path / "s"
    assert (
        main([*SYNTHETIC, "--seconds", "5", "--simulate", "unplug=1@1", "--output", str(session_path)]) == 1
    )
    captured = capsys.readouterr()
    assert "recording stopped: synthetic camera 1: the camera was unplugged" in captured.err
    session = Session.open(session_path)
    assert 55 <= len(session.frames[1].frames) <= 65
    assert main(["process", str(session_path), "--frames", "0:3", "--workers", "1"]) in (0, 1)
    assert len(list((session_path / "output").glob("*.xml"))) == 4


def test_the_camera_mapping_is_saved_with_the_calibration(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    calibration = tmp_path / "rig"
    shutil.copytree(DEFAULT_CALIBRATION, calibration)
    devices = [str(tmp_path / f"port{c}") for c in (1, 2, 3)]
    args = ["record", "--source", "v4l2", "--calibration", str(calibration), "--output", str(tmp_path / "s")]
    assert main([*args, "--devices", ",".join(devices), "--save-mapping"]) == 2  # no such cameras
    assert "camera mapping saved" in capsys.readouterr().err
    mapping = read_camera_mapping(calibration)
    assert mapping is not None and mapping.devices == {1: devices[0], 2: devices[1], 3: devices[2]}
    assert CalibrationSet.load(calibration).index.extras  # the calibration still reads, mapping kept
    assert main(args) == 2  # the saved mapping is used; its cameras are not plugged in
    assert f"camera 1 ({devices[0]}), camera 2" in capsys.readouterr().err


def _torn_copy(recorded: Path, folder: Path) -> tuple[Path, Path]:
    """``recorded`` copied to ``folder/torn`` with camera 2's data.xml cut short (the last write
    torn); the session and that file."""
    session = folder / "torn"
    shutil.copytree(recorded, session)
    data = session / "cam_2" / "data.xml"
    data.write_bytes(data.read_bytes()[:-30])
    return session, data


def test_repair_cuts_a_torn_frame_list_back(
    recorded: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    session, data = _torn_copy(recorded, tmp_path)
    assert main(["record", "--repair", str(session)]) == 0
    listed = len(Session.open(session).frames[2].frames)
    assert listed == len(Session.open(recorded).frames[2].frames) - 1
    assert f"{data}: {listed} frames listed" in capsys.readouterr().out


def test_repair_waits_for_a_run_writing_the_session(
    recorded: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    session, data = _torn_copy(recorded, tmp_path)
    torn = data.read_bytes()
    with session_lock(session, doing="processed"):  # a `process` of it runs
        assert main(["record", "--repair", str(session)]) == 2
    error = capsys.readouterr().err
    assert f"being processed by pid {os.getpid()} on host " in error and "try again when it ends" in error
    assert data.read_bytes() == torn  # nothing was changed
    assert main(["record", "--repair", str(session)]) == 0
