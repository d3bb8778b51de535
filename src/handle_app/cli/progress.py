"""A one-line progress bar on stderr (drawn only when its stream is a terminal)."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

from handle_app.core.progress import EtaEstimator, format_duration


class ProgressBar:
    """``label [#####.....] 12/60  3.4/s  ETA 0:34`` redrawn in place; a final line on close.

    The time left is the app's one estimate (:class:`~handle_app.core.progress.EtaEstimator`,
    as the GUI and ``batch`` show it): none until the first report has started its clock
    and a later one has given a rate.
    """

    def __init__(
        self,
        label: str,
        *,
        stream: TextIO | None = None,
        width: int = 30,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.width = width
        self.clock = clock
        self.started = clock()
        self.interactive = self.stream.isatty()
        self._eta = EtaEstimator()
        self._last_draw = -float("inf")

    def __call__(self, done: int, total: int) -> None:
        """Report ``done`` of ``total``."""
        now = self.clock()
        left = self._eta.update(done, total, now=now)
        if not self.interactive or (now - self._last_draw < 0.1 and done < total):
            return
        self._last_draw = now
        filled = int(self.width * done / max(total, 1))
        rate = done / max(now - self.started, 1e-9)
        bar = "#" * filled + "." * (self.width - filled)
        eta = "" if left is None or done >= total else f"  ETA {format_duration(left)}"
        self.stream.write(f"\r{self.label} [{bar}] {done}/{total}  {rate:.1f}/s{eta}   ")
        self.stream.flush()

    def close(self) -> float:
        """End the bar's line; return the seconds elapsed."""
        if self.interactive:
            self.stream.write("\n")
            self.stream.flush()
        return self.clock() - self.started
