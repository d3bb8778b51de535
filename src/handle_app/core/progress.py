"""How far a long step is and how long it has left: ``12 of 240 · about 0:34 left``.

The estimate is the mean rate since the step began (done steps over elapsed time), so
it settles as the step goes on; before the first step is done there is none.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field


def format_duration(seconds: float) -> str:
    """``0:34``, ``12:05`` or ``1:02:03`` (seconds rounded up)."""
    whole = max(0, math.ceil(seconds))
    hours, rest = divmod(whole, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


@dataclass
class ProgressEstimate:
    """The progress of one step started at ``started`` (``time.monotonic``)."""

    started: float = field(default_factory=time.monotonic)

    def remaining(self, done: int, total: int, *, now: float | None = None) -> float | None:
        """Seconds left at the mean rate so far, or None before anything is done (or without a total)."""
        if done <= 0 or total <= 0:
            return None
        elapsed = (time.monotonic() if now is None else now) - self.started
        return max(0.0, elapsed / done * (total - done))

    def describe(self, done: int, total: int, *, now: float | None = None) -> str:
        """``12 of 240 · about 0:34 left`` (``12 of 240`` before an estimate exists)."""
        if total <= 0:
            return f"{done}"
        left = self.remaining(done, total, now=now)
        text = f"{done} of {total}"
        return text if left is None or done >= total else f"{text} · about {format_duration(left)} left"
