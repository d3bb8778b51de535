"""The results index: written by processing, validated against the output files, rebuilt when stale."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from handle_app.core.pipeline import results_index
from handle_app.core.pipeline.results_index import (
    INDEX_FILE,
    ResultsIndex,
    refresh_results_index,
    session_trajectories,
)
from handle_app.core.pipeline.runner import FrameOutcome, FrameRange, ProcessingOptions, process_session
from handle_app.core.session import HandConfiguration, Session
from handle_app.core.session.trajectories import load_trajectories


@pytest.fixture
def processed(partly_processed_copy: Path) -> Session:
    return Session.open(partly_processed_copy)


def _reads(monkeypatch: pytest.MonkeyPatch) -> list[Path]:
    """Every output file the index reads from now on."""
    seen: list[Path] = []
    real = results_index.read_output_quickly

    def counting(path: Path) -> HandConfiguration:
        seen.append(Path(path))
        return real(path)

    monkeypatch.setattr(results_index, "read_output_quickly", counting)
    return seen


def test_processing_writes_an_index_that_matches_the_files(processed: Session, monkeypatch) -> None:
    assert (processed.output_folder / INDEX_FILE).is_file()
    reads = _reads(monkeypatch)
    index = refresh_results_index(processed)
    assert reads == []  # every row valid: no file read
    assert index.frames.tolist() == list(range(8))
    frames = np.array(processed.frame_set_indices())
    from_index = session_trajectories(index, frames)
    from_files = load_trajectories(processed)
    np.testing.assert_array_equal(from_index.processed, from_files.processed)
    np.testing.assert_array_equal(from_index.joint_centres, from_files.joint_centres)
    for label, series in from_files.angles.items():
        np.testing.assert_array_equal(from_index.angles[label], series, err_msg=label)
    assert sum(index.counts().values()) == 8
    assert index.outcome(0) in (FrameOutcome.COMPLETE, FrameOutcome.DEGRADED)


def test_a_changed_file_is_read_again_and_only_it(processed: Session, monkeypatch) -> None:
    path = processed.output_path(3)
    replacement = processed.output_path(5).read_bytes().replace(b'frame="5"', b'frame="3"', 1)
    path.write_bytes(replacement)
    stat = path.stat()
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10_000_000))
    reads = _reads(monkeypatch)
    index = refresh_results_index(processed)
    assert reads == [path]
    np.testing.assert_array_equal(index.joint_centres[3], index.joint_centres[5])
    assert refresh_results_index(processed) is not None and reads == [path]  # written back


def test_missing_or_torn_index_is_rebuilt(processed: Session, monkeypatch) -> None:
    expected = refresh_results_index(processed)
    (processed.output_folder / INDEX_FILE).write_bytes(b"PK\x03\x04 not a zip")
    assert ResultsIndex.load(processed.output_folder) is None
    reads = _reads(monkeypatch)
    rebuilt = refresh_results_index(processed)
    assert len(reads) == 8
    np.testing.assert_array_equal(rebuilt.angles, expected.angles)
    assert ResultsIndex.load(processed.output_folder) is not None
    (processed.output_folder / INDEX_FILE).unlink()
    assert len(refresh_results_index(processed)) == 8 and len(reads) == 16


def test_removed_and_unreadable_files(processed: Session) -> None:
    processed.output_path(7).unlink()
    processed.output_path(2).write_text("<hand_configuration><model_complete>2</model_complete>")
    index = refresh_results_index(processed)
    assert index.frames.tolist() == list(range(7))
    assert index.outcome(2) is None and "output/000002.xml" in index.unreadable[2]
    again = ResultsIndex.load(processed.output_folder)
    assert again is not None and again.unreadable == index.unreadable
    trajectories = session_trajectories(index, np.array(processed.frame_set_indices()))
    assert not trajectories.processed[2] and not trajectories.processed[7] and trajectories.processed[1]
    assert 2 in trajectories.unreadable


def test_a_partial_run_keeps_the_other_rows(processed: Session, monkeypatch) -> None:
    before = refresh_results_index(processed)
    process_session(processed, ProcessingOptions(workers=1, frames=FrameRange(8, 9)))
    reads = _reads(monkeypatch)
    index = refresh_results_index(processed)
    assert reads == []
    assert index.frames.tolist() == list(range(10))
    np.testing.assert_array_equal(index.angles[:8], before.angles)


def test_stopping_early_leaves_rows_pending(processed: Session) -> None:
    (processed.output_folder / INDEX_FILE).unlink()
    seen: list[tuple[int, int]] = []
    partial = refresh_results_index(processed, stop_requested=lambda: True)
    assert partial.pending.all() and not (processed.output_folder / INDEX_FILE).exists()
    full = refresh_results_index(processed, progress=lambda done, total, _index: seen.append((done, total)))
    assert not full.pending.any() and seen[-1] == (8, 8)
