"""A batch on this machine with one pool of plain worker processes for every session.

The pool starts once; its workers set each session's stages up on first use
(:mod:`~handle_app.core.batch.chunk_worker`). Chunks are submitted in session order
with a bounded look-ahead that runs across session boundaries, so the workers start on
the next session while this process runs the hand stage and writes the last one's
results: no pool start and no idle gap per session.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable, Generator, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from itertools import islice

from handle_app.core.batch.chunk_worker import ChunkTask, init_batch_worker, run_chunk
from handle_app.core.errors import HandleError
from handle_app.core.pipeline.image_stage import FrameStageResult, ImageTask
from handle_app.core.pipeline.runner import ProcessingOptions, chunked, image_tasks
from handle_app.core.processes import process_pool
from handle_app.core.session import Session


def local_workers(requested: int | None) -> int:
    """Worker processes for ``requested`` (None: one per core)."""
    return max(1, requested if requested is not None else (os.cpu_count() or 1))


class ChunkFeed:
    """Every session's chunks, in session order, through one pool with a bounded window.

    ``sessions`` yields (position in the batch, opener) for each session to process, in
    the order :meth:`results` will be asked for them; the opener returns the session
    (opened anew or kept from the plan) and may raise a HandleError, which is kept
    and raised when that session's turn comes.
    """

    def __init__(
        self,
        pool: ProcessPoolExecutor,
        sessions: Iterator[tuple[int, Callable[[], Session]]],
        options: ProcessingOptions,
        window: int,
    ) -> None:
        self._pool = pool
        self._chunks = self._all_chunks(sessions, options)
        self._window = window
        self._pending: deque[tuple[int, Future[list[FrameStageResult]]]] = deque()
        self.opened: dict[int, Session | HandleError] = {}

    def _all_chunks(
        self, sessions: Iterator[tuple[int, Callable[[], Session]]], options: ProcessingOptions
    ) -> Iterator[tuple[int, ChunkTask]]:
        for position, opener in sessions:
            try:
                session = opener()
            except HandleError as error:
                self.opened[position] = error
                continue
            self.opened[position] = session
            frame_sets = [fs for fs in session.frame_sets() if fs.index in options.frames]
            for tasks in chunked(image_tasks(session, frame_sets)):
                yield position, ChunkTask(str(session.path), options.imaging, options.stereo, tasks)

    def _fill(self) -> None:
        for position, chunk in islice(self._chunks, max(0, self._window - len(self._pending))):
            self._pending.append((position, self._pool.submit(run_chunk, chunk)))

    def session(self, position: int) -> Session:
        """The session at ``position``, as the feed opened it (it must have reached it)."""
        self.discard_before(position)
        while position not in self.opened:
            before = len(self._pending)
            self._fill()
            if len(self._pending) == before:
                raise KeyError(position)
        opened = self.opened[position]
        if isinstance(opened, HandleError):
            raise opened
        return opened

    def results(self, position: int) -> Iterator[FrameStageResult]:
        """The results of the session at ``position``, in frame order."""
        self.discard_before(position)
        while True:
            self._fill()
            if not self._pending or self._pending[0][0] != position:
                return
            _, future = self._pending.popleft()
            self._fill()
            yield from future.result()

    def discard_before(self, position: int) -> None:
        """Drop the chunks of sessions before ``position`` (a run that stopped early)."""
        while self._pending and self._pending[0][0] < position:
            self._pending.popleft()[1].cancel()
        for done in [p for p in self.opened if p < position]:
            del self.opened[done]

    def close(self) -> None:
        """Cancel whatever is still queued."""
        while self._pending:
            self._pending.popleft()[1].cancel()


def start_pool(workers: int) -> ProcessPoolExecutor:
    """The batch's pool (forkserver, as every core pool)."""
    return process_pool(workers, initializer=init_batch_worker)


def feed_source(
    feed: ChunkFeed, position: int
) -> Callable[[Iterator[ImageTask], Session, ProcessingOptions], Generator[FrameStageResult, None, None]]:
    """A :data:`~handle_app.core.pipeline.runner.FrameResultsSource` reading the feed."""

    def source(
        tasks: Iterator[ImageTask], _session: Session, _options: ProcessingOptions
    ) -> Generator[FrameStageResult, None, None]:
        expected = (task.index for task in tasks)
        for result in feed.results(position):
            if result.index != next(expected, None):
                raise RuntimeError(f"batch: frame set {result.index} arrived out of order")
            yield result

    return source
