"""``handle-app export``: every format, its exit codes and messages."""

from __future__ import annotations

from pathlib import Path

import pytest

from handle_app.cli.main import main


@pytest.mark.parametrize(
    ("fmt", "names"),
    [
        ("c3d", ["markers.c3d"]),
        ("trc", ["markers.trc"]),
        ("bvh", ["hand.bvh", "hand.bvh.filled.csv"]),
        ("shadow", ["shadow_hand.json", "shadow_hand.csv"]),
        ("csv", ["joint_angles.csv"]),
    ],
)
def test_every_format_exports_what_exists_and_lists_what_is_missing(
    partly_processed_copy: Path, capsys: pytest.CaptureFixture[str], fmt: str, names: list[str]
) -> None:
    session = partly_processed_copy
    assert main(["export", str(session), "--format", fmt, "--fill-gaps", "3"]) == 1
    captured = capsys.readouterr()
    for name in names:
        assert (session / "export" / name).is_file()
        assert f"wrote {session / 'export' / name}" in captured.out
    assert "frame sets 8-59 (52 of 60) are not processed: run `handle-app process`" in captured.err


def test_bad_options_are_usage_errors(
    partly_processed_path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["export", str(partly_processed_path), "--fill-gaps", "-1"]) == 2
    assert "fill gaps -1: give the longest gap to fill as a whole number" in capsys.readouterr().err
    assert main(["export", str(partly_processed_path), "--lowpass", "0"]) == 2
    assert "low-pass 0.0: give the cut-off as a positive frequency in Hz" in capsys.readouterr().err
    out = tmp_path / "nyquist.trc"
    arguments = [
        "export",
        str(partly_processed_path),
        "--format",
        "trc",
        "--lowpass",
        "40",
        "--output",
        str(out),
    ]
    assert main(arguments) == 2
    assert "must lie between 0 and 29.9" in capsys.readouterr().err  # half the rate
    assert not out.exists()


def test_an_unwritable_target_is_named(
    partly_processed_path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "taken.c3d"
    folder.mkdir()
    assert main(["export", str(partly_processed_path), "--format", "c3d", "--output", str(folder)]) == 2
    assert f"{folder}: is a folder; handle-app writes only regular files" in capsys.readouterr().err
