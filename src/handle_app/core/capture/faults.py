"""What went wrong while recording, by camera and time: stalls, wrong rates, lost cameras.

Every fault the recorder sees is a :class:`CameraFault`: which camera, what kind, when
it started (seconds since the session started, and absolute time on the recording
clock), how long it lasted (None while it goes on), and a message that says what to
do. The :class:`FaultLog` is shared by the capture threads, the CLI's terminal line,
the GUI's fault list and recording.xml.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, replace
from enum import StrEnum

STALL_SECONDS = 0.5
"""A camera that delivers no frame for this long has stalled (the watchdog reports it)."""
LOST_SECONDS = 3.0
"""A stalled camera that delivers nothing for this long is given up: recording stops."""
RATE_TOLERANCE = 0.02
"""A measured frame rate more than this fraction off the granted rate is a fault."""
RATE_SETTLE_SECONDS = 2.0
"""The measured rate is judged only after this many seconds of frames."""


class FaultKind(StrEnum):
    """What went wrong."""

    STALL = "stall"  # no frame for STALL_SECONDS (the camera may recover)
    RATE = "rate"  # the measured rate is off the granted one
    LOST = "lost"  # the camera stopped for good: unplugged, failed, or stalled too long
    DROP = "drop"  # frames lost with a gap in the driver's sequence counter


@dataclass(frozen=True, slots=True)
class CameraFault:
    """One fault of one camera.

    Attributes:
        camera: 1, 2 or 3.
        kind: see :class:`FaultKind`.
        start: when it began, absolute seconds on the recording clock.
        offset: ``start`` in seconds since the session started (negative: before it).
        message: what happened and what to do, naming the camera and its device.
        duration: seconds it lasted; None while it goes on.
        reported: when the recorder saw it, absolute seconds (None if not known).
    """

    camera: int
    kind: FaultKind
    start: float
    offset: float
    message: str
    duration: float | None = None
    reported: float | None = None

    @property
    def ongoing(self) -> bool:
        """It has not ended."""
        return self.duration is None

    def __str__(self) -> str:
        lasted = "ongoing" if self.duration is None else f"lasted {self.duration:.2f} s"
        return f"camera {self.camera} at {self.offset:.2f} s: {self.kind.value} ({lasted}): {self.message}"


class FaultLog:
    """The faults of a recording, in the order they began (thread-safe)."""

    def __init__(self) -> None:
        self._faults: list[CameraFault] = []
        self._lock = threading.Lock()

    def add(self, fault: CameraFault) -> int:
        """Record ``fault``; its number (for :meth:`end`)."""
        with self._lock:
            self._faults.append(fault)
            return len(self._faults) - 1

    def end(self, number: int, duration: float) -> CameraFault:
        """Fault ``number`` ended after ``duration`` s; the ended fault."""
        with self._lock:
            ended = replace(self._faults[number], duration=duration)
            self._faults[number] = ended
            return ended

    def faults(self) -> list[CameraFault]:
        """Every fault so far."""
        with self._lock:
            return list(self._faults)

    def since(self, count: int) -> list[CameraFault]:
        """Faults after the first ``count`` (what a display has not shown yet)."""
        with self._lock:
            return self._faults[count:]

    def __len__(self) -> int:
        with self._lock:
            return len(self._faults)
