"""A one-line progress bar on stderr (drawn only when its stream is a terminal)."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    """``label [#####.....] 12/60  3.4/s`` redrawn in place; a final line on close."""

    def __init__(self, label: str, *, stream: TextIO | None = None, width: int = 30) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.width = width
        self.started = time.perf_counter()
        self.interactive = self.stream.isatty()
        self._last_draw = 0.0

    def __call__(self, done: int, total: int) -> None:
        """Report ``done`` of ``total``."""
        now = time.perf_counter()
        if not self.interactive or (now - self._last_draw < 0.1 and done < total):
            return
        self._last_draw = now
        filled = int(self.width * done / max(total, 1))
        rate = done / max(now - self.started, 1e-9)
        bar = "#" * filled + "." * (self.width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {done}/{total}  {rate:.1f}/s")
        self.stream.flush()

    def close(self) -> float:
        """End the bar's line; return the seconds elapsed."""
        if self.interactive:
            self.stream.write("\n")
            self.stream.flush()
        return time.perf_counter() - self.started
