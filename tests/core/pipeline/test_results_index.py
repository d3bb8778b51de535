"""The results index: written by processing, validated against the output files, rebuilt when stale."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from handle_app.core.hand.anatomy import Finger
from handle_app.core.hand.kinematics import hand_kinematics
from handle_app.core.pipeline import results_index
from handle_app.core.pipeline.results_index import (
    BONE_KEYS,
    EXPORT_COLUMNS,
    INDEX_FILE,
    MARKER_KEYS,
    VIEW_COLUMNS,
    ResultsIndex,
    bone_axes_of,
    refresh_results_index,
    session_trajectories,
)
from handle_app.core.pipeline.runner import FrameOutcome, FrameRange, ProcessingOptions, process_session
from handle_app.core.session import HandConfiguration, Session
from handle_app.core.session.output_reader import read_output_quickly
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


def _columns_equal(a: ResultsIndex, b: ResultsIndex, names: tuple[str, ...]) -> None:
    for name in names:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def test_an_index_round_trips_with_every_column(processed: Session, tmp_path: Path) -> None:
    index = ResultsIndex.load(processed.output_folder)
    assert index is not None and index.has_export_columns
    index.unreadable[3] = "output/000003.xml: a message"
    index.save(tmp_path)
    again = ResultsIndex.load(tmp_path)
    assert again is not None and again.unreadable == index.unreadable
    _columns_equal(again, index, VIEW_COLUMNS + EXPORT_COLUMNS)
    view = ResultsIndex.load(tmp_path, exports=False)
    assert view is not None and not view.has_export_columns
    _columns_equal(view, index, VIEW_COLUMNS)
    assert all(getattr(view, name) is None for name in EXPORT_COLUMNS)
    with pytest.raises(ValueError, match="export columns"):
        view.save(tmp_path)
    with pytest.raises(ValueError, match="markers"):
        ResultsIndex.empty(1).copy_rows(np.array([0]), view, np.array([0]))


def test_an_index_of_the_former_version_is_not_used(processed: Session) -> None:
    folder = processed.output_folder
    with np.load(folder / INDEX_FILE) as data:
        old = {name: data[name] for name in data.files if name not in ("marker_keys", "bone_keys")}
    old["version"] = np.array(1)
    np.savez(folder / INDEX_FILE, **old)
    assert ResultsIndex.load(folder) is None and ResultsIndex.load(folder, exports=False) is None
    assert len(refresh_results_index(processed)) == 8  # rebuilt from the files
    assert ResultsIndex.load(folder) is not None


def test_export_columns_hold_what_the_files_give(processed: Session) -> None:
    index = ResultsIndex.load(processed.output_folder)
    assert index is not None and index.markers is not None and index.base_frames is not None
    assert index.bone_axes is not None and index.kinematics_failed is not None
    for row, frame in enumerate(index.frames.tolist()):
        config = read_output_quickly(processed.output_path(frame))  # the file, as every reader reads it
        markers = np.full((len(MARKER_KEYS), 3), np.nan)
        for marker in config.markers:
            markers[MARKER_KEYS.index(f"{marker.finger}.{marker.name}")] = marker.position
        np.testing.assert_array_equal(index.markers[row], markers)
        if config.base_frame is None:
            assert np.isnan(index.base_frames[row]).all() and np.isnan(index.bone_axes[row]).all()
            continue
        np.testing.assert_array_equal(index.base_frames[row], config.base_frame.base2ref)
        kinematics = hand_kinematics(config.base_frame, config.wrist_chain, config.chains)
        axes = bone_axes_of(kinematics)
        np.testing.assert_array_equal(index.bone_axes[row], axes)
        assert not index.kinematics_failed[row]
        # the axis of a reached bone is the Z of the frame before: a unit vector
        reached = np.isfinite(axes).all(axis=1)
        np.testing.assert_allclose(np.linalg.norm(axes[reached], axis=1), 1.0, atol=1e-5)
        assert reached[BONE_KEYS.index("index.pip")] == (len(config.chains.get(Finger.INDEX, [])) >= 3)


def test_a_current_index_is_returned_as_loaded(processed: Session, monkeypatch) -> None:
    reads = _reads(monkeypatch)
    loading: list[bool] = []
    real = ResultsIndex.load.__func__  # type: ignore[attr-defined]

    def load(cls: type[ResultsIndex], folder: Path, *, exports: bool = True) -> ResultsIndex | None:
        loading.append(exports)
        return real(cls, folder, exports=exports)

    monkeypatch.setattr(ResultsIndex, "load", classmethod(load))
    index = refresh_results_index(processed)
    assert reads == [] and loading == [False] and not index.has_export_columns
    path = processed.output_path(4)
    path.write_bytes(processed.output_path(6).read_bytes().replace(b'frame="6"', b'frame="4"', 1))
    stat = path.stat()
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10_000_000))
    stale = refresh_results_index(processed)
    assert reads == [path] and loading == [False, False, True] and stale.has_export_columns
    assert stale.markers is not None
    np.testing.assert_array_equal(stale.markers[4], stale.markers[6])
