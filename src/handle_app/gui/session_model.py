"""The one session model every tab shares: the open session and the current frame set.

A ``QObject`` around the core :class:`~handle_app.core.session.Session`. It loads
core data (outputs, images, calibration projections) and computes nothing itself;
widgets bind to its signals:

- ``session_changed``: another session was opened (or the same one reloaded).
- ``frame_changed(int)``: the current frame set changed.
- ``outputs_changed``: the session's ``output/`` files changed (after processing), or
  more of them is known: a session whose results index is stale or missing opens at
  once and its trajectories fill in as a background thread reads the files.
"""

from __future__ import annotations

import gc
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Generic, TypeVar

import numpy as np
from PySide6.QtCore import QObject, Signal

from handle_app.core.errors import CalibrationError, HandleError, ImageError
from handle_app.core.imaging.decode import read_image
from handle_app.core.pipeline.results_index import ResultsIndex, refresh_results_index, session_trajectories
from handle_app.core.progress import EtaEstimator
from handle_app.core.session import FrameSet, HandConfiguration, Session, SessionIssue, Severity
from handle_app.core.session.session import StaleResults
from handle_app.core.session.trajectories import SessionTrajectories, frame_set_times, session_frame_rate
from handle_app.core.stereo.projection import CameraProjection, RectifiedPairView, camera_projections

IMAGE_CACHE_MB = 64.0
"""Decoded images kept by :meth:`SessionModel.images` (a frame set of three is 2.8 MB)."""
OUTPUT_CACHE_FRAME_SETS = 64
MB = 1024 * 1024
FILL_INTERVAL_S = 0.5
"""How often the trajectories are re-made while stale output files are read."""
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


K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


class BoundedLru(Generic[K, V]):
    """A least-recently-used cache holding at most ``capacity`` units of ``size_of(value)``.

    With ``size_of`` giving bytes the bound is memory, so a long session stays flat;
    with the default (1 per value) it is a count. A value larger than the whole
    capacity is not kept.
    """

    def __init__(self, capacity: float, *, size_of: Callable[[V], float] = lambda _value: 1) -> None:
        self.capacity = capacity
        self._size_of = size_of
        self._items: OrderedDict[K, tuple[V, float]] = OrderedDict()
        self._total = 0.0

    def __len__(self) -> int:
        return len(self._items)

    def __contains__(self, key: object) -> bool:
        return key in self._items

    def __iter__(self) -> Iterator[K]:
        """Keys, least recently used first."""
        return iter(list(self._items))

    @property
    def total(self) -> float:
        """The units held (bytes for an image cache)."""
        return self._total

    def keys(self) -> list[K]:
        """Keys, least recently used first."""
        return list(self._items)

    def get(self, key: K) -> V | None:
        """The value of ``key`` (now the most recently used), or None."""
        item = self._items.get(key)
        if item is None:
            return None
        self._items.move_to_end(key)
        return item[0]

    def put(self, key: K, value: V) -> None:
        """Keep ``value`` under ``key``, dropping the least recently used beyond the capacity."""
        self.pop(key)
        size = float(self._size_of(value))
        if size > self.capacity:
            return
        self._items[key] = (value, size)
        self._total += size
        while self._total > self.capacity:
            _key, (_value, dropped) = self._items.popitem(last=False)
            self._total -= dropped

    def pop(self, key: K) -> V | None:
        """Forget ``key``; its value, or None."""
        item = self._items.pop(key, None)
        if item is None:
            return None
        self._total -= item[1]
        return item[0]

    def get_or(self, key: K, make: Callable[[], V]) -> V:
        """The value of ``key``, made with ``make()`` and kept if it is not held."""
        value = self.get(key)
        if value is None:
            value = make()
            self.put(key, value)
        return value

    def clear(self) -> None:
        """Forget everything."""
        self._items.clear()
        self._total = 0.0


def _images_nbytes(images: dict[int, CameraImage]) -> int:
    return sum(image.image.nbytes for image in images.values() if image.image is not None)


class _IndexRefresh:
    """Brings a session's results index up to date on a thread of its own.

    ``on_progress`` and ``on_done`` are called on that thread (the model relays them
    to the GUI thread by a queued signal); :meth:`stop` makes the thread end soon.
    """

    def __init__(self, session: Session, on_progress: Callable[[ResultsIndex, bool, int, int], None]) -> None:
        self._stop = threading.Event()
        self._on_progress = on_progress
        self._last = 0.0
        self._thread = threading.Thread(target=self._run, args=(session,), name="results-index", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Ask the thread to end (it returns after the file it is reading)."""
        self._stop.set()

    def _run(self, session: Session) -> None:
        index = refresh_results_index(session, progress=self._progress, stop_requested=self._stop.is_set)
        if not self._stop.is_set():
            self._on_progress(index, True, 0, 0)

    def _progress(self, done: int, total: int, index: ResultsIndex) -> None:
        now = time.monotonic()
        if now - self._last >= FILL_INTERVAL_S and not self._stop.is_set():
            self._last = now
            self._on_progress(index, False, done, total)


def _stale_results(session: Session | None) -> StaleResults | None:
    if session is None:
        return None
    try:
        return session.stale_results()
    except HandleError:  # an unreadable manifest: Session.check lists it
        return None


class SessionModel(QObject):
    """The open session, its current frame set, and the data the tabs show of it."""

    session_changed = Signal()
    frame_changed = Signal(int)
    outputs_changed = Signal()
    fill_gaps_changed = Signal(int)
    _index_progress = Signal(object, object, bool, int, int)  # session, ResultsIndex, complete, done, total

    def __init__(self, parent: QObject | None = None, *, image_cache_mb: float = IMAGE_CACHE_MB) -> None:
        super().__init__(parent)
        self._session: Session | None = None
        self._frames: list[int] = []
        self._current: int | None = None
        self._issues: list[SessionIssue] = []
        self._trajectories: SessionTrajectories | None = None
        self._fill_gaps = 0
        self._shown: tuple[SessionTrajectories, int, SessionTrajectories] | None = None  # (read, gap, shown)
        self._stale: StaleResults | None = None
        self._projections: dict[int, CameraProjection] = {}
        self._rectified: dict[int, RectifiedPairView | str] | None = None
        self._images: BoundedLru[int, dict[int, CameraImage]] = BoundedLru(
            image_cache_mb * MB, size_of=_images_nbytes
        )
        self._outputs: BoundedLru[int, OutputState] = BoundedLru(OUTPUT_CACHE_FRAME_SETS)
        self._fps = DEFAULT_FPS
        self._times = np.zeros(0)
        self._decoders = ThreadPoolExecutor(max_workers=len(CAMERAS), thread_name_prefix="decode")
        self._refresh: _IndexRefresh | None = None
        self.results_reading: tuple[int, int] | None = None
        """(done, total) of the output files being read into the results index, None when none are."""
        self.results_reading_left: float | None = None
        """Seconds the reading has left (the core's estimate), None before it is known."""
        self._reading_eta = EtaEstimator()
        self._index_progress.connect(self._on_index_progress)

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
        # missing images only: opening a large session stays quick (processing names the
        # unusable ones in their frame sets' output; `handle-app check` lists them)
        self._issues = session.check(headers=False) if session is not None else []
        self._projections = camera_projections(session.calibration) if session is not None else {}
        self._rectified = None
        self._images.clear()
        self._outputs.clear()
        self._fps = (session_frame_rate(session) if session is not None else None) or DEFAULT_FPS
        self._times = (
            frame_set_times(session, np.asarray(self._frames)) if session is not None else np.zeros(0)
        )
        self._load_results()
        self._stale = _stale_results(session)
        self._current = self._frames[0] if self._frames else None
        self.session_changed.emit()
        if self._current is not None:
            self.frame_changed.emit(self._current)
        # what is loaded now lives as long as the session: keep it out of the cyclic
        # collector's full passes (one of ~40 ms fell mid-scrub, bench_viewer.py);
        # the previous session's objects are unfrozen first, so their cycles are freed
        gc.unfreeze()
        gc.collect()
        gc.freeze()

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
    def times(self) -> np.ndarray:
        """(F,) seconds from the first frame set to each of :attr:`frames` (its timestamps)."""
        return self._times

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
    def frame_set(self, frame: int | None = None) -> FrameSet | None:
        """Frame set ``frame`` (default: the current one): each camera's record; None if absent."""
        frame = self._current if frame is None else frame
        if self._session is None or frame is None:
            return None
        try:
            return self._session.frame_set(frame)
        except KeyError:
            return None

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

        return self._outputs.get_or(frame, read)

    def images(self, frame: int | None = None) -> dict[int, CameraImage]:
        """Camera -> its decoded image of frame set ``frame`` (LRU-cached, bounded in MB).

        Decodes on the calling thread; the viewer prepares its images in the background
        (:class:`~handle_app.gui.viewer.frame_images.FrameImageLoader`).
        """
        frame = self._current if frame is None else frame
        if self._session is None or frame is None:
            return {}
        session = self._session
        frame_set = self.frame_set(frame)
        if frame_set is None:
            return {}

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

        return self._images.get_or(frame, read)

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
        """Every output of the session as arrays over its frame sets, gaps of up to
        :attr:`fill_gaps` frame sets filled (the core's gap filling; ``filled`` marks them)."""
        read = self._trajectories
        if read is None or self._fill_gaps <= 0:
            return read
        from handle_app.core.export.trajectory_gaps import fill_trajectory_gaps  # noqa: PLC0415 (scipy: when asked)

        if self._shown is None or self._shown[0] is not read or self._shown[1] != self._fill_gaps:
            self._shown = (read, self._fill_gaps, fill_trajectory_gaps(read, self._fill_gaps))
        return self._shown[2]

    @property
    def fill_gaps(self) -> int:
        """The longest gap (frame sets) the trajectories are filled across; 0: none."""
        return self._fill_gaps

    def set_fill_gaps(self, frame_sets: int) -> None:
        """Fill gaps of up to ``frame_sets`` in the trajectories shown (0: off); tell the widgets."""
        frame_sets = max(0, int(frame_sets))
        if frame_sets != self._fill_gaps:
            self._fill_gaps = frame_sets
            self.fill_gaps_changed.emit(frame_sets)

    @property
    def stale_results(self) -> StaleResults | None:
        """The results made with other calibration, thresholds or hand dimensions than the
        session's now (None: all current, or nothing tells)."""
        return self._stale

    @property
    def processed_count(self) -> int:
        """Frame sets with a readable output."""
        return self._trajectories.processed_count if self._trajectories is not None else 0

    @property
    def loading_results(self) -> bool:
        """Output files are still being read into the trajectories (they fill in)."""
        return self._refresh is not None

    def reload_outputs(self) -> None:
        """Re-read ``output/`` (after processing) and tell the widgets."""
        if self._session is None:
            return
        self._outputs.clear()
        self._load_results()
        self._stale = _stale_results(self._session)
        self.outputs_changed.emit()

    def _load_results(self) -> None:
        """Trajectories from the results index where it is up to date; else start reading
        the stale files in the background and show what is known meanwhile."""
        if self._refresh is not None:
            self._refresh.stop()
            self._refresh = None
        self.results_reading, self.results_reading_left = None, None
        session = self._session
        if session is None:
            self._trajectories = None
            return
        frames = np.asarray(self._frames, dtype=np.int64)
        index = refresh_results_index(session, stop_requested=lambda: True)  # rows still valid, no reading
        self._trajectories = session_trajectories(index, frames)
        if np.any(index.pending):
            self.results_reading = (0, 0)
            self._reading_eta = EtaEstimator()
            self._refresh = _IndexRefresh(
                session,
                lambda found, complete, done, total: self._index_progress.emit(
                    session, found, complete, done, total
                ),
            )

    def _on_index_progress(
        self, session: Session, index: ResultsIndex, complete: bool, done: int, total: int
    ) -> None:
        if session is not self._session:
            return
        if complete:
            self._refresh = None
            self.results_reading, self.results_reading_left = None, None
        else:
            self.results_reading = (done, total)
            self.results_reading_left = self._reading_eta.update(done, total)
        self._trajectories = session_trajectories(index, np.asarray(self._frames, dtype=np.int64))
        self.outputs_changed.emit()
