"""The CSV export: one row per frame set, angles and centres from the output files."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from handle_app.cli.main import main
from handle_app.core.export import ExportOptions, export_csv
from handle_app.core.export.csv_export import HEADER
from handle_app.core.hand.angles import joint_angles
from handle_app.core.session import Session
from helpers.samples import copy_sample

from .conftest import hide


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open() as handle:
        return list(csv.DictReader(handle))


def test_rows_match_the_outputs(processed_copy: Session, tmp_path: Path) -> None:
    session = processed_copy
    for frame in range(10, 60):
        session.output_path(frame).unlink()
    report = export_csv(session, tmp_path / "angles.csv")
    assert (report.frame_sets, report.processed) == (60, 10)
    assert "10-59 (50 of 60) are not processed" in report.problems[0]
    rows = _rows(tmp_path / "angles.csv")
    assert tuple(rows[0]) == HEADER
    assert [r["outcome"] for r in rows[8:12]] == ["complete", "complete", "unprocessed", "unprocessed"]
    config = session.read_output(4)
    assert config is not None
    for label, value in joint_angles(config).items():
        assert float(rows[4][label]) == pytest.approx(value, abs=1e-6)
    index_tip = next(j for j in config.joint_centres if (j.finger, j.name) == ("index", "tip"))
    assert float(rows[4]["index.tip.z"]) == pytest.approx(index_tip.position[2], abs=1e-6)
    assert float(rows[4]["timestamp"]) == pytest.approx(session.frame_set(4).timestamp, abs=1e-6)
    assert rows[4]["thumb.cmc.flexion"] == ""  # not reconstructed: an empty cell, never a made-up 0
    assert rows[20]["index.tip.z"] == "" and rows[20]["model_complete"] == ""


def test_filled_values_are_named_in_the_filled_column(processed_copy: Session, tmp_path: Path) -> None:
    session = processed_copy
    hide(session, [30], "ring", "dip", markers=False)
    export_csv(session, tmp_path / "filled.csv", ExportOptions(fill_gaps=2))
    rows = _rows(tmp_path / "filled.csv")
    assert rows[30]["filled"].split() == ["ring.dip"]
    assert rows[30]["ring.dip.x"] != "" and rows[29]["filled"] == ""


def test_cli_export(processed: Session, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "x.csv"
    assert main(["export", str(processed.path), "--format", "csv", "--output", str(out)]) == 0
    assert "60 frame sets (60 processed)" in capsys.readouterr().out
    assert out.read_text().startswith("frame,timestamp,outcome,model_complete,wrist.ru.flexion")


def test_unprocessed_session_exports_empty_rows_and_says_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = copy_sample("tip-to-tip", tmp_path / "raw")
    out = tmp_path / "x.csv"
    assert main(["export", str(target), "--output", str(out)]) == 1
    assert "no frame set is processed; run `handle-app process` first" in capsys.readouterr().err
    rows = _rows(out)
    assert len(rows) == 60 and {r["outcome"] for r in rows} == {"unprocessed"}
