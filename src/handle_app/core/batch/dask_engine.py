"""A batch on a Dask cluster (dask.distributed): a local one, or a scheduler's address.

Each session becomes chunk tasks (the image and stereo stages of a few frame sets,
spread over every worker) and one hand task, which runs the session's hand stage and
writes its results in frame order, on a worker, as the chunks finish
(:func:`run_session_on_worker`). The hand task finds its chunks' futures in a dataset
the batch publishes on the scheduler under the session's task name and reads them
through a worker client, so a long session's hand stage streams while the cluster
works ahead and no result crosses to the batch's own process. Workers read sessions by the path
the batch names: on a cluster, a file system every worker mounts at the same path.
"""

from __future__ import annotations

import uuid
from collections.abc import Callable, Generator, Iterator
from dataclasses import dataclass
from typing import Any

from distributed import Client, Future, worker_client
from distributed.diagnostics.plugin import WorkerPlugin

from handle_app.core.batch.chunk_worker import ChunkTask, check_session_visible, init_batch_worker, run_chunk
from handle_app.core.errors import BatchError
from handle_app.core.pipeline.image_stage import FrameStageResult, ImageTask
from handle_app.core.pipeline.runner import (
    ProcessingOptions,
    ProcessingSummary,
    chunked,
    image_tasks,
    process_session,
)
from handle_app.core.session import Session

ChunksDone = Callable[[int], None]


def run_session_on_worker(session_path: str, options: ProcessingOptions, dataset: str) -> ProcessingSummary:
    """The hand task: the session's hand stage and output, fed by its chunk tasks' results.

    Runs on a worker; leaves the worker's thread pool while it waits for chunks
    (``worker_client``), so the worker keeps running chunk tasks meanwhile.
    """
    check_session_visible(session_path)
    session = Session.open(session_path)
    with worker_client(separate_thread=True) as client:
        futures: list[Future] = client.get_dataset(dataset)

        def source(
            tasks: Iterator[ImageTask], _session: Session, _options: ProcessingOptions
        ) -> Generator[FrameStageResult, None, None]:
            expected = (task.index for task in tasks)
            for future in futures:
                for result in future.result():
                    if result.index != next(expected, None):
                        raise BatchError(
                            f"{session_path}: frame set {result.index} is not the one the batch "
                            "planned; did the session change during the batch? Run it again"
                        )
                    yield result

        return process_session(session, options, frame_results=source)


@dataclass
class SubmittedSession:
    """A session's tasks on the cluster: its chunks (kept alive until it ends), the name
    of the dataset that lists them for the hand task, and the hand task."""

    position: int
    chunks: list[Future]
    dataset: str
    hand: Future

    def release(self, client: Client) -> None:
        """Cancel what is left of its tasks and forget its dataset (frees the workers' memory)."""
        client.cancel([self.hand, *self.chunks])
        client.unpublish_dataset(self.dataset)


def submit_session(
    client: Client,
    position: int,
    session: Session,
    options: ProcessingOptions,
    on_done: ChunksDone | None = None,
) -> SubmittedSession:
    """Submit the chunk tasks and the hand task of ``session`` (earlier sessions first)."""
    token = uuid.uuid4().hex[:12]
    path = str(session.path)
    frame_sets = [fs for fs in session.frame_sets() if fs.index in options.frames]
    chunks = []
    for number, tasks in enumerate(chunked(image_tasks(session, frame_sets))):
        future = client.submit(
            run_chunk,
            ChunkTask(path, options.imaging, options.stereo, tasks),
            key=f"handle-chunk-{position}-{number}-{token}",
            priority=-position,
            pure=False,
        )
        if on_done is not None:
            future.add_done_callback(_count_when_finished(on_done, len(tasks)))
        chunks.append(future)
    dataset = f"handle-session-{position}-{token}"
    client.publish_dataset(chunks, name=dataset)
    hand = client.submit(
        run_session_on_worker,
        path,
        options,
        dataset,
        key=dataset,
        priority=-position + 1,  # ahead of later sessions' chunks, so results stream out
        pure=False,
    )
    return SubmittedSession(position, chunks, dataset, hand)


class BatchWorkerSetup(WorkerPlugin):
    """Sets every worker up as a single run's pool workers are (:func:`init_batch_worker`)."""

    name = "handle-app-batch-setup"

    def setup(self, worker: Any) -> None:
        init_batch_worker()


def _count_when_finished(on_done: ChunksDone, count: int) -> Callable[[Future], None]:
    def done(future: Future) -> None:
        if future.status == "finished":
            on_done(count)

    return done


def prepare_workers(client: Client) -> None:
    """Set up every worker of ``client``'s cluster, now and as workers join."""
    client.register_plugin(BatchWorkerSetup())


def cluster_threads(client: Client) -> int:
    """Task threads over all the cluster's workers (at least 1)."""
    info = client.scheduler_info()
    return max(1, sum(int(w.get("nthreads", 1)) for w in info.get("workers", {}).values()))
