"""The one clock of a recording: CLOCK_MONOTONIC, shown as Unix time through one offset.

Kernel buffer timestamps are CLOCK_MONOTONIC (V4L2 spec, "struct v4l2_buffer",
``V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC``); session start and end, the watchdog and the
synthetic cameras' pacing all read the same clock, and everything is converted to
absolute Unix time with *one* offset measured once per process. An NTP step or a
suspend therefore moves no frame against another and cannot shift or empty a session
(``time.time()`` would jump; the monotonic clock does not).
"""

from __future__ import annotations

import time
from datetime import UTC, datetime


def monotonic_offset(samples: int = 5) -> float:
    """``time.time() - time.monotonic()``, taken from the tightest of ``samples`` readings."""
    best: tuple[float, float] | None = None
    for _ in range(samples):
        before = time.monotonic()
        wall = time.time()
        after = time.monotonic()
        if best is None or after - before < best[0]:
            best = (after - before, wall - (before + after) / 2)
    assert best is not None
    return best[1]


class RecordingClock:
    """CLOCK_MONOTONIC plus a fixed offset: absolute seconds that never jump.

    Args:
        offset: Unix time minus monotonic time (measured now if None).
    """

    def __init__(self, offset: float | None = None) -> None:
        self.offset = monotonic_offset() if offset is None else offset

    def now(self) -> float:
        """Absolute seconds (Unix epoch) on this clock."""
        return time.monotonic() + self.offset

    def from_monotonic(self, monotonic: float) -> float:
        """A CLOCK_MONOTONIC reading (a kernel buffer timestamp) as absolute seconds."""
        return monotonic + self.offset

    def datetime(self, when: float | None = None) -> datetime:
        """``when`` (absolute seconds on this clock, default now) as a UTC datetime."""
        return datetime.fromtimestamp(self.now() if when is None else when, UTC)


CLOCK = RecordingClock()
"""The process's clock: every source and the recorder read it."""
