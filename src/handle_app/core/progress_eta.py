"""How long a job with progress counts has left: the rate so far, projected to the end.

The first report starts the clock (a job's start-up, such as starting worker
processes, is not counted against the rate); the estimate needs two reports and
follows the average rate since the first.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field


@dataclass
class EtaEstimator:
    """Feed it (done, total) reports; it answers the seconds left."""

    _start: tuple[float, int] | None = field(default=None, init=False)

    def update(self, done: int, total: int, now: float | None = None) -> float | None:
        """Seconds left after ``done`` of ``total`` at ``now`` (default: the monotonic clock);
        None until the rate is known."""
        now = time.monotonic() if now is None else now
        if self._start is None or done < self._start[1]:
            self._start = (now, done)
            return None
        started, first = self._start
        if done <= first or now <= started:
            return None
        rate = (done - first) / (now - started)
        return max(total - done, 0) / rate


def format_duration(seconds: float) -> str:
    """``0:07``, ``3:25``, ``1:02:03``: seconds as a clock reading, rounded up."""
    whole = int(-(-seconds // 1))
    hours, rest = divmod(whole, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"
