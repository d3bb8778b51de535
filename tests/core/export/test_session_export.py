"""export_session's checks before anything is read: the options, every target, the cut-off."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from conftest import SessionFactory
from handle_app.core.errors import OptionError, OutputTargetError
from handle_app.core.export import ExportFormat, ExportOptions, export_session, session_export
from handle_app.core.export.session_export import export_targets


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"fill_gaps": -1}, "fill gaps -1: give the longest gap to fill as a whole number of samples"),
        ({"fill_gaps": 1.5}, "fill gaps 1.5: "),
        ({"fill_gaps": True}, "fill gaps True: "),
        ({"lowpass_hz": 0.0}, "low-pass 0.0: give the cut-off as a positive frequency in Hz"),
        ({"lowpass_hz": -6.0}, "low-pass -6.0: "),
        ({"lowpass_hz": float("nan")}, "low-pass nan: "),
        ({"lowpass_hz": float("inf")}, "low-pass inf: "),
        ({"lowpass_hz": "6"}, "low-pass '6': "),
    ],
)
def test_options_no_export_can_use_are_refused(fields: dict[str, object], message: str) -> None:
    with pytest.raises(OptionError, match=message.replace("(", r"\(").replace(".", r"\.")):
        ExportOptions(**fields)  # type: ignore[arg-type]


def test_options_an_export_can_use_are_kept() -> None:
    assert ExportOptions(fill_gaps=3, lowpass_hz=6).lowpass_hz == 6
    assert ExportOptions().fill_gaps == 0 and ExportOptions().lowpass_hz is None


@pytest.fixture
def nothing_read(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """load_results replaced by one that fails the test where it is called."""
    calls: list[str] = []

    def refused(*_args: object, **_kwargs: object) -> None:
        calls.append("load_results")
        raise AssertionError("the export read the results before it checked its targets")

    monkeypatch.setattr(session_export, "load_results", refused)
    return calls


def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def _under_a_file(path: Path) -> Path:
    (path.parent / "a-file").write_text("x")
    return path.parent / "a-file" / "sub" / "out.c3d"


@pytest.mark.parametrize(
    ("target", "message"),
    [
        (lambda session, _tmp: session.path / "root.xml", "is one of the session's own files"),
        (lambda _session, tmp: (tmp / "taken.c3d").mkdir() or tmp / "taken.c3d", "is a folder"),
        (lambda _session, tmp: _fifo(tmp / "pipe.c3d"), "is a FIFO"),
        (lambda _session, tmp: _under_a_file(tmp / "out.c3d"), "a-file is a file, not a folder"),
    ],
    ids=["own-file", "a-folder", "a-fifo", "under-a-file"],
)
def test_a_bad_target_fails_before_anything_is_read(
    make_session: SessionFactory, tmp_path: Path, nothing_read: list[str], target, message: str
) -> None:
    session = make_session()
    with pytest.raises(OutputTargetError, match=message):
        export_session(session, ExportFormat.C3D, target(session, tmp_path))
    assert nothing_read == []


def test_a_bad_second_target_fails_before_anything_is_read(
    make_session: SessionFactory, tmp_path: Path, nothing_read: list[str]
) -> None:
    (tmp_path / "hand.bvh.filled.csv").mkdir()  # BVH's filled table cannot be written
    with pytest.raises(OutputTargetError, match=r"hand\.bvh\.filled\.csv: is a folder"):
        export_session(make_session(), ExportFormat.BVH, tmp_path / "hand.bvh")
    assert nothing_read == [] and not (tmp_path / "hand.bvh").exists()


def test_a_cutoff_above_half_the_rate_fails_before_anything_is_read(
    make_session: SessionFactory, tmp_path: Path, nothing_read: list[str]
) -> None:
    session = make_session()  # 60 frames per second
    with pytest.raises(OptionError, match=r"low-pass 40 Hz: the cut-off must lie between 0 and 30 Hz"):
        export_session(session, ExportFormat.TRC, tmp_path / "out.trc", ExportOptions(lowpass_hz=40.0))
    assert nothing_read == []


@pytest.mark.parametrize("fmt", list(ExportFormat))
def test_the_files_written_are_the_targets_checked(
    make_session: SessionFactory, tmp_path: Path, fmt: ExportFormat
) -> None:
    path, options = tmp_path / f"out.{fmt.value}", ExportOptions(fill_gaps=2)
    report = export_session(make_session(), fmt, path, options)
    assert report.files == export_targets(fmt, path, options)
    assert all(p.is_file() for p in report.files)
