"""Dropped frames of one camera, from its sequence numbers and its timestamps.

A gap in the driver's sequence counter is a frame the driver counted and lost; the
ov534 driver also loses some frames without a gap in the counter, which shows only as
a timestamp gap of more than 1.5 frame intervals. Each step between two frames counts
the larger of the two gaps.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

TIMESTAMP_GAP_PERIODS = 1.5
"""A step longer than this many frame intervals has lost frames."""


class DropKind(StrEnum):
    """How a drop was seen."""

    SEQUENCE = "sequence"  # the driver's counter skipped
    TIMESTAMP = "timestamp"  # only the time between frames shows it (a silent drop)


@dataclass(frozen=True, slots=True)
class DropEvent:
    """``count`` frames lost just before a frame with ``sequence`` at ``timestamp``."""

    count: int
    kind: DropKind
    sequence: int
    timestamp: float


class DropDetector:
    """Counts the frames one camera lost, frame by frame (:meth:`observe`)."""

    def __init__(self, *, fps: float) -> None:
        self.period = 1.0 / fps
        self._last: tuple[int, float] | None = None
        self.sequence_drops = 0
        self.timestamp_drops = 0

    @property
    def total(self) -> int:
        """Frames lost so far."""
        return self.sequence_drops + self.timestamp_drops

    def reset(self) -> None:
        """Forget the last frame and the counts."""
        self._last = None
        self.sequence_drops = self.timestamp_drops = 0

    def observe(self, sequence: int, timestamp: float) -> DropEvent | None:
        """Take the next frame; the drop before it, if any."""
        last, self._last = self._last, (sequence, timestamp)
        if last is None:
            return None
        sequence_gap = max(sequence - last[0] - 1, 0)  # a counter that restarts counts none
        step = timestamp - last[1]
        time_gap = max(round(step / self.period) - 1, 0) if step > TIMESTAMP_GAP_PERIODS * self.period else 0
        count = max(sequence_gap, time_gap)
        if count == 0:
            return None
        self.sequence_drops += sequence_gap
        self.timestamp_drops += count - sequence_gap
        kind = DropKind.SEQUENCE if sequence_gap else DropKind.TIMESTAMP
        return DropEvent(count, kind, sequence, timestamp)
