"""The one session model every tab shares: the open session and the current frame set.

A ``QObject`` around the core :class:`~handle_app.core.session.Session`. It loads
core data (outputs, images, calibration projections) and computes nothing itself;
widgets bind to its signals:

- ``session_changed``: another session was opened (or the same one reloaded).
- ``frame_changed(int)``: the current frame set changed.
- ``outputs_changed``: the session's ``output/`` files changed (after processing).
"""

from __future__ import annotations

from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, Signal

from handle_app.core.errors import CalibrationError, HandleError, ImageError
from handle_app.core.imaging.decode import read_image
from handle_app.core.session import HandConfiguration, Session, SessionIssue, Severity
from handle_app.core.session.trajectories import SessionTrajectories, load_trajectories, session_frame_rate
from handle_app.core.stereo.projection import CameraProjection, RectifiedPairView, camera_projections

IMAGE_CACHE_FRAME_SETS = 24  # 3 x 0.9 MB each
OUTPUT_CACHE_FRAME_SETS = 64
DEFAULT_FPS = 60.0
CAMERAS = (1, 2, 3)


@dataclass(frozen=True, eq=False)
class CameraImage:
    """One camera's image of a frame set, or why there is none.

    Attributes:
        camera: 1, 2 or 3. image: (H, W, 3) uint8 BGR, or None. problem: why not.
    """

    camera: int
    image: np.ndarray | None
    problem: str | None = None


@dataclass(frozen=True)
class OutputState:
    """A frame set's output: the configuration, or why there is none."""

    frame: int
    config: HandConfiguration | None
    problem: str | None = None

    @property
    def processed(self) -> bool:
        """An output file exists and was read."""
        return self.config is not None


class _Lru(OrderedDict[int, object]):
    def __init__(self, size: int) -> None:
        super().__init__()
        self.size = size

    def get_or(self, key: int, make: object) -> object:
        if key in self:
            self.move_to_end(key)
            return self[key]
        value = make() if callable(make) else make
        self[key] = value
        while len(self) > self.size:
            self.popitem(last=False)
        return value


class SessionModel(QObject):
    """The open session, its current frame set, and the data the tabs show of it."""

    session_changed = Signal()
    frame_changed = Signal(int)
    outputs_changed = Signal()

    def __init__(self, parent: QObject | None = None, *, image_cache: int = IMAGE_CACHE_FRAME_SETS) -> None:
        super().__init__(parent)
        self._session: Session | None = None
        self._frames: list[int] = []
        self._current: int | None = None
        self._issues: list[SessionIssue] = []
        self._trajectories: SessionTrajectories | None = None
        self._projections: dict[int, CameraProjection] = {}
        self._rectified: dict[int, RectifiedPairView | str] | None = None
        self._images = _Lru(image_cache)
        self._outputs = _Lru(OUTPUT_CACHE_FRAME_SETS)
        self._fps = DEFAULT_FPS
        self._decoders = ThreadPoolExecutor(max_workers=len(CAMERAS), thread_name_prefix="decode")

    # the session -------------------------------------------------------------
    @property
    def session(self) -> Session | None:
        """The open session, or None."""
        return self._session

    def open(self, path: str | Path) -> Session:
        """Open the session at ``path`` and make it current.

        Raises:
            HandleError: the folder is not a session or a file is broken (the
                ``SessionFormatError`` names it); the previous session stays open.
        """
        session = Session.open(path)
        self.set_session(session)
        return session

    def set_session(self, session: Session | None) -> None:
        """Make ``session`` the current one (None closes it); the first frame set becomes current."""
        self._session = session
        self._frames = session.frame_set_indices() if session is not None else []
        self._issues = session.check() if session is not None else []
        self._projections = camera_projections(session.calibration) if session is not None else {}
        self._rectified = None
        self._images.clear()
        self._outputs.clear()
        self._fps = (session_frame_rate(session) if session is not None else None) or DEFAULT_FPS
        self._trajectories = load_trajectories(session) if session is not None else None
        self._current = self._frames[0] if self._frames else None
        self.session_changed.emit()
        if self._current is not None:
            self.frame_changed.emit(self._current)

    @property
    def issues(self) -> list[SessionIssue]:
        """What ``Session.check()`` found when the session was opened."""
        return list(self._issues)

    @property
    def error_count(self) -> int:
        """Issues of severity error."""
        return sum(1 for issue in self._issues if issue.severity is Severity.ERROR)

    @property
    def frames(self) -> list[int]:
        """The session's frame-set indices, ascending."""
        return list(self._frames)

    @property
    def fps(self) -> float:
        """The session's frame rate (from its timestamps), for playback."""
        return self._fps

    # the current frame set -------------------------------------------------------
    @property
    def current_frame(self) -> int | None:
        """The current frame-set index, or None without a session (or frames)."""
        return self._current

    @property
    def current_position(self) -> int | None:
        """Position of the current frame set in :attr:`frames`."""
        return None if self._current is None else self._frames.index(self._current)

    def set_frame(self, frame: int) -> None:
        """Make frame set ``frame`` current (the nearest existing one at or before it)."""
        if not self._frames:
            return
        row = int(np.searchsorted(self._frames, frame, side="right")) - 1
        self.set_position(row)

    def set_position(self, position: int) -> None:
        """Make the frame set at ``position`` of :attr:`frames` current (clamped)."""
        if not self._frames:
            return
        frame = self._frames[min(max(position, 0), len(self._frames) - 1)]
        if frame != self._current:
            self._current = frame
            self.frame_changed.emit(frame)

    def step(self, delta: int) -> None:
        """Move ``delta`` frame sets on (negative: back), stopping at either end."""
        if self.current_position is not None:
            self.set_position(self.current_position + delta)

    # core data -----------------------------------------------------------------
    def output(self, frame: int | None = None) -> OutputState:
        """The output of frame set ``frame`` (default: the current one)."""
        frame = self._current if frame is None else frame
        if self._session is None or frame is None:
            return OutputState(-1, None, "no session is open")
        session = self._session

        def read() -> OutputState:
            try:
                config = session.read_output(frame)
            except HandleError as exc:
                return OutputState(frame, None, str(exc))
            if config is None:
                return OutputState(frame, None, f"frame set {frame} is not processed")
            return OutputState(frame, config)

        state = self._outputs.get_or(frame, read)
        assert isinstance(state, OutputState)
        return state

    def images(self, frame: int | None = None) -> dict[int, CameraImage]:
        """Camera -> its decoded image of frame set ``frame`` (LRU-cached per frame set)."""
        frame = self._current if frame is None else frame
        if self._session is None or frame is None:
            return {}
        session = self._session

        frame_set = session.frame_set(frame)

        def read_one(camera: int) -> CameraImage:
            record = frame_set.frames.get(camera)
            if record is None:
                return CameraImage(camera, None, f"camera {camera} has no frame {frame}")
            label = session.image_label(camera, record)
            try:
                return CameraImage(camera, read_image(session.image_path(camera, record), label=label))
            except (ImageError, OSError) as exc:
                return CameraImage(camera, None, str(exc))

        def read() -> dict[int, CameraImage]:
            # OpenCV's decoder releases the GIL: the three cameras decode in parallel
            return dict(zip(CAMERAS, self._decoders.map(read_one, CAMERAS), strict=True))

        images = self._images.get_or(frame, read)
        assert isinstance(images, dict)
        return images

    @property
    def projections(self) -> dict[int, CameraProjection]:
        """Camera -> its projection (lens and pose from the session's calibration)."""
        return dict(self._projections)

    def rectified_pair(self, pair: int) -> RectifiedPairView | str:
        """Pair ``pair``'s display rectification, or why it cannot be rectified."""
        if self._session is None:
            return "no session is open"
        if self._rectified is None:
            self._rectified = {}
            for pair_id, stereo in self._session.calibration.stereo.items():
                try:
                    self._rectified[pair_id] = RectifiedPairView.from_calibration(pair_id, stereo)
                except CalibrationError as exc:
                    self._rectified[pair_id] = str(exc)
        return self._rectified.get(pair, f"the session has no stereo pair {pair}")

    @property
    def trajectories(self) -> SessionTrajectories | None:
        """Every output of the session as arrays over its frame sets."""
        return self._trajectories

    @property
    def processed_count(self) -> int:
        """Frame sets with a readable output."""
        return self._trajectories.processed_count if self._trajectories is not None else 0

    def reload_outputs(self) -> None:
        """Re-read ``output/`` (after processing) and tell the widgets."""
        if self._session is None:
            return
        self._outputs.clear()
        self._trajectories = load_trajectories(self._session)
        self.outputs_changed.emit()
