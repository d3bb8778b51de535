"""How far a long job is and how long it has left: ``12 of 240 · about 0:34 left``.

The one estimate of the time left (:class:`EtaEstimator`, used by processing,
calibration, export, batch and the CLI) is the mean rate since the clock started,
projected to the end, so it settles as the job goes on; before the first unit is done
there is none. The clock starts when the estimator is made with ``started``, else at
the first report (a job's start-up, such as starting worker processes, is then not
counted against the rate); a report of fewer done than the first begins a new estimate.
:func:`format_duration` writes durations as a clock reading.

A job made of unequal steps (a calibration: detect the board in every image, then
calibrate each pair, then check) counts them with :class:`Steps`: each step is worth
the units its work scales with, the job reports ``progress(done, total)`` as the
processing does and names the step that begins; between steps it stops where the user
asked to (:class:`~handle_app.core.errors.CancelledError`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

from handle_app.core.errors import CancelledError

ProgressCallback = Callable[[int, int], None]
"""``progress(done, total)``: units of a job done so far."""
StopRequested = Callable[[], bool]
"""``stop_requested()``: the user asked the job to stop."""
StepCallback = Callable[[str], None]
"""``step(what)``: the step that begins ("pair 1: camera intrinsics")."""


def format_duration(seconds: float) -> str:
    """``0:34``, ``12:05`` or ``1:02:03`` (seconds rounded up)."""
    whole = max(0, math.ceil(seconds))
    hours, rest = divmod(whole, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


def seconds_left(done: int, total: int, elapsed: float) -> float | None:
    """Seconds left of ``total`` units after ``done`` took ``elapsed`` seconds, at that mean rate;
    None before anything is done (or without a total)."""
    if done <= 0 or total <= 0 or elapsed <= 0:
        return None
    return max(total - done, 0) * elapsed / done


@dataclass
class EtaEstimator:
    """Feed it (done, total) reports; it answers the seconds left.

    Attributes:
        started: ``time.monotonic()`` when the job began with nothing done; None: the
            first report starts the clock.
    """

    started: float | None = None
    _start: tuple[float, int] | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.started is not None:
            self._start = (self.started, 0)

    def update(self, done: int, total: int, now: float | None = None) -> float | None:
        """Seconds left after ``done`` of ``total`` at ``now`` (default: the monotonic clock);
        None until the rate is known."""
        now = time.monotonic() if now is None else now
        if self._start is None or done < self._start[1]:
            self._start = (now, done)
            return None
        started, first = self._start
        return seconds_left(done - first, total - first, now - started)

    def describe(self, done: int, total: int, *, now: float | None = None) -> str:
        """``12 of 240 · about 0:34 left`` (``12 of 240`` before an estimate exists)."""
        if total <= 0:
            return f"{done}"
        left = self.update(done, total, now=now)
        text = f"{done} of {total}"
        return text if left is None or done >= total else f"{text} · about {format_duration(left)} left"


@dataclass
class Steps:
    """A job's progress in weighted steps, and the points where it may stop.

    Each function of the job wraps its work in :meth:`part` with the units it is worth
    (the outermost part plans the total, so a calibration of the rig plans both pairs at
    its start), names each step it :meth:`begin` s (a stop point) and :meth:`advance` s by
    the units a step was worth. Without callbacks it does nothing, so a job takes one
    ``Steps()`` by default.

    Attributes:
        job: what the job is called in the cancel message ("the calibration").
        progress, stop_requested, step: the caller's callbacks (all optional).
        total, done: units planned and done.
    """

    job: str = "the job"
    progress: ProgressCallback | None = None
    stop_requested: StopRequested | None = None
    step: StepCallback | None = None
    total: int = 0
    done: int = 0
    _depth: int = field(default=0, init=False, repr=False)

    @contextmanager
    def part(self, units: int) -> Iterator[Steps]:
        """A part of the job worth ``units``: planned unless an enclosing part planned it, and
        counted as done in full when it ends (steps it skipped included)."""
        if self._depth == 0:
            self.plan(units)
        end = self.done + units
        self._depth += 1
        try:
            yield self
        finally:
            self._depth -= 1
        self.advance(end - self.done)

    def plan(self, units: int) -> None:
        """Add ``units`` to the work the job will do."""
        self.total += max(0, int(units))
        self._report()

    def begin(self, what: str) -> None:
        """Start the step ``what``, unless the user asked to stop.

        Raises:
            CancelledError: the user asked to stop (nothing after this point runs).
        """
        self.stop_point()
        if self.step is not None:
            self.step(what)

    def advance(self, units: int = 1) -> None:
        """``units`` more are done."""
        self.done = min(self.total, self.done + max(0, int(units)))
        self._report()

    def stop_point(self) -> None:
        """Raise :class:`CancelledError` where the user asked to stop.

        Raises:
            CancelledError: ``stop_requested()`` is true.
        """
        if self.stop_requested is not None and self.stop_requested():
            raise CancelledError(f"{self.job} was cancelled; nothing was written")

    def _report(self) -> None:
        if self.progress is not None:
            self.progress(self.done, self.total)
