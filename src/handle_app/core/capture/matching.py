"""Frame sets across cameras: each camera's own cadence, matched to a common slot grid.

The PS Eyes run free (thesis 5.1.1: their frame synchronisation is not reachable):
each has its own crystal, so their rates differ by up to a few hundred ppm and their
timestamps jitter by a millisecond or so. Rounding every timestamp to a global tick
flips frames near a slot boundary between slots (a doubled frame in one set, a hole
in the next) and lets drift pile up. Instead, per camera:

- every frame gets the camera's own *frame number* ``n``: the previous one plus the
  frames elapsed (from the driver's sequence counter and the time since the last
  frame, so silent drops and stalls are counted too);
- an exponentially weighted least-squares line ``t = a + b n`` is fitted online to
  the camera's (frame number, timestamp) pairs: ``b`` is its own period, ``a`` its
  phase, with the jitter averaged out over :data:`FIT_WINDOW` frames;
- frame ``n`` goes to slot ``n + offset`` (``offset`` fixed when the grid is anchored).

The grid is the mean of the cameras' fitted lines (slot ``s`` is at the mean of the
cameras' fitted times of their frame for ``s``), so it follows the cameras, not the
host clock. A camera's offset changes only when its fitted time is more than
``(1/2 + HYSTERESIS)`` of a period away from its slot's grid time: the drift of a
camera against the others moves its frames to the next slot once, at a clear moment,
never back and forth. Jitter cannot move a frame at all (the slot comes from the
frame number, not the timestamp). A camera that loses a frame has no frame in that
slot: the set stays incomplete, nothing is shifted.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterable
from dataclasses import dataclass

FIT_WINDOW = 600
"""Frames (10 s at 60 fps) over which a camera's cadence is averaged."""
MIN_FIT_FRAMES = 30
"""Frames before the fitted period replaces the nominal one."""
HYSTERESIS = 0.15
"""Beyond half a period, the fraction of a period a camera must drift before it changes slot."""


@dataclass(frozen=True, slots=True)
class SlotAssignment:
    """Where a frame falls on the grid.

    Attributes:
        slot: slot number from the anchor (slot 0 is the first camera's frame at anchoring).
        deviation: timestamp minus the slot's grid time, seconds.
        shifted: the camera changed slot offset at this frame (its drift crossed over).
    """

    slot: int
    deviation: float
    shifted: bool = False


class CameraCadence:
    """One camera's frame numbers and its fitted line ``t = a + b n`` (not thread-safe).

    Args:
        period: the nominal frame interval, seconds (used until the fit has
            :data:`MIN_FIT_FRAMES` frames).
        window: frames of the exponential forgetting.
    """

    def __init__(self, period: float, *, window: int = FIT_WINDOW) -> None:
        self.nominal = period
        self.forget = 1.0 - 1.0 / window
        self.number = -1
        self.frames = 0
        self._last: tuple[float, int | None] | None = None
        self._base = 0.0
        self._weight = 0.0
        self._mean_n = 0.0
        self._mean_t = 0.0
        self._s_nn = 0.0
        self._s_nt = 0.0

    @property
    def period(self) -> float:
        """The fitted frame interval (the nominal one until enough frames came)."""
        if self.frames < MIN_FIT_FRAMES or self._s_nn <= 0:
            return self.nominal
        return self._s_nt / self._s_nn

    def predict(self, number: float) -> float:
        """The fitted timestamp of frame ``number`` (absolute seconds)."""
        return self._base + self._mean_t + self.period * (number - self._mean_n)

    def observe(self, timestamp: float, sequence: int | None) -> int:
        """Take the camera's next frame; its frame number."""
        if self._last is None:
            self.number = 0
            self._base = timestamp
        else:
            last_sequence = self._last[1]
            # frames elapsed since the last one, against its fitted time (jitter averaged out)
            by_time = round((timestamp - self.predict(self.number)) / self.period)
            steps = max(1, by_time)
            if sequence is not None and last_sequence is not None and sequence > last_sequence:
                # a counter gap is a dropped frame; a counter that leaps past the clock is not trusted
                steps = max(steps, min(sequence - last_sequence, by_time + 1))
            self.number += steps
        self._last = (timestamp, sequence)
        self._fit(self.number, timestamp - self._base)
        self.frames += 1
        return self.number

    def _fit(self, n: float, t: float) -> None:
        # exponentially weighted means and co-moments (West's weighted Welford update)
        self._weight = self.forget * self._weight + 1.0
        d_n = n - self._mean_n
        d_t = t - self._mean_t
        self._mean_n += d_n / self._weight
        self._mean_t += d_t / self._weight
        self._s_nn = self.forget * self._s_nn + d_n * (n - self._mean_n)
        self._s_nt = self.forget * self._s_nt + d_n * (t - self._mean_t)


class SlotMatcher:
    """Assigns frames to slots of a grid that follows the cameras (thread-safe).

    Args:
        cameras: the camera ids whose first frames anchor the grid.
        fps: the cameras' nominal rate.
        hysteresis: see :data:`HYSTERESIS`.
        window: see :data:`FIT_WINDOW`.
    """

    def __init__(
        self,
        cameras: Iterable[int],
        *,
        fps: float,
        hysteresis: float = HYSTERESIS,
        window: int = FIT_WINDOW,
    ) -> None:
        self.cameras = tuple(cameras)
        self.nominal_period = 1.0 / fps
        self.hysteresis = hysteresis
        self._cadence = {c: CameraCadence(self.nominal_period, window=window) for c in self.cameras}
        self._offset: dict[int, int] = {}
        self._latest: dict[int, tuple[int, float]] = {}
        self._lock = threading.Lock()

    @property
    def anchored(self) -> bool:
        """Every camera has delivered a frame and the grid is fixed."""
        return len(self._offset) == len(self.cameras)

    @property
    def period(self) -> float:
        """The grid's slot interval: the mean of the cameras' fitted periods."""
        with self._lock:
            return self._grid()[1] if self.anchored else self.nominal_period

    def _grid(self) -> tuple[float, float]:
        """``(A, B)``: slot ``s`` is at ``A + B s`` (the mean of the cameras' fitted lines)."""
        n = len(self.cameras)
        start = sum(self._cadence[c].predict(-self._offset[c]) for c in self.cameras) / n
        period = sum(self._cadence[c].period for c in self.cameras) / n
        return start, period

    def slot_at(self, time: float) -> int:
        """The first slot whose grid time is at or after ``time``."""
        with self._lock:
            if not self.anchored:
                raise RuntimeError("the grid is not anchored yet")
            start, period = self._grid()
            return math.ceil((time - start) / period - 1e-9)

    def _fix_anchor(self) -> None:
        reference_time = self._latest[self.cameras[0]][1]
        for camera, (number, timestamp) in self._latest.items():
            slot = round((timestamp - reference_time) / self.nominal_period)
            self._offset[camera] = slot - number

    def assign(self, camera: int, timestamp: float, sequence: int | None = None) -> SlotAssignment | None:
        """The slot of a frame of ``camera`` at ``timestamp`` (driver counter ``sequence``).

        None before every camera has delivered a frame (the grid is not anchored).
        """
        with self._lock:
            cadence = self._cadence[camera]
            number = cadence.observe(timestamp, sequence)
            if not self.anchored:
                self._latest[camera] = (number, timestamp)
                if len(self._latest) < len(self.cameras):
                    return None
                self._fix_anchor()
            start, period = self._grid()
            slot = number + self._offset[camera]
            drift = cadence.predict(number) - (start + slot * period)
            shifted = False
            if abs(drift) > (0.5 + self.hysteresis) * period:
                step = round(drift / period)
                self._offset[camera] += step
                slot += step
                shifted = True
                start, period = self._grid()
            return SlotAssignment(slot, timestamp - (start + slot * period), shifted)
