"""The CSV export: one row per frame set, angles and centres from the output files."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import pytest

from handle_app.cli.main import main
from handle_app.core.errors import ProcessingError
from handle_app.core.hand.angles import fingertip_distances, joint_angles
from handle_app.core.pipeline.export import HEADER, export_csv
from handle_app.core.pipeline.runner import FrameRange, ProcessingOptions, process_session
from handle_app.core.session import Session

SAMPLE = Path(__file__).parents[3] / "sessions_sample" / "finger-flex"


@pytest.fixture(scope="module")
def processed(tmp_path_factory: pytest.TempPathFactory) -> Session:
    target = tmp_path_factory.mktemp("export") / "flex"
    shutil.copytree(SAMPLE, target, ignore=shutil.ignore_patterns("output", ".output-*"))
    session = Session.open(target)
    process_session(session, ProcessingOptions(workers=1, frames=FrameRange(0, 9)))
    return session


def test_rows_match_the_outputs(processed: Session, tmp_path: Path) -> None:
    summary = export_csv(processed, tmp_path / "angles.csv")
    assert (summary.rows, summary.processed) == (60, 10)
    with (tmp_path / "angles.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == HEADER
    assert [r["outcome"] for r in rows[8:12]] == ["complete", "complete", "unprocessed", "unprocessed"]
    config = processed.read_output(4)
    assert config is not None
    for label, value in joint_angles(config).items():
        assert float(rows[4][label]) == pytest.approx(value, abs=1e-6)
    index_tip = next(j for j in config.joint_centres if (j.finger, j.name) == ("index", "tip"))
    assert float(rows[4]["index.tip.z"]) == pytest.approx(index_tip.position[2], abs=1e-6)
    assert rows[4]["thumb.cmc.flexion"] == ""  # not reconstructed: an empty cell, never a made-up 0


def test_cli_export(processed: Session, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "x.csv"
    assert main(["export", str(processed.path), "--format", "csv", "--output", str(out)]) == 1
    assert "60 frame sets (10 processed)" in capsys.readouterr().out
    assert out.read_text().startswith("frame,timestamp,outcome,model_complete,wrist.ru.flexion")


def test_unprocessed_session(tmp_path: Path) -> None:
    target = tmp_path / "raw"
    shutil.copytree(SAMPLE, target, ignore=shutil.ignore_patterns("output", ".output-*"))
    with pytest.raises(ProcessingError, match="run `handle-app process` first"):
        export_csv(Session.open(target), tmp_path / "x.csv")


def test_every_cell_is_the_output_files_value(processed: Session, tmp_path: Path) -> None:
    """The export (from the results index) against each file read and computed on its own."""
    export_csv(processed, tmp_path / "all.csv")
    with (tmp_path / "all.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    for row in rows:
        config = processed.read_output(int(row["frame"]))
        if config is None:
            assert row["outcome"] == "unprocessed" and row["index.tip.x"] == ""
            continue
        expected = {**joint_angles(config), **fingertip_distances(config)}
        expected |= {
            f"{j.finger}.{j.name}.{axis}": float(v)
            for j in config.joint_centres
            for axis, v in zip("xyz", j.position, strict=True)
        }
        for column in HEADER[4:]:
            value = expected.get(column)
            text = "" if value is None else f"{value:.6f}".replace("-0.000000", "0.000000")
            assert row[column] == text, (row["frame"], column)
