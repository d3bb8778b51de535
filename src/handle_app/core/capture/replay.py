"""Replay: a recorded session's cameras delivering their frames again, at the recorded pace.

Each camera of the session becomes a source that delivers its frames in index order,
each at ``start + (recorded timestamp - first recorded timestamp)`` (the three cameras
share ``start`` and the first timestamp, so their recorded offsets and drops are kept).
Frames are delivered as YUYV, as a camera would: JPEG decoded to BGR (OpenCV) and
converted by :func:`~handle_app.core.synth.sensor.bgr_to_yuyv`, so the recorder's path
(YUYV -> BGR -> JPEG) is the same for every source; that costs one more chroma
subsampling and one more JPEG generation. The timestamp is the replay's wall time, the
sequence number the recorded one (its frame index where none was recorded).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import cv2
import numpy as np

from handle_app.core.capture.clock import CLOCK
from handle_app.core.capture.source import ControlInfo, Frame, SharedClock, SourceInfo, wait_until
from handle_app.core.errors import CaptureError
from handle_app.core.session import FrameRecord, Session
from handle_app.core.synth.sensor import bgr_to_yuyv


@dataclass
class ReplayCamera:
    """Camera ``camera`` of a recorded session (a FrameSource); it ends after its last frame.

    Attributes:
        session: the session replayed.
        camera: 1, 2 or 3.
        clock: the start shared with the session's other cameras.
        origin: the recorded time that maps to the clock's start (the session's first).
        speed: playback speed (1: recorded pace).
    """

    session: Session
    camera: int
    clock: SharedClock = field(default_factory=SharedClock)
    origin: float = 0.0
    speed: float = 1.0
    _position: int = field(default=0, init=False)
    _streaming: bool = field(default=False, init=False)
    _stop: threading.Event = field(default_factory=threading.Event, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.camera not in self.session.frames:
            raise CaptureError(f"replay of {self.session.path}: the session has no camera {self.camera}")
        if not self.speed > 0:
            raise CaptureError(f"replay speed must be positive, is {self.speed}")
        self._records: list[FrameRecord] = list(self.session.frames[self.camera].frames)

    @property
    def info(self) -> SourceInfo:
        """``replay:SESSION/cam_N`` at the session's image size and rate."""
        camera = self.session.description.camera(self.camera)
        return SourceInfo(
            device=f"replay:{self.session.path}/{camera.folder}",
            width=camera.width,
            height=camera.height,
            fps=camera.fps * self.speed,
            description=f"camera {self.camera} of {self.session.path} ({len(self._records)} frames)",
        )

    @property
    def finished(self) -> bool:
        """Every frame has been delivered."""
        return self._position >= len(self._records)

    def open(self) -> None:
        """Nothing to open (images are read as they are due)."""

    def start(self) -> None:
        """Start delivering (the shared clock starts with the first camera)."""
        self._stop.clear()
        self._streaming = True
        self.clock.anchor()

    def _decode(self, record: FrameRecord) -> np.ndarray:
        path = self.session.image_path(self.camera, record)
        label = self.session.image_label(self.camera, record)
        try:
            data = np.fromfile(path, dtype=np.uint8)
        except OSError as exc:
            raise CaptureError(f"replay: {label} cannot be read ({exc.strerror}); restore it") from exc
        image = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
        if image is None:
            raise CaptureError(f"replay: {label} is not a readable image; restore or remove the frame")
        if image.shape[1] % 2:
            raise CaptureError(f"replay: {label} has an odd width {image.shape[1]}; YUYV needs an even one")
        return bgr_to_yuyv(image)

    def read(self, timeout: float) -> Frame | None:
        """The next recorded frame at its due time; None on timeout or at the end."""
        if not self._streaming:
            raise CaptureError(f"replay camera {self.camera}: read() while not streaming; call start()")
        if self.finished:
            return None
        record = self._records[self._position]
        due = self.clock.anchor() + (record.timestamp - self.origin) / self.speed
        give_up = CLOCK.now() + timeout
        if due > give_up:
            wait_until(give_up, self._stop)
            return None
        data = self._decode(record)
        if not wait_until(due, self._stop):
            return None
        self._position += 1
        sequence = record.sequence if record.sequence is not None else record.index
        return Frame(data, due, sequence)

    def stop(self) -> None:
        """Stop delivering; a waiting ``read`` returns None at once."""
        self._streaming = False
        self._stop.set()

    def close(self) -> None:
        """Stop."""
        self.stop()

    def controls(self) -> dict[str, ControlInfo]:
        """A replay has no controls."""
        return {}

    def set_control(self, name: str, value: int) -> None:
        """A replay has no controls: always CaptureError."""
        raise CaptureError(f"replay camera {self.camera} has no control '{name}' (a replay has none)")


def replay_cameras(session: Session, *, speed: float = 1.0) -> dict[int, ReplayCamera]:
    """Cameras 1-3 of ``session`` on one clock.

    Raises:
        CaptureError: the session lists no frames.
    """
    firsts = [f.frames[0].timestamp for f in session.frames.values() if f.frames]
    if not firsts:
        raise CaptureError(f"replay: {session.path} lists no frames; nothing to replay")
    clock = SharedClock()
    origin = min(firsts)
    return {c: ReplayCamera(session, c, clock, origin=origin, speed=speed) for c in sorted(session.frames)}
