"""Process many sessions with the one pipeline: :func:`run_batch`.

Every session is processed by :func:`~handle_app.core.pipeline.runner.process_session`,
with the same settings and so the same bytes as ``handle-app process``; what a batch
changes is where the image and stereo stages run. On one machine a single pool of
plain processes serves every session (:mod:`~handle_app.core.batch.local_engine`:
measured faster here than a local Dask cluster, see the README); with a scheduler's
address, or ``engine=dask``, the work goes to a Dask cluster
(:mod:`~handle_app.core.batch.dask_engine`). Either way the work is split below the
session (chunks of frame sets), and each session's hand stage runs in frame order.

A batch resumes: sessions whose results are complete and newer than their inputs are
skipped, a session is replaced only by a complete run of it (the single-session
guarantees hold per session), and a session that fails is reported and does not stop
the others.
"""

from __future__ import annotations

import contextlib
import importlib.util
import logging
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field, replace
from enum import StrEnum
from pathlib import Path

from handle_app.core.batch.discovery import find_sessions
from handle_app.core.batch.local_engine import ChunkFeed, feed_source, local_workers, start_pool
from handle_app.core.batch.plan import PlannedSession, PlanStep, plan_session
from handle_app.core.batch.report import BatchReport, SessionRow
from handle_app.core.errors import BatchError, HandleError
from handle_app.core.pipeline.runner import LOOKAHEAD_PER_WORKER, ProcessingOptions, process_session
from handle_app.core.progress import seconds_left
from handle_app.core.session import Session

KEPT_FRAME_SETS = 200_000
"""Sessions opened while planning are kept open (not read twice) up to this many frame
sets in all, about 250 MB; beyond, each is opened again when its turn comes."""
SESSIONS_IN_FLIGHT_PER_THREAD = 2
"""A Dask batch keeps this many sessions per worker thread submitted at once."""


class BatchEngine(StrEnum):
    """Where a batch's image and stereo stages run."""

    PROCESSES = "processes"  # one pool of plain processes on this machine
    DASK = "dask"  # a Dask cluster: a local one, or the scheduler named


@dataclass(frozen=True)
class BatchOptions:
    """How to run a batch.

    Attributes:
        processing: the settings every session is processed with (``workers`` is the
            number of local worker processes; ``frames`` must be all of them).
        engine: where the work runs (a scheduler address implies Dask).
        scheduler: a Dask scheduler's address (``tcp://host:8786``); None for this machine.
        redo: process sessions whose results are current, too.
    """

    processing: ProcessingOptions = field(default_factory=ProcessingOptions)
    engine: BatchEngine = BatchEngine.PROCESSES
    scheduler: str | None = None
    redo: bool = False

    @property
    def uses_dask(self) -> bool:
        """The batch runs on a Dask cluster."""
        return self.engine is BatchEngine.DASK or self.scheduler is not None


@dataclass
class BatchProgress:
    """How far a batch is: sessions, frame sets, and the estimated time left.

    Attributes:
        sessions_total, sessions_done: sessions to process, and those finished.
        frame_sets_total, frame_sets_done: their frame sets, and those done.
        started: ``time.perf_counter()`` when processing began.
    """

    sessions_total: int = 0
    sessions_done: int = 0
    frame_sets_total: int = 0
    frame_sets_done: int = 0
    started: float = field(default_factory=time.perf_counter)

    @property
    def rate(self) -> float:
        """Frame sets per second so far."""
        return self.frame_sets_done / max(time.perf_counter() - self.started, 1e-9)

    @property
    def eta_seconds(self) -> float | None:
        """Seconds left at the rate so far (None before the first frame set)."""
        elapsed = max(time.perf_counter() - self.started, 1e-9)
        return seconds_left(self.frame_sets_done, self.frame_sets_total, elapsed)


ProgressCallback = Callable[[BatchProgress], None]
StopRequested = Callable[[], bool]
Announce = Callable[[str], None]


def _never() -> bool:
    return False


@dataclass
class _Batch:
    """One batch's state while it runs."""

    planned: list[PlannedSession]
    options: BatchOptions
    kept: dict[int, Session]
    progress: BatchProgress
    report_progress: ProgressCallback | None
    stop_requested: StopRequested
    rows: dict[int, SessionRow] = field(default_factory=dict)
    lock: threading.Lock = field(default_factory=threading.Lock)

    @property
    def todo(self) -> list[int]:
        return [i for i, p in enumerate(self.planned) if p.step is PlanStep.PROCESS]

    def opener(self, position: int) -> Callable[[], Session]:
        def open_session() -> Session:
            kept = self.kept.pop(position, None)
            return kept if kept is not None else Session.open(self.planned[position].path)

        return open_session

    def tell(self) -> None:
        if self.report_progress is not None:
            self.report_progress(self.progress)

    def frames_done(self, count: int) -> None:
        with self.lock:
            self.progress.frame_sets_done += count

    def finished(self, position: int, row: SessionRow) -> None:
        self.rows[position] = row
        with self.lock:
            self.progress.sessions_done += 1
        self.tell()


def plan_batch(
    paths: Iterable[str | Path], options: BatchOptions
) -> tuple[list[PlannedSession], dict[int, Session]]:
    """The sessions of ``paths`` and what the batch does with each; the sessions opened
    for that, kept up to :data:`KEPT_FRAME_SETS` frame sets.

    Raises:
        BatchError: a path is missing or no session was found.
    """
    found = find_sessions(paths)
    if not found:
        named = ", ".join(str(p) for p in paths)
        raise BatchError(f"no sessions (folders with a root.xml) in {named}")
    if options.processing.frames.first is not None or options.processing.frames.last is not None:
        raise BatchError("a batch processes every frame set of each session; leave out --frames")
    planned: list[PlannedSession] = []
    kept: dict[int, Session] = {}
    kept_frames = 0
    for position, path in enumerate(found):
        plan, session = plan_session(path, overwrite=options.processing.overwrite, redo=options.redo)
        planned.append(plan)
        if (
            session is not None
            and plan.step is PlanStep.PROCESS
            and kept_frames + plan.frame_sets <= KEPT_FRAME_SETS
        ):
            kept[position] = session
            kept_frames += plan.frame_sets
    return planned, kept


def run_batch(
    paths: Iterable[str | Path],
    options: BatchOptions | None = None,
    *,
    progress: ProgressCallback | None = None,
    stop_requested: StopRequested | None = None,
    announce: Announce | None = None,
) -> BatchReport:
    """Process every session of ``paths`` (module doc); return the report.

    Raises:
        BatchError: no sessions, bad options, or the Dask scheduler cannot be reached.
    """
    options = options or BatchOptions()
    if options.redo and not options.processing.overwrite:  # a session planned for redoing is replaced
        options = replace(options, processing=replace(options.processing, overwrite=True))
    planned, kept = plan_batch(paths, options)
    todo = [i for i, p in enumerate(planned) if p.step is PlanStep.PROCESS]
    batch = _Batch(
        planned=planned,
        options=options,
        kept=kept,
        progress=BatchProgress(
            sessions_total=len(todo), frame_sets_total=sum(planned[i].frame_sets for i in todo)
        ),
        report_progress=progress,
        stop_requested=stop_requested or _never,
    )
    for position, plan in enumerate(planned):
        if plan.step is not PlanStep.PROCESS:
            batch.rows[position] = SessionRow.skipped(plan)
    started = time.perf_counter()
    engine = "no session to process"
    if todo:
        engine = _run_on_dask(batch, announce) if options.uses_dask else _run_on_processes(batch)
    for position in todo:
        batch.rows.setdefault(
            position,
            SessionRow.not_run(
                planned[position], "the batch was stopped before its turn; run the batch again to do it"
            ),
        )
    return BatchReport(
        rows=[batch.rows[i] for i in range(len(planned))],
        seconds=time.perf_counter() - started,
        engine=engine,
    )


def _run_on_processes(batch: _Batch) -> str:
    """Every session through one local pool, hand stages here in session order.

    A worker process that dies (killed, out of memory) breaks the pool: the session
    it served fails with that named, and a new pool takes the sessions after it.
    """
    workers = local_workers(batch.options.processing.workers)
    remaining = list(batch.todo)
    while remaining and not batch.stop_requested():
        remaining = _run_pool(batch, workers, remaining)
    return f"{workers} local worker process{'es' if workers != 1 else ''}"


def _run_pool(batch: _Batch, workers: int, todo: list[int]) -> list[int]:
    """Run ``todo`` through one pool; return the sessions left when the pool broke."""
    processing = batch.options.processing
    with start_pool(workers) as pool:
        feed = ChunkFeed(
            pool, ((i, batch.opener(i)) for i in todo), processing, window=LOOKAHEAD_PER_WORKER * workers
        )
        try:
            for number, position in enumerate(todo):
                if batch.stop_requested():
                    return []
                plan = batch.planned[position]
                done_before = batch.progress.frame_sets_done

                def count(done: int, _total: int, before: int = done_before) -> None:
                    batch.progress.frame_sets_done = before + done
                    batch.tell()

                try:
                    summary = process_session(
                        feed.session(position),
                        processing,
                        progress=count,
                        stop_requested=batch.stop_requested,
                        frame_results=feed_source(feed, position),
                    )
                    row = SessionRow.of_run(plan, summary)
                    if summary.cancelled:
                        row = SessionRow.not_run(
                            plan, "stopped during its run; its old results (if any) are kept"
                        )
                except BrokenProcessPool:
                    broken = BatchError(
                        "a worker process died (killed or out of memory); its results are not kept"
                    )
                    batch.progress.frame_sets_done = done_before + plan.frame_sets
                    batch.finished(position, SessionRow.of_error(plan, broken))
                    return todo[number + 1 :]
                except HandleError as error:
                    row = SessionRow.of_error(plan, error)
                except Exception as error:
                    internal = BatchError(f"internal error: {type(error).__name__}: {error}")
                    row = SessionRow.of_error(plan, internal)
                batch.progress.frame_sets_done = done_before + plan.frame_sets
                batch.finished(position, row)
        finally:
            feed.close()
    return []


def _run_on_dask(batch: _Batch, announce: Announce | None) -> str:
    """Every session on a Dask cluster (:mod:`~handle_app.core.batch.dask_engine`)."""
    try:
        from distributed import Client, LocalCluster, wait  # noqa: PLC0415  (heavy; Dask batches only)

        from handle_app.core.batch import dask_engine  # noqa: PLC0415
    except ImportError as error:  # pragma: no cover - distributed is a dependency
        raise BatchError(f"Dask is not installed ({error}); pip install 'distributed'") from error

    options = batch.options
    cluster = None
    try:
        if options.scheduler is not None:
            try:
                client = Client(options.scheduler, timeout="10s")
            except (OSError, TimeoutError) as error:
                raise BatchError(
                    f"cannot reach the Dask scheduler at {options.scheduler}: {error}; "
                    "check the address and that the scheduler runs"
                ) from error
            where = f"Dask scheduler {options.scheduler}"
        else:
            workers = local_workers(options.processing.workers)
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0" if _dashboard_available() else None,
                silence_logs=logging.ERROR,
            )
            client = Client(cluster)
            where = f"local Dask cluster of {workers} worker process{'es' if workers != 1 else ''}"
        with client:
            if announce is not None:
                announce(
                    f"batch: {where}"
                    + (f"; dashboard {client.dashboard_link}" if _has_dashboard(client) else "")
                )
            dask_engine.prepare_workers(client)
            in_flight_limit = SESSIONS_IN_FLIGHT_PER_THREAD * dask_engine.cluster_threads(client)
            queue = deque(batch.todo)
            in_flight: dict[object, dask_engine.SubmittedSession] = {}
            while queue or in_flight:
                stopping = batch.stop_requested()
                while queue and not stopping and len(in_flight) < in_flight_limit:
                    position = queue.popleft()
                    try:
                        session = batch.opener(position)()
                        submitted = dask_engine.submit_session(
                            client, position, session, options.processing, on_done=batch.frames_done
                        )
                    except HandleError as error:
                        batch.finished(position, SessionRow.of_error(batch.planned[position], error))
                        continue
                    in_flight[submitted.hand.key] = submitted
                if stopping:
                    for submitted in in_flight.values():
                        submitted.release(client)
                    break
                if not in_flight:
                    continue
                with contextlib.suppress(TimeoutError):
                    wait([s.hand for s in in_flight.values()], timeout=0.25, return_when="FIRST_COMPLETED")
                batch.tell()
                for key in [k for k, s in in_flight.items() if s.hand.done()]:
                    submitted = in_flight.pop(key)
                    plan = batch.planned[submitted.position]
                    try:
                        row = SessionRow.of_run(plan, submitted.hand.result())
                    except HandleError as error:
                        row = SessionRow.of_error(plan, error)
                    except Exception as error:
                        row = SessionRow.of_error(plan, BatchError(f"{type(error).__name__}: {error}"))
                    submitted.release(client)
                    batch.finished(submitted.position, row)
    finally:
        if cluster is not None:
            cluster.close()
    return where


def _dashboard_available() -> bool:
    return importlib.util.find_spec("bokeh") is not None  # the dashboard's one extra dependency


def _has_dashboard(client: object) -> bool:
    try:
        return bool(getattr(client, "dashboard_link", ""))
    except Exception:
        return False
