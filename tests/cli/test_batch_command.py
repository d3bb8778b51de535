"""``handle-app batch``: the report, the exit codes, the errors of bad options."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from handle_app.cli.main import main
from helpers.batch_sessions import sample_copy


def test_batch_prints_and_writes_its_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a = sample_copy(tmp_path / "lab", "a", frames=4)
    b = sample_copy(tmp_path / "lab", "b", sample="finger-flex", frames=4)
    report = tmp_path / "report.csv"

    assert main(["batch", str(tmp_path / "lab"), "--workers", "2", "--report", str(report)]) == 0

    out = capsys.readouterr().out
    assert "sessions: 2 (complete: 2)" in out and "frame sets processed: 8" in out
    rows = list(csv.DictReader(report.read_text().splitlines()))
    assert [(r["session"], r["status"], r["frame_sets"]) for r in rows] == [
        (str(a), "complete", "4"),
        (str(b), "complete", "4"),
    ]
    assert all(float(r["seconds"]) > 0 for r in rows)

    as_json = tmp_path / "again.json"
    assert main(["batch", str(tmp_path / "lab"), "--report", str(as_json)]) == 0
    assert [s["status"] for s in json.loads(as_json.read_text())["sessions"]] == ["up-to-date"] * 2


def test_a_failed_session_makes_exit_code_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sample_copy(tmp_path / "lab", "a", frames=2)
    broken = sample_copy(tmp_path / "lab", "b", frames=2)
    (broken / "hand_dimensions.xml").unlink()

    assert main(["batch", str(tmp_path / "lab"), "--workers", "1"]) == 1

    out = capsys.readouterr().out
    assert "failed: 1" in out and "hand_dimensions.xml" in out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--workers", "0"], "--workers 0"),
        (["--report", "{tmp}"], "is a folder"),
        (["--report", "{tmp}/nowhere/r.csv"], "does not exist"),
        (["--scheduler", "tcp://127.0.0.1:9", "--engine", "processes"], "--engine processes"),
    ],
)
def test_bad_options_are_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], message: str
) -> None:
    sample_copy(tmp_path, "a", frames=2)
    args = [x.replace("{tmp}", str(tmp_path)) for x in extra]
    assert main(["batch", str(tmp_path / "a"), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_no_sessions_found_is_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["batch", str(tmp_path)]) == 2
    assert "no sessions" in capsys.readouterr().err
