"""The export's results from the results index equal the results from the output files."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from handle_app.core.export import ExportFormat, ExportOptions, export_session, results
from handle_app.core.export.results import load_results
from handle_app.core.hand.anatomy import Finger
from handle_app.core.pipeline.results_index import INDEX_FILE, ResultsIndex, refresh_results_index
from handle_app.core.session import HandConfiguration, Session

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


def _file_reads(monkeypatch: pytest.MonkeyPatch) -> list[Path]:
    """Every output file the export reads from now on."""
    seen: list[Path] = []
    real = results.read_output_quickly

    def counting(path: Path, **kwargs: bool) -> HandConfiguration:
        seen.append(Path(path))
        return real(path, **kwargs)

    monkeypatch.setattr(results, "read_output_quickly", counting)
    return seen


@pytest.mark.parametrize("fmt", [ExportFormat.BVH, ExportFormat.C3D, ExportFormat.CSV])
def test_a_current_index_reads_no_output_file(
    processed_copy: Session, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, fmt: ExportFormat
) -> None:
    index = ResultsIndex.load(processed_copy.output_folder)
    assert index is not None and index.kinematics_failed is not None
    reads = _file_reads(monkeypatch)
    export_session(processed_copy, fmt, tmp_path / f"out.{fmt.value}")
    expected = {  # rows without angles (no base frame) are read for the angles' reason
        ExportFormat.CSV: int((~np.isfinite(index.angles).any(axis=1)).sum()),
        ExportFormat.BVH: int(index.kinematics_failed.sum()),
        ExportFormat.C3D: 0,
    }[fmt]
    assert len(reads) == expected


def test_stale_markers_and_kinematics_rows_are_read_again(processed_copy: Session) -> None:
    folder = processed_copy.output_folder
    index = ResultsIndex.load(folder)
    assert index is not None and index.markers is not None
    assert index.base_frames is not None and index.bone_axes is not None
    frame = int(index.frames[np.flatnonzero(np.isfinite(index.bone_axes).all(axis=(1, 2)))[0]])
    row = index.row(frame)
    assert row is not None
    index.markers[row] += 5.0  # the index says otherwise than the file, at the file's stamp
    index.bone_axes[row] = -index.bone_axes[row]
    index.base_frames[row, :3, :3] = np.eye(3)
    index.save(folder)
    trusted = load_results(processed_copy, kinematics=True)
    sample = int(np.flatnonzero(trusted.frame_sets == frame)[0])
    np.testing.assert_array_equal(trusted.markers[sample], index.markers[row])  # a current row is used
    hide(processed_copy, [frame], "little", "tip")  # the file changes: its row is stale
    reread = load_results(processed_copy, kinematics=True)
    (folder / INDEX_FILE).unlink()
    truth = load_results(processed_copy, kinematics=True)  # from the files alone
    assert reread.root_rotation is not None and truth.root_rotation is not None
    assert reread.bone_axes is not None and truth.bone_axes is not None
    np.testing.assert_array_equal(reread.markers, truth.markers)
    np.testing.assert_array_equal(reread.root_rotation, truth.root_rotation)
    np.testing.assert_array_equal(reread.bone_axes, truth.bone_axes)
    assert not np.array_equal(reread.root_rotation[sample], np.eye(3))


def test_a_row_whose_chains_cannot_be_followed_is_read_for_its_reason(
    processed_copy: Session, monkeypatch: pytest.MonkeyPatch
) -> None:
    config = processed_copy.read_output(10)
    assert config is not None and config.chains.get(Finger.INDEX)
    config.chains[Finger.INDEX] = [replace(f, number=f.number + 1) for f in config.chains[Finger.INDEX]]
    processed_copy.write_output(config)
    index = refresh_results_index(processed_copy)
    row = index.row(10)
    assert row is not None and index.kinematics_failed is not None and index.kinematics_failed[row]
    assert not np.isfinite(index.angles[row]).any()
    reads = _file_reads(monkeypatch)
    loaded = load_results(processed_copy, kinematics=True, angles=False)
    assert processed_copy.output_path(10) in reads
    assert any("000010.xml" in p and "frame_3 where frame_2 belongs" in p for p in loaded.problems)
