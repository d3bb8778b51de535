"""A batch on a real ``distributed.LocalCluster`` with two workers."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from handle_app.core.batch.batch import BatchEngine, BatchOptions, run_batch
from handle_app.core.batch.chunk_worker import ChunkTask, run_chunk
from handle_app.core.batch.report import SessionStatus
from handle_app.core.errors import BatchError
from handle_app.core.imaging.segmentation import ImagingParameters
from handle_app.core.pipeline.runner import ProcessingOptions, process_session
from handle_app.core.session import Session
from handle_app.core.stereo.parameters import StereoParameters
from helpers.batch_sessions import same_outputs, sample_copy

pytest.importorskip("distributed")

FRAMES = 8


def _dask(**kwargs: object) -> BatchOptions:
    return BatchOptions(processing=ProcessingOptions(workers=2), engine=BatchEngine.DASK, **kwargs)  # type: ignore[arg-type]


@pytest.mark.slow
def test_a_local_cluster_writes_the_bytes_process_writes(tmp_path: Path) -> None:
    references = {}
    for sample in ("tip-to-tip", "finger-flex"):
        path = sample_copy(tmp_path / "references", sample, sample=sample, frames=FRAMES)
        process_session(Session.open(path), ProcessingOptions(workers=1))
        references[sample] = path
    lab = {
        "a": sample_copy(tmp_path / "lab", "a", frames=FRAMES),
        "b": sample_copy(tmp_path / "lab", "b", sample="finger-flex", frames=FRAMES),
        "c": sample_copy(tmp_path / "lab", "c", frames=FRAMES),
    }
    said: list[str] = []

    def hide_c(text: str) -> None:  # called once the cluster is up, before any session is sent
        said.append(text)
        shutil.move(lab["c"], tmp_path / "hidden")

    report = run_batch([tmp_path / "lab"], _dask(), announce=hide_c)

    assert "local Dask cluster of 2 worker processes" in said[0]
    assert [row.status for row in report.rows[:2]] == [SessionStatus.COMPLETE] * 2
    assert same_outputs(lab["a"], references["tip-to-tip"])
    assert same_outputs(lab["b"], references["finger-flex"])
    c = report.rows[2]
    assert c.status is SessionStatus.FAILED
    assert "cannot see" in c.message and str(lab["c"]) in c.message and "worker" in c.message

    again = run_batch([tmp_path / "lab"], _dask())
    assert [row.status for row in again.rows] == [SessionStatus.UP_TO_DATE] * 2


def test_a_worker_that_cannot_see_a_session_names_it_and_itself(tmp_path: Path) -> None:
    missing = tmp_path / "not-mounted" / "session-7"
    with pytest.raises(BatchError, match=r"worker .* cannot see session .*session-7.*shared file system"):
        run_chunk(ChunkTask(str(missing), ImagingParameters(), StereoParameters(), []))


def test_an_unreachable_scheduler_is_a_clear_error(tmp_path: Path) -> None:
    sample_copy(tmp_path, "a", frames=2)
    with pytest.raises(BatchError, match=r"cannot reach the Dask scheduler at tcp://127\.0\.0\.1:9"):
        run_batch([tmp_path / "a"], _dask(scheduler="tcp://127.0.0.1:9"))
