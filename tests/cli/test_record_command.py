"""``handle-app record`` end to end with the synthetic and replay sources."""

from __future__ import annotations

from pathlib import Path

import pytest

from handle_app.cli.main import main
from handle_app.core.session import Session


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
        (["--source", "synthetic", "--seconds", "0"], "--seconds must be positive"),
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
