"""The export's results from the results index equal the results from the output files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from handle_app.core.export import ExportFormat, ExportOptions, export_session
from handle_app.core.export.results import load_results
from handle_app.core.pipeline.results_index import INDEX_FILE, ResultsIndex
from handle_app.core.session import Session

from .conftest import hide


def _export(
    session: Session, fmt: ExportFormat, folder: Path
) -> tuple[dict[str, bytes], list[str], list[str]]:
    report = export_session(session, fmt, folder / f"out.{fmt.value}", ExportOptions(fill_gaps=3))
    return {p.name: p.read_bytes() for p in report.files}, report.problems, report.notes


@pytest.mark.parametrize("fmt", list(ExportFormat))
def test_index_and_files_give_identical_exports(
    processed_copy: Session, tmp_path: Path, fmt: ExportFormat
) -> None:
    hide(processed_copy, range(20, 23), "index", "dip")  # occluded frame sets: the index re-reads them
    hide(processed_copy, [40], "ring")
    index_file = processed_copy.output_folder / INDEX_FILE
    assert ResultsIndex.load(processed_copy.output_folder) is not None
    from_index = _export(processed_copy, fmt, tmp_path / "index")
    index_file.unlink()
    from_files = _export(processed_copy, fmt, tmp_path / "files")
    assert not index_file.exists()  # the export does not write the index
    assert from_index == from_files


def test_a_current_index_row_is_used_and_a_stale_one_is_not(processed_copy: Session) -> None:
    folder = processed_copy.output_folder
    index = ResultsIndex.load(folder)
    assert index is not None
    frame = int(index.frames[5])
    row = index.row(frame)
    assert row is not None
    index.angles[row] += 1.0  # the index says otherwise than the file, at the file's stamp
    index.save(folder)
    shifted = load_results(processed_copy)
    sample = int(np.flatnonzero(shifted.frame_sets == frame)[0])
    hide(processed_copy, [frame], "little", "tip")  # the file changes: its row is stale
    reread = load_results(processed_copy)
    (folder / INDEX_FILE).unlink()
    truth = load_results(processed_copy)  # from the files alone
    assert shifted.angles is not None and reread.angles is not None
    np.testing.assert_allclose(shifted.angles[sample] - 1.0, reread.angles[sample], equal_nan=True, atol=1e-9)
    np.testing.assert_array_equal(reread.angles, truth.angles)
