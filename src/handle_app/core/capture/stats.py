"""Live recording statistics: a snapshot the GUI and the CLI poll (:meth:`Recorder.stats`)."""

from __future__ import annotations

import threading
from collections import deque
from dataclasses import dataclass

from handle_app.core.capture.faults import CameraFault

FPS_WINDOW = 120
"""Frame intervals over which the measured frame rate is averaged."""


@dataclass(frozen=True)
class QueueStats:
    """A bounded queue: how full it is and how full it has been."""

    depth: int
    high_water: int
    capacity: int


@dataclass(frozen=True)
class CameraStats:
    """One camera since the session started (since the recorder opened, outside a session).

    Attributes:
        camera: 1, 2 or 3.
        device: its device.
        frames: frames it delivered.
        recorded: frames accepted into the session (and queued for encoding).
        written: frames whose image is on disk and listed in its data.xml.
        dropped: frames the camera lost (``dropped_sequence + dropped_timestamp``).
        dropped_sequence: lost with a gap in the driver's sequence counter.
        dropped_timestamp: lost silently (timestamp gaps over 1.5 intervals only).
        discarded: frames the recorder threw away because encoding or the disk could
            not keep up (the drop policy: the newest frame goes).
        collisions: frames in a slot that already had one of this camera (not recorded).
        measured_fps: from the kernel timestamps of the last frames (0 before two).
        max_deviation_ms: largest distance of a frame from its slot's tick (sync).
        pending: its frames waiting to be encoded or written.
        error: why the camera stopped, None while it runs.
        state: what the watchdog makes of it (``running``, ``stalled`` ...).
    """

    camera: int
    device: str
    frames: int
    recorded: int
    written: int
    dropped: int
    dropped_sequence: int
    dropped_timestamp: int
    discarded: int
    collisions: int
    measured_fps: float
    max_deviation_ms: float
    pending: int
    error: str | None = None
    state: str = "running"


@dataclass(frozen=True)
class RecorderStats:
    """Everything live about the recorder.

    Attributes:
        recording: a session is being recorded.
        session: its folder, if any.
        seconds: since the session started.
        frame_sets: slots since the session started.
        cameras: per camera.
        encode_queue, write_queue: the two bounded queues.
        falling_behind: frames have been discarded because encoding or the disk could
            not keep up.
        fault: why recording stopped by itself (a camera or the disk failed), else None.
        faults: every camera fault of the session so far (stalls, rates, drops, losses).
        writer_busy_seconds: wall time the writer spent writing (images, frame lists,
            fsyncs, recording.xml) since the session started.
        writer_cpu_seconds: CPU time of the writer thread since the session started.
    """

    recording: bool
    session: str | None
    seconds: float
    frame_sets: int
    cameras: dict[int, CameraStats]
    encode_queue: QueueStats
    write_queue: QueueStats
    falling_behind: bool
    fault: str | None
    faults: tuple[CameraFault, ...] = ()
    writer_busy_seconds: float = 0.0
    writer_cpu_seconds: float = 0.0

    @property
    def dropped(self) -> int:
        """Frames the cameras lost."""
        return sum(c.dropped for c in self.cameras.values())

    @property
    def discarded(self) -> int:
        """Frames the recorder threw away."""
        return sum(c.discarded for c in self.cameras.values())


class RateMeter:
    """The rate a camera runs at, over the last :data:`FPS_WINDOW` frames of kernel timestamps.

    Where the driver numbers its frames the rate is the frames it counted (sequence
    span) over the time they took, so frames it dropped with a counter gap do not make
    a camera look slow; otherwise it is the frames delivered over their time.
    """

    def __init__(self, window: int = FPS_WINDOW) -> None:
        self._times: deque[tuple[float, int | None]] = deque(maxlen=window + 1)

    def add(self, timestamp: float, sequence: int | None = None) -> None:
        """One more frame."""
        self._times.append((timestamp, sequence))

    def reset(self) -> None:
        """Forget every frame."""
        self._times.clear()

    @property
    def fps(self) -> float:
        """Frames per second, 0 before two frames."""
        if len(self._times) < 2:
            return 0.0
        (first, first_sequence), (last, last_sequence) = self._times[0], self._times[-1]
        if last <= first:
            return 0.0
        frames = len(self._times) - 1
        if first_sequence is not None and last_sequence is not None:
            frames = max(frames, last_sequence - first_sequence)
        return frames / (last - first)


class PendingCounter:
    """Items of one camera in the pipeline (thread-safe)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.value = 0

    def add(self, n: int = 1) -> None:
        """``n`` more items."""
        with self._lock:
            self.value += n

    def remove(self, n: int = 1) -> None:
        """``n`` items left the pipeline."""
        with self._lock:
            self.value -= n
