"""Process a whole session: every frame set to ``output/NNNNNN.xml``.

The image stage runs in a pool of worker processes, frame sets in parallel (each task
names its three image files; the result is the blobs). The stereo and hand stages run
in this process in frame order, because the hand stage is stateful (bone lengths are
updated from complete reconstructions, thesis 4.3). Results stream through the pool
in order with a bounded look-ahead, so memory stays flat however long the session.

Results are written into a staging folder inside the session and moved into
``output/`` when the run ends, so an interrupted run never leaves a half-replaced
output folder; an existing output is replaced only with ``overwrite``.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections import Counter, deque
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from enum import StrEnum
from itertools import islice
from pathlib import Path

from handle_app.core.errors import ProcessingError, SessionExistsError
from handle_app.core.hand.reconstruction import HandReconstructor
from handle_app.core.imaging.segmentation import ImagingParameters
from handle_app.core.pipeline.image_stage import (
    FrameStage,
    FrameStageResult,
    ImageTask,
    init_worker,
    run_chunk_in_worker,
)
from handle_app.core.pipeline.timing import RunningStats, Stage, TimingSummary
from handle_app.core.processes import process_pool
from handle_app.core.session import FrameSet, HandConfiguration, Problem, Session
from handle_app.core.session.output import OUTPUT_FOLDER, output_file_name, write_hand_configuration
from handle_app.core.session.xmlio import fsync_directory
from handle_app.core.stereo.parameters import StereoParameters

ProgressCallback = Callable[[int, int], None]
StopRequested = Callable[[], bool]
LOOKAHEAD_PER_WORKER = 3
"""Chunks in flight per worker."""
TASKS_PER_CHUNK = 4
"""Frame sets per pool task."""
MAX_LISTED_PROBLEMS = 20


class FrameOutcome(StrEnum):
    """How one frame set ended."""

    COMPLETE = "complete"  # every chain reconstructed
    DEGRADED = "degraded"  # a base frame, but some chains short or missing
    FAILED = "failed"  # no hand configuration (unreadable images, no wrist fixture)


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
            f"  complete: {self.outcomes[FrameOutcome.COMPLETE]}, "
            f"degraded: {self.outcomes[FrameOutcome.DEGRADED]}, failed: {self.outcomes[FrameOutcome.FAILED]}",
            "markers found per camera (mean +- std per frame set): "
            + ", ".join(
                f"camera {c}: {s.mean:.1f} +- {s.std:.1f}" for c, s in sorted(self.markers_per_camera.items())
            ),
            "",
            self.timing.table(),
        ]
        if self.problem_count:
            lines += ["", f"problems ({self.problem_count}):", *(f"  {p}" for p in self.problems)]
            if self.problem_count > len(self.problems):
                lines.append(f"  ... and {self.problem_count - len(self.problems)} more (see output/*.xml)")
        return "\n".join(lines)


def outcome_of(config: HandConfiguration) -> FrameOutcome:
    """Complete, degraded or failed."""
    if config.base_frame is None:
        return FrameOutcome.FAILED
    return FrameOutcome.COMPLETE if config.model_complete else FrameOutcome.DEGRADED


def _tasks(session: Session, frame_sets: Iterable[FrameSet]) -> Iterator[ImageTask]:
    for frame_set in frame_sets:
        images = {
            camera: (str(session.image_path(camera, record)), session.image_label(camera, record))
            for camera, record in frame_set.frames.items()
            if record is not None
        }
        yield ImageTask(frame_set.index, images)


def _chunks(tasks: Iterator[ImageTask], size: int) -> Iterator[list[ImageTask]]:
    while chunk := list(islice(tasks, size)):
        yield chunk


def _frame_results(
    tasks: Iterator[ImageTask], session: Session, options: ProcessingOptions
) -> Iterator[FrameStageResult]:
    """Image- and stereo-stage results in frame order, computed ahead by the worker pool.

    Tasks go to the workers ``TASKS_PER_CHUNK`` frame sets at a time: a pool task
    costs the main process about 0.27 ms, a quarter of that per frame set in a chunk.
    """
    workers = options.workers if options.workers is not None else (os.cpu_count() or 1)
    if workers <= 1:
        stage = FrameStage.create(session.calibration, options.imaging, stereo=options.stereo)
        for task in tasks:
            yield stage.run(task)
        return
    chunks = _chunks(tasks, TASKS_PER_CHUNK)
    with process_pool(
        workers, initializer=init_worker, initargs=(session.calibration, options.imaging, options.stereo)
    ) as pool:
        pending = deque(
            pool.submit(run_chunk_in_worker, c) for c in islice(chunks, LOOKAHEAD_PER_WORKER * workers)
        )
        while pending:
            results = pending.popleft().result()
            following = next(chunks, None)
            if following is not None:
                pending.append(pool.submit(run_chunk_in_worker, following))
            yield from results


def _prepare_output(session: Session, options: ProcessingOptions, indices: list[int]) -> Path:
    """Check the output folder may be written; return a new staging folder."""
    output = session.output_folder
    if output.exists() and not options.overwrite:
        existing = [p for p in output.iterdir() if p.suffix == ".xml"]
        clash = (
            existing
            if options.frames == FrameRange()
            else [p for p in existing if p.name in {output_file_name(i) for i in indices}]
        )
        if clash:
            raise SessionExistsError(
                f"{session.path.name}/{OUTPUT_FOLDER}/ already holds {len(clash)} results; "
                "pass --overwrite to replace them (nothing was changed)"
            )
    return Path(tempfile.mkdtemp(prefix=".output-partial-", dir=session.path))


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


def _commit_output(session: Session, staging: Path, options: ProcessingOptions) -> None:
    """Make the staged results durable and move them into ``output/``."""
    _make_durable(staging)
    output = session.output_folder
    if options.frames == FrameRange() or not output.exists():
        if output.exists():
            old = Path(tempfile.mkdtemp(prefix=".output-old-", dir=session.path))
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
) -> ProcessingSummary:
    """Process every frame set of ``session`` (or ``options.frames``) into ``output/``.

    A frame set whose images cannot be read is written with the problem named and
    counted as failed; every other frame set is still processed.

    Raises:
        ProcessingError: the session has no frame sets (in the range).
        SessionExistsError: results exist and ``options.overwrite`` is off.
    """
    from handle_app.core.pipeline.results_index import ResultsIndexBuilder  # noqa: PLC0415 (imports this module)

    options = options or ProcessingOptions()
    frame_sets = [fs for fs in session.frame_sets() if fs.index in options.frames]
    if not frame_sets:
        which = "" if options.frames == FrameRange() else " in the range asked for"
        raise ProcessingError(
            f"{session.path.name}: no frame sets to process{which} (the cameras' data.xml list no frames)"
        )
    staging = _prepare_output(session, options, [fs.index for fs in frame_sets])
    summary = ProcessingSummary()
    started = time.perf_counter()
    try:
        index = ResultsIndexBuilder()
        hand = HandReconstructor(session.calibration.hand_dimensions, session.calibration.color_thresholds)
        timestamps = {fs.index: fs.timestamp for fs in frame_sets}
        for result in _frame_results(_tasks(session, frame_sets), session, options):
            times = result.times
            for camera, count in result.markers_per_camera.items():
                summary.markers_per_camera.setdefault(camera, RunningStats()).add(count)
            with times.measure(Stage.HAND):
                config = hand.reconstruct(
                    result.stereo.points, frame=result.index, timestamp=timestamps[result.index]
                )
            config.problems[:0] = result.problems
            with times.measure(Stage.OUTPUT):
                # staged files are made durable together when committed (_make_durable)
                write_hand_configuration(staging / output_file_name(result.index), config, durable=False)
                index.add(config, staging / output_file_name(result.index))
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
        _commit_output(session, staging, options)
        index.commit(session)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    summary.seconds = time.perf_counter() - started
    return summary
