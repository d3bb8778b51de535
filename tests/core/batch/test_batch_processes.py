"""A batch on one local pool: the same bytes as ``process``, resumable, failures contained."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from handle_app.core.batch.batch import BatchOptions, run_batch
from handle_app.core.batch.report import SessionStatus
from handle_app.core.errors import BatchError
from handle_app.core.pipeline.runner import FrameRange, ProcessingOptions, process_session
from handle_app.core.session import Session
from helpers.batch_sessions import same_outputs, sample_copy

FRAMES = 8


@pytest.fixture(scope="module")
def references(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Each sample cut to FRAMES frame sets and processed by ``process_session``."""
    folder = tmp_path_factory.mktemp("references")
    out = {}
    for sample in ("tip-to-tip", "finger-flex"):
        path = sample_copy(folder, sample, sample=sample, frames=FRAMES)
        process_session(Session.open(path), ProcessingOptions(workers=1))
        out[sample] = path
    return out


def _lab(folder: Path, frames: int = FRAMES) -> dict[str, Path]:
    return {
        "a": sample_copy(folder / "lab" / "subject-1", "a", frames=frames),
        "b": sample_copy(folder / "lab" / "subject-1", "b", sample="finger-flex", frames=frames),
        "c": sample_copy(folder / "lab" / "subject-2", "c", frames=frames),
    }


def _options(**kwargs: object) -> BatchOptions:
    processing = ProcessingOptions(workers=2, overwrite=bool(kwargs.pop("overwrite", False)))
    return BatchOptions(processing=processing, **kwargs)  # type: ignore[arg-type]


def test_every_session_gets_the_bytes_process_writes(tmp_path: Path, references: dict[str, Path]) -> None:
    lab = _lab(tmp_path)

    report = run_batch([tmp_path / "lab"], _options())

    assert [row.status for row in report.rows] == [SessionStatus.COMPLETE] * 3
    assert [row.frame_sets for row in report.rows] == [FRAMES] * 3
    assert report.processed_frame_sets == 3 * FRAMES
    assert same_outputs(lab["a"], references["tip-to-tip"])
    assert same_outputs(lab["b"], references["finger-flex"])
    assert same_outputs(lab["c"], references["tip-to-tip"])
    assert not report.finished_with_problems
    assert not [p for p in (tmp_path / "lab").rglob(".output-partial-*")]


def test_a_stopped_batch_resumes_without_redoing_finished_sessions(tmp_path: Path) -> None:
    lab = _lab(tmp_path)
    finished: list[int] = []

    def stop_after_first() -> bool:
        return bool(finished)

    report = run_batch(
        [tmp_path / "lab"],
        _options(),
        progress=lambda p: finished.append(p.sessions_done) if p.sessions_done else None,
        stop_requested=stop_after_first,
    )
    statuses = [row.status for row in report.rows]
    assert statuses[0] is SessionStatus.COMPLETE
    assert SessionStatus.NOT_RUN in statuses[1:]
    assert report.finished_with_problems
    first_output = {p.name: p.stat().st_mtime_ns for p in (lab["a"] / "output").iterdir()}

    again = run_batch([tmp_path / "lab"], _options())

    assert again.rows[0].status is SessionStatus.UP_TO_DATE
    assert {p.name: p.stat().st_mtime_ns for p in (lab["a"] / "output").iterdir()} == first_output
    assert all(
        row.status is SessionStatus.COMPLETE
        for row in again.rows[1:]
        if row.status is not SessionStatus.UP_TO_DATE
    )
    assert all((path / "output").is_dir() for path in lab.values())


def test_stale_results_are_left_without_overwrite_and_redone_with_it(tmp_path: Path) -> None:
    lab = _lab(tmp_path)
    run_batch([tmp_path / "lab"], _options())
    thresholds = lab["b"] / "color_thresholds.xml"
    later = (lab["b"] / "output").stat().st_mtime + 5
    os.utime(thresholds, (later, later))  # the thresholds changed after processing

    left = run_batch([tmp_path / "lab"], _options())
    assert [row.status for row in left.rows] == [
        SessionStatus.UP_TO_DATE,
        SessionStatus.LEFT,
        SessionStatus.UP_TO_DATE,
    ]
    assert "--overwrite" in left.rows[1].message

    redone = run_batch([tmp_path / "lab"], _options(overwrite=True))
    assert [row.status for row in redone.rows] == [
        SessionStatus.UP_TO_DATE,
        SessionStatus.COMPLETE,
        SessionStatus.UP_TO_DATE,
    ]
    everything = run_batch([tmp_path / "lab"], _options(redo=True))
    assert [row.status for row in everything.rows] == [SessionStatus.COMPLETE] * 3


def test_a_failing_session_does_not_stop_the_batch(tmp_path: Path, references: dict[str, Path]) -> None:
    lab = _lab(tmp_path)
    (lab["a"] / "p1_stereo.xml").write_text("<opencv_storage><broken")
    for image in (lab["b"] / "cam_2").glob("*.jpg"):
        image.write_bytes(b"not a jpeg")

    report = run_batch([tmp_path / "lab"], _options())

    a, b, c = report.rows
    assert a.status is SessionStatus.FAILED and "p1_stereo.xml" in a.message
    assert not (lab["a"] / "output").exists()
    assert b.status is SessionStatus.DEGRADED and b.problems >= FRAMES
    assert c.status is SessionStatus.COMPLETE
    assert same_outputs(lab["c"], references["tip-to-tip"])
    assert report.finished_with_problems


def test_a_session_deleted_during_the_batch_is_reported_and_the_rest_done(tmp_path: Path) -> None:
    lab = _lab(tmp_path)
    moved = tmp_path / "moved-away"
    done: list[int] = []

    def on_progress(progress: object) -> None:
        if not done and getattr(progress, "sessions_done", 0) >= 1:
            done.append(1)
            shutil.move(lab["b"], moved)

    report = run_batch([tmp_path / "lab"], _options(), progress=on_progress)

    assert report.rows[0].status is SessionStatus.COMPLETE
    assert report.rows[1].status is SessionStatus.FAILED
    assert str(lab["b"]) in report.rows[1].message or "cam_" in report.rows[1].message
    assert report.rows[2].status is SessionStatus.COMPLETE


def test_no_sessions_and_frame_ranges_are_refused(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    with pytest.raises(BatchError, match="no sessions"):
        run_batch([tmp_path / "empty"])
    sample_copy(tmp_path, "a", frames=2)
    partial = BatchOptions(processing=ProcessingOptions(frames=FrameRange(0, 1)))
    with pytest.raises(BatchError, match="--frames"):
        run_batch([tmp_path / "a"], partial)


def test_a_worker_that_dies_fails_its_session_and_a_new_pool_takes_the_rest(tmp_path: Path) -> None:
    psutil = pytest.importorskip("psutil")
    frames = 40  # ten chunks a session: the second's last ones are not sent when the worker dies
    lab = _lab(tmp_path, frames)
    killed: list[int] = []

    def kill_a_worker(progress: object) -> None:
        if killed or getattr(progress, "frame_sets_done", 0) < frames + 2:
            return  # early in the second session
        servers = [p for p in psutil.Process().children() if "forkserver" in " ".join(p.cmdline())]
        workers = [w for server in servers for w in server.children()]  # forked by the server
        if workers:
            workers[0].kill()
            killed.append(workers[0].pid)

    report = run_batch([tmp_path / "lab"], _options(), progress=kill_a_worker)

    assert killed
    a, b, c = report.rows
    assert a.status is SessionStatus.COMPLETE
    assert b.status is SessionStatus.FAILED and "worker process died" in b.message
    assert not (lab["b"] / "output").exists()
    assert c.status is SessionStatus.COMPLETE
