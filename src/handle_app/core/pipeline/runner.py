"""Process a whole session: every frame set to ``output/NNNNNN.xml``.

The image stage runs in a pool of worker processes, frame sets in parallel (each task
names its three image files; the result is the blobs). The stereo and hand stages run
in this process in frame order, because the hand stage is stateful (bone lengths are
updated from complete reconstructions, thesis 4.3). Results stream through the pool
in order with a bounded look-ahead, so memory stays flat however long the session.

Results are written into a staging folder inside the session and moved into
``output/`` when the run ends, so an interrupted run never leaves a half-replaced
output folder; existing results are replaced only with ``overwrite`` and only by a
run that was not cancelled; files in ``output/`` that handle-app did not write are
never deleted (a whole-session run refuses to replace a folder holding them).
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections import Counter, deque
from collections.abc import Callable, Generator, Iterable, Iterator
from contextlib import closing
from dataclasses import dataclass, field
from itertools import islice
from pathlib import Path
from typing import TYPE_CHECKING

from handle_app.core.errors import HandleError, ProcessingError, SessionError, SessionExistsError
from handle_app.core.hand.handed_reconstruction import HandedReconstructor
from handle_app.core.imaging.segmentation import ImagingParameters
from handle_app.core.pipeline.image_stage import (
    FrameStage,
    FrameStageResult,
    ImageTask,
    init_worker,
    run_chunk_in_worker,
)
from handle_app.core.pipeline.outcome import FrameOutcome, outcome_of
from handle_app.core.pipeline.timing import RunningStats, Stage, TimingSummary
from handle_app.core.processes import process_pool
from handle_app.core.session import FrameSet, Problem, Session
from handle_app.core.session.lock import session_lock
from handle_app.core.session.output import OUTPUT_FOLDER, output_file_name, written_configuration
from handle_app.core.session.output_folder import (
    OLD_PREFIX,
    PARTIAL_PREFIX,
    OutputManifest,
    clean_leftovers,
    foreign_entries,
    is_result_name,
    listing,
    read_manifest,
    write_manifest,
)
from handle_app.core.session.xmlio import fsync_directory, write_bytes_unsynced
from handle_app.core.stereo.parameters import StereoParameters

if TYPE_CHECKING:
    from handle_app.core.pipeline.results_index import ResultsIndexBuilder

ProgressCallback = Callable[[int, int], None]
StopRequested = Callable[[], bool]
FrameResultsSource = Callable[
    [Iterator["ImageTask"], Session, "ProcessingOptions"], Generator[FrameStageResult, None, None]
]
"""Where a run's image- and stereo-stage results come from, in frame order: this module's
worker pool by default, a batch's shared pool or cluster (:mod:`handle_app.core.batch`)."""
LOOKAHEAD_PER_WORKER = 3
"""Chunks in flight per worker."""
TASKS_PER_CHUNK = 4
"""Frame sets per pool task."""
MAX_LISTED_PROBLEMS = 20


@dataclass(frozen=True)
class FrameRange:
    """Frame sets ``first`` to ``last``, both included; None leaves that end open."""

    first: int | None = None
    last: int | None = None

    @classmethod
    def parse(cls, text: str) -> FrameRange:
        """``"10:20"``, ``"10:"``, ``":20"`` or ``"7"`` (a single frame set)."""
        try:
            if ":" not in text:
                return cls(int(text), int(text))
            first, last = text.split(":", 1)
            frame_range = cls(int(first) if first.strip() else None, int(last) if last.strip() else None)
        except ValueError:
            raise ProcessingError(f"--frames '{text}' is not FIRST:LAST (e.g. 0:59)") from None
        start, end = frame_range.first, frame_range.last
        if start is not None and end is not None and start > end:
            raise ProcessingError(f"--frames '{text}': FIRST is after LAST")
        return frame_range

    def __contains__(self, index: int) -> bool:
        return (self.first is None or index >= self.first) and (self.last is None or index <= self.last)


@dataclass(frozen=True)
class ProcessingOptions:
    """How to process a session.

    Attributes:
        workers: image-stage processes; None one per core, 0 or 1 in this process.
        frames: which frame sets (all by default).
        overwrite: replace existing results in ``output/``.
        imaging: the image stage's settings.
        stereo: the stereo stage's settings (``scheme``: all cameras or the thesis's pairs).
    """

    workers: int | None = None
    frames: FrameRange = FrameRange()
    overwrite: bool = False
    imaging: ImagingParameters = field(default_factory=ImagingParameters)
    stereo: StereoParameters = field(default_factory=StereoParameters)


@dataclass
class ProcessingSummary:
    """What a run did, for the CLI's closing table and the GUI."""

    frame_sets: int = 0
    outcomes: Counter[FrameOutcome] = field(default_factory=Counter)
    markers_per_camera: dict[int, RunningStats] = field(default_factory=dict)
    timing: TimingSummary = field(default_factory=TimingSummary)
    problems: list[str] = field(default_factory=list)
    problem_count: int = 0
    seconds: float = 0.0
    cancelled: bool = False
    kept_previous: bool = False
    written: list[int] = field(default_factory=list)
    leftovers: list[str] = field(default_factory=list)  # what the run did with a killed run's folders

    @property
    def finished_with_problems(self) -> bool:
        """Some frame set failed or reported a problem, or the run was cancelled."""
        return self.cancelled or self.problem_count > 0 or self.outcomes[FrameOutcome.FAILED] > 0

    def note(self, frame: int, problem: Problem) -> None:
        """Count ``problem`` of frame set ``frame`` (the first few are kept as text)."""
        self.problem_count += 1
        if len(self.problems) < MAX_LISTED_PROBLEMS:
            self.problems.append(f"frame set {frame}: {problem.message}")

    def report(self) -> str:
        """The closing summary: counts, markers per camera, stage times (thesis 6.1-6.3)."""
        rate = self.frame_sets / self.seconds if self.seconds > 0 else 0.0
        lines = [
            f"frame sets processed: {self.frame_sets} in {self.seconds:.1f} s ({rate:.1f}/s)"
            + (" (cancelled)" if self.cancelled else ""),
            *(
                ["cancelled before the end: the earlier results were kept, the new ones discarded"]
                if self.kept_previous
                else []
            ),
            f"  complete: {self.outcomes[FrameOutcome.COMPLETE]}, "
            f"degraded: {self.outcomes[FrameOutcome.DEGRADED]}, failed: {self.outcomes[FrameOutcome.FAILED]}",
            "markers found per camera (mean +- std per frame set): "
            + ", ".join(
                f"camera {c}: {s.mean:.1f} +- {s.std:.1f}" for c, s in sorted(self.markers_per_camera.items())
            ),
            "",
            self.timing.table(),
        ]
        if self.leftovers:
            lines += ["", "before the run:", *(f"  {told}" for told in self.leftovers)]
        if self.problem_count:
            lines += ["", f"problems ({self.problem_count}):", *(f"  {p}" for p in self.problems)]
            if self.problem_count > len(self.problems):
                lines.append(f"  ... and {self.problem_count - len(self.problems)} more (see output/*.xml)")
        return "\n".join(lines)


def image_tasks(session: Session, frame_sets: Iterable[FrameSet]) -> Iterator[ImageTask]:
    """One :class:`ImageTask` per frame set: the image files of the cameras that have a frame."""
    for frame_set in frame_sets:
        images = {
            camera: (str(session.image_path(camera, record)), session.image_label(camera, record))
            for camera, record in frame_set.frames.items()
            if record is not None
        }
        yield ImageTask(frame_set.index, images, session=str(session.path))


def chunked(tasks: Iterator[ImageTask], size: int = TASKS_PER_CHUNK) -> Iterator[list[ImageTask]]:
    """``tasks`` in lists of ``size`` (the last one shorter), as the pool takes them."""
    while chunk := list(islice(tasks, size)):
        yield chunk


def _frame_results(
    tasks: Iterator[ImageTask], session: Session, options: ProcessingOptions
) -> Generator[FrameStageResult, None, None]:
    """Image- and stereo-stage results in frame order, computed ahead by the worker pool.

    Tasks go to the workers ``TASKS_PER_CHUNK`` frame sets at a time: a pool task
    costs the main process about 0.27 ms, a quarter of that per frame set in a chunk.
    Closing the iterator early (a cancel, an error, Ctrl-C) cancels what is queued
    and waits only for the chunks the workers are running.
    """
    workers = options.workers if options.workers is not None else (os.cpu_count() or 1)
    if workers <= 1:
        stage = FrameStage.create(session.calibration, options.imaging, stereo=options.stereo)
        for task in tasks:
            yield stage.run(task)
        return
    chunks = chunked(tasks)
    pool = process_pool(
        workers, initializer=init_worker, initargs=(session.calibration, options.imaging, options.stereo)
    )
    try:
        pending = deque(
            pool.submit(run_chunk_in_worker, c) for c in islice(chunks, LOOKAHEAD_PER_WORKER * workers)
        )
        while pending:
            results = pending.popleft().result()
            following = next(chunks, None)
            if following is not None:
                pending.append(pool.submit(run_chunk_in_worker, following))
            yield from results
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


@dataclass(frozen=True)
class OutputPlan:
    """Where a run stages its results and what committing them replaces.

    Attributes:
        staging: the new staging folder inside the session.
        replaces: committing replaces results that are in ``output/`` now.
        whole: the run covers every frame set: its results replace ``output/`` as a whole.
    """

    staging: Path
    replaces: bool
    whole: bool


def _prepare_output(session: Session, options: ProcessingOptions, indices: list[int]) -> OutputPlan:
    """Check that the output folder may be written as asked; make a new staging folder.

    Raises:
        SessionError: ``output`` is a link, or a file.
        SessionExistsError: results would be replaced without ``overwrite``, or a
            whole-session run would replace a folder holding files handle-app did not
            write. Nothing is changed.
    """
    output = session.output_folder
    where = f"{session.path.name}/{OUTPUT_FOLDER}"
    if output.is_symlink():
        raise SessionError(
            f"{where} is a symbolic link (to {os.path.realpath(output)}); processing writes only inside "
            "the session: replace the link by a folder (nothing was changed)"
        )
    if output.exists() and not output.is_dir():
        raise SessionError(f"{where} is a file, not a folder; move it out of the way (nothing was changed)")
    whole = options.frames == FrameRange()
    results: list[str] = []
    foreign: list[str] = []
    if output.is_dir():
        results = sorted(n.name for n in output.iterdir() if is_result_name(n.name))
        if whole:
            foreign = foreign_entries(output)
        else:
            wanted = {output_file_name(i) for i in indices}
            results = [n for n in results if n in wanted]
        read_manifest(output)  # a broken manifest stops the run before it starts
    if results and not options.overwrite:
        raise SessionExistsError(
            f"{where}/ already holds {len(results)} results; pass --overwrite to replace them "
            "(nothing was changed)"
        )
    if foreign:
        raise SessionExistsError(
            f"{where}/ holds files handle-app did not write ({listing(foreign)}); processing "
            "the whole session replaces that folder: move them out of it, then run again "
            "(nothing was changed)"
        )
    try:
        staging = Path(tempfile.mkdtemp(prefix=PARTIAL_PREFIX, dir=session.path))
    except OSError as error:
        raise SessionError(
            f"{session.path}: cannot write the results into the session: {error.strerror or error}"
        ) from None
    return OutputPlan(staging=staging, replaces=bool(results), whole=whole)


def _make_durable(staging: Path) -> None:
    """Flush the staged files (written without a per-file fsync) and the folder to disk.

    One ``os.sync`` for all files costs a fraction of one fsync per file; the folder's
    own fsync makes its entries durable before it is moved into place.
    """
    if hasattr(os, "sync"):
        os.sync()
    else:  # pragma: no cover - platforms without sync(2)
        for path in staging.iterdir():
            with path.open("rb") as handle:
                os.fsync(handle.fileno())
    fsync_directory(staging)


def _stage_manifest(session: Session, plan: OutputPlan, frames: list[int]) -> None:
    """Write the manifest the committed output will have into the staging folder."""
    manifest = (None if plan.whole else read_manifest(session.output_folder)) or OutputManifest()
    manifest.record(session.input_digests(), frames, replace_all=plan.whole)
    write_manifest(plan.staging, manifest, durable=False)


def _commit_output(session: Session, plan: OutputPlan) -> None:
    """Make the staged results durable and move them into ``output/``."""
    staging = plan.staging
    _make_durable(staging)
    output = session.output_folder
    if plan.whole or not output.exists():
        if output.exists():
            old = Path(tempfile.mkdtemp(prefix=OLD_PREFIX, dir=session.path))
            output.rename(old / OUTPUT_FOLDER)
            staging.rename(output)
            shutil.rmtree(old)
        else:
            staging.rename(output)
        fsync_directory(session.path)  # the rename itself
        return
    for path in sorted(staging.iterdir()):
        os.replace(path, output / path.name)
    staging.rmdir()
    fsync_directory(output)


def process_session(
    session: Session,
    options: ProcessingOptions | None = None,
    *,
    progress: ProgressCallback | None = None,
    stop_requested: StopRequested | None = None,
    frame_results: FrameResultsSource | None = None,
) -> ProcessingSummary:
    """Process every frame set of ``session`` (or ``options.frames``) into ``output/``.

    A frame set whose images cannot be read is written with the problem named and
    counted as failed; every other frame set is still processed. The session is locked
    for the run (one writer at a time); what a killed run left is cleaned up first, and
    what was done with it told (``summary.leftovers``; notes on the error where the run stops).
    A cancelled run that would replace results keeps the old ones and discards its
    own (``summary.kept_previous``); one that replaces nothing keeps what it made.
    ``frame_results`` replaces the run's own worker pool (a batch shares one pool or a
    cluster between sessions); the hand stage and the output are this function's either way.

    Raises:
        ProcessingError: the session has no frame sets (in the range).
        SessionExistsError: results exist and ``options.overwrite`` is off, or
            ``output/`` holds files handle-app did not write (a whole-session run).
        SessionBusyError: another process is writing the session.
        SessionError: ``output`` is a link or a file, or the session is not writable.
    """
    options = options or ProcessingOptions()
    frame_sets = [fs for fs in session.frame_sets() if fs.index in options.frames]
    if not frame_sets:
        which = "" if options.frames == FrameRange() else " in the range asked for"
        raise ProcessingError(
            f"{session.path.name}: no frame sets to process{which} (the cameras' data.xml list no frames)"
        )
    with session_lock(session.path, doing="processed"):
        cleaned = clean_leftovers(session.path)
        try:
            summary = _process_into_output(
                session,
                options,
                frame_sets,
                frame_results=frame_results or _frame_results,
                progress=progress,
                stop_requested=stop_requested,
            )
        except HandleError as error:
            for told in cleaned:  # the run stopped: the user is still told what it did first
                error.add_note(told)
            raise
        summary.leftovers = cleaned
    return summary


def _process_into_output(
    session: Session,
    options: ProcessingOptions,
    frame_sets: list[FrameSet],
    *,
    frame_results: FrameResultsSource,
    progress: ProgressCallback | None,
    stop_requested: StopRequested | None,
) -> ProcessingSummary:
    """Check ``output/``, process ``frame_sets`` into a staging folder and commit it (the
    session locked, a killed run's leftovers cleaned up)."""
    from handle_app.core.pipeline.results_index import ResultsIndexBuilder  # noqa: PLC0415 (imports this module)

    plan = _prepare_output(session, options, [fs.index for fs in frame_sets])
    index = ResultsIndexBuilder()
    try:
        summary = _run(
            session,
            options,
            frame_sets,
            plan.staging,
            index=index,
            frame_results=frame_results,
            progress=progress,
            stop_requested=stop_requested,
        )
        if summary.cancelled and plan.replaces:
            summary.kept_previous = True  # only a complete run replaces results
            shutil.rmtree(plan.staging)
        else:
            _stage_manifest(session, plan, summary.written)
            _commit_output(session, plan)
            index.commit(session)
    except BaseException:
        shutil.rmtree(plan.staging, ignore_errors=True)
        raise
    return summary


def _run(
    session: Session,
    options: ProcessingOptions,
    frame_sets: list[FrameSet],
    staging: Path,
    *,
    index: ResultsIndexBuilder,
    frame_results: FrameResultsSource,
    progress: ProgressCallback | None,
    stop_requested: StopRequested | None,
) -> ProcessingSummary:
    """Process ``frame_sets`` into ``staging`` (each result's row into ``index``); stop early
    where ``stop_requested``."""
    summary = ProcessingSummary()
    started = time.perf_counter()
    hand = HandedReconstructor(session.calibration.hand_dimensions, session.calibration.color_thresholds)
    timestamps = {fs.index: fs.timestamp for fs in frame_sets}
    with closing(frame_results(image_tasks(session, frame_sets), session, options)) as results:
        for result in results:
            times = result.times
            for camera, count in result.markers_per_camera.items():
                summary.markers_per_camera.setdefault(camera, RunningStats()).add(count)
            with times.measure(Stage.HAND):
                config = hand.reconstruct(
                    result.stereo.points, frame=result.index, timestamp=timestamps[result.index]
                )
            config.problems[:0] = result.problems
            with times.measure(Stage.OUTPUT):
                written = written_configuration(config)
                # staged files are made durable together when committed (_make_durable)
                status = write_bytes_unsynced(staging / output_file_name(result.index), written.data)
                index.add(written, status)
            summary.written.append(result.index)
            for problem in config.problems:
                summary.note(result.index, problem)
            summary.outcomes[outcome_of(config)] += 1
            summary.frame_sets += 1
            summary.timing.add(times)
            if progress is not None:
                progress(summary.frame_sets, len(frame_sets))
            if stop_requested is not None and stop_requested():
                summary.cancelled = True
                break
    summary.seconds = time.perf_counter() - started
    return summary
