"""Frame sets across cameras: every frame's slot on a common 60 Hz timeline.

The PS Eyes run free (thesis 5.1.1: their frame synchronisation is not reachable), but
at 60 fps their frames are at most ~6 ms apart, less than half a frame interval. The
timeline is anchored once every camera has delivered a frame: at the mean phase of the
cameras' first frames (so a camera that started a frame later is not mistaken for a
late one), and then follows the cameras' mean phase slowly (so clock drift between
host and cameras does not pile up). A frame's slot is its timestamp rounded to the
nearest tick; frames of one slot form one frame set. A camera that loses a frame has
no frame in that slot: the set stays incomplete, nothing is shifted.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterable
from dataclasses import dataclass

TRACKING_GAIN = 0.02
"""Fraction of each frame's deviation by which the timeline's phase follows the cameras."""


@dataclass(frozen=True, slots=True)
class SlotAssignment:
    """Where a frame falls on the timeline.

    Attributes:
        slot: tick number from the anchor (frame ``slot`` is at ``anchor + slot * period``).
        deviation: timestamp minus the tick's time, seconds, within +-period/2.
    """

    slot: int
    deviation: float


class SlotMatcher:
    """Assigns frames to slots of a common timeline of ``fps`` (thread-safe).

    Args:
        cameras: the camera ids whose first frames anchor the timeline.
        fps: the timeline's rate.
        tracking_gain: see :data:`TRACKING_GAIN` (0: a fixed timeline).
    """

    def __init__(self, cameras: Iterable[int], *, fps: float, tracking_gain: float = TRACKING_GAIN) -> None:
        self.cameras = tuple(cameras)
        self.period = 1.0 / fps
        self.tracking_gain = tracking_gain
        self._first: dict[int, float] = {}
        self._anchor: float | None = None
        self._lock = threading.Lock()

    @property
    def anchored(self) -> bool:
        """Every camera has delivered a frame and the timeline is fixed."""
        return self._anchor is not None

    @property
    def anchor(self) -> float | None:
        """The time of slot 0 (absolute seconds), None before it is fixed."""
        return self._anchor

    def slot_time(self, slot: int) -> float:
        """The time of tick ``slot`` (absolute seconds)."""
        if self._anchor is None:
            raise RuntimeError("the timeline is not anchored yet")
        return self._anchor + slot * self.period

    def slot_at(self, time: float) -> int:
        """The first slot whose tick is at or after ``time``."""
        if self._anchor is None:
            raise RuntimeError("the timeline is not anchored yet")
        return math.ceil((time - self._anchor) / self.period - 1e-9)

    def _fix_anchor(self) -> None:
        reference = self._first[self.cameras[0]]
        # phases of the first frames relative to the first camera, folded into +-period/2
        offsets = [
            (t - reference + self.period / 2) % self.period - self.period / 2 for t in self._first.values()
        ]
        self._anchor = reference + sum(offsets) / len(offsets)

    def assign(self, camera: int, timestamp: float) -> SlotAssignment | None:
        """The slot of a frame of ``camera`` at ``timestamp``; None before the timeline is anchored."""
        with self._lock:
            if self._anchor is None:
                self._first[camera] = timestamp  # the latest frame of each camera
                if len(self._first) < len(self.cameras):
                    return None
                self._fix_anchor()
            assert self._anchor is not None
            ticks = (timestamp - self._anchor) / self.period
            slot = math.floor(ticks + 0.5)
            deviation = (ticks - slot) * self.period
            self._anchor += self.tracking_gain * deviation / len(self.cameras)
            return SlotAssignment(slot, deviation)
