"""Playback in real time: which frame set to show at a moment of wall-clock time.

The clock maps wall time to session time (at ``speed``, 0.25x to 2x) and session
time to the last frame set recorded by then, so a viewer that cannot draw every
frame set in time skips the ones it missed instead of falling behind. At the end
it stops, or starts again from the first frame set (``loop``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MIN_SPEED, MAX_SPEED = 0.25, 2.0
SPEEDS: tuple[float, ...] = (0.25, 0.5, 1.0, 1.5, 2.0)


@dataclass
class PlaybackClock:
    """Wall time to frame-set position over (F,) ``times`` (seconds, ascending; NaN-free).

    Attributes:
        speed: session seconds per wall second, clamped to 0.25-2.
        loop: start again at the first frame set after the last.
    """

    times: np.ndarray
    speed: float = 1.0
    loop: bool = False
    _origin_wall: float = 0.0
    _origin_time: float = 0.0

    def __post_init__(self) -> None:
        self.times = np.asarray(self.times, dtype=np.float64)
        self.speed = float(np.clip(self.speed, MIN_SPEED, MAX_SPEED))

    def start(self, position: int, now: float) -> None:
        """Play from ``position`` at wall time ``now`` (seconds, any monotonic clock)."""
        self._origin_wall = now
        self._origin_time = float(self.times[min(max(position, 0), len(self.times) - 1)])

    def set_speed(self, speed: float, now: float) -> None:
        """Change the speed at wall time ``now`` without a jump."""
        self._origin_time = self.session_time(now)
        self._origin_wall = now
        self.speed = float(np.clip(speed, MIN_SPEED, MAX_SPEED))

    def session_time(self, now: float) -> float:
        """Session seconds (from the first frame set) shown at wall time ``now``."""
        return self._origin_time + (now - self._origin_wall) * self.speed

    def position(self, now: float) -> int | None:
        """The position to show at wall time ``now``; None when playback has ended (no loop)."""
        if len(self.times) == 0:
            return None
        first, last = float(self.times[0]), float(self.times[-1])
        elapsed = self.session_time(now)
        if elapsed > last:
            if not self.loop:
                return None
            period = last - first + self._frame_interval()
            elapsed = first + (elapsed - first) % period
        return max(0, int(np.searchsorted(self.times, elapsed, side="right")) - 1)

    def _frame_interval(self) -> float:
        if len(self.times) < 2:
            return 1.0
        return float(np.median(np.diff(self.times)))
