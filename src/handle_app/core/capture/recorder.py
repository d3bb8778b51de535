"""The recorder: three cameras into sessions, one capture thread per camera.

Pipeline (nothing a capture thread does waits on disk or encoding)::

    camera 1 --capture thread--\\                             /-- encoder --\\
    camera 2 --capture thread---+-> encode queue (bounded) -+--- encoder ---+-> write queue -> writer
    camera 3 --capture thread--/    (full: newest discarded)                 (bounded)       JPEG + data.xml

Each capture thread reads its camera, counts its drops (sequence and timestamp gaps),
feeds its watchdog (stalls, a camera given up, a measured rate off the granted one:
:mod:`~handle_app.core.capture.watchdog`), puts the frame on the common grid that
follows the cameras' own cadences (:class:`~handle_app.core.capture.matching.SlotMatcher`)
and, while a session records, offers it to the encoders: frame set ``i`` of a session is
slot ``first_slot + i`` of the grid. Every time is on the one recording clock
(:data:`~handle_app.core.capture.clock.CLOCK`). A recorder refuses cameras whose
driver granted another rate than asked, stays open across sessions
(``start_session`` / ``stop_session``), keeps the latest frames for a live view and
takes snapshots of one matched frame set. No Qt here: the GUI wraps it.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

from handle_app.core.capture.clock import CLOCK, RecordingClock
from handle_app.core.capture.drops import DropDetector, DropEvent, DropKind
from handle_app.core.capture.encoder import (
    JPEG_QUALITY,
    EncodedFrame,
    EncodeJob,
    EncoderPool,
    encode_yuyv_jpeg,
    one_opencv_thread,
)
from handle_app.core.capture.faults import CameraFault, FaultKind, FaultLog
from handle_app.core.capture.matching import SlotMatcher
from handle_app.core.capture.queues import BoundedQueue, EndMarker
from handle_app.core.capture.report import DropRecord, IndexRuns, ReportCache, recording_report_bytes
from handle_app.core.capture.session_metadata import camera_extras, check_granted_rates
from handle_app.core.capture.source import FPS, Frame, FrameSource
from handle_app.core.capture.stats import CameraStats, PendingCounter, QueueStats, RecorderStats
from handle_app.core.capture.watchdog import CameraState, CameraWatchdog, WatchdogLimits
from handle_app.core.capture.writer import FLUSH_INTERVAL, SessionWriter, describe_os_error
from handle_app.core.errors import CaptureError, HandleError, SessionError
from handle_app.core.session import CalibrationSet, CameraDescription, Session
from handle_app.core.session.root import CAMERA_IDS

READ_TIMEOUT = 0.1
"""Seconds a capture thread waits for a frame before checking whether to stop."""
RECENT_SLOTS = 36
"""Matched frame sets kept (0.6 s): for snapshots, and for the frames that come while a
session's files are made (they join the session when it starts)."""


@dataclass(frozen=True)
class RecorderOptions:
    """How the recorder runs.

    Attributes:
        fps: the timeline's rate (the cameras' rate).
        encoders: JPEG encoder threads.
        encode_queue: frames waiting for an encoder, at most (90: 1.5 s of three
            cameras, 83 MB of VGA YUYV).
        write_queue: encoded frames waiting for the disk, at most.
        jpeg_quality: of the stored images.
        flush_interval: seconds between data.xml rewrites (what a crash can lose).
        anchor_timeout: seconds ``start_session`` waits for every camera's first frame.
        join_timeout: seconds a stop waits for each thread.
        watchdog: the stall, loss and rate thresholds.
        rate_tolerance: a driver's granted rate this fraction off ``fps`` is refused.
    """

    fps: float = FPS
    encoders: int = 2
    encode_queue: int = 90
    write_queue: int = 60
    jpeg_quality: int = JPEG_QUALITY
    flush_interval: float = FLUSH_INTERVAL
    anchor_timeout: float = 3.0
    join_timeout: float = 10.0
    watchdog: WatchdogLimits = field(default_factory=WatchdogLimits)
    rate_tolerance: float = 0.001


@dataclass(frozen=True)
class RecordingReport:
    """What ``stop_session`` recorded.

    Attributes:
        session: the session folder (valid, openable with ``Session.open``).
        seconds: how long it recorded.
        frame_sets: frame sets spanned (highest index + 1).
        complete: frame sets with a frame of every camera.
        cameras: per-camera counts.
        fault: why recording stopped by itself (disk, camera), None if it was asked to.
        unlisted: images on disk that data.xml does not list (its last update failed).
        faults: every camera fault of the session (stalls, rates, drops, losses).
    """

    session: Path
    seconds: float
    frame_sets: int
    complete: int
    cameras: dict[int, CameraStats]
    fault: str | None = None
    unlisted: int = 0
    faults: tuple[CameraFault, ...] = ()

    @property
    def ok(self) -> bool:
        """Recording ended as asked, no camera fault, nothing lost by the recorder."""
        return self.fault is None and not self.faults and all(c.discarded == 0 for c in self.cameras.values())


@dataclass(frozen=True)
class Snapshot:
    """One matched frame set written as JPEGs: camera -> file."""

    slot: int
    timestamp: float
    files: dict[int, Path]


@dataclass
class _Camera:
    """The mutable state of one camera (its capture thread writes most of it)."""

    id: int
    source: FrameSource
    fps: float
    watchdog: CameraWatchdog
    drops: DropDetector = field(init=False)
    pending: PendingCounter = field(default_factory=PendingCounter)
    lock: threading.Lock = field(default_factory=threading.Lock)
    latest: Frame | None = None
    frames: int = 0
    recorded: int = 0
    written: int = 0
    discarded: int = 0
    collisions: int = 0
    max_deviation: float = 0.0
    last_index: int = -1
    error: str | None = None
    ended: bool = False
    thread: threading.Thread | None = None

    def __post_init__(self) -> None:
        self.drops = DropDetector(fps=self.fps)

    def reset(self) -> None:
        with self.lock:
            self.frames = self.recorded = self.written = self.discarded = self.collisions = 0
            self.max_deviation = 0.0
            self.last_index = -1
            self.drops.sequence_drops = self.drops.timestamp_drops = 0

    def stats(self) -> CameraStats:
        with self.lock:
            return CameraStats(
                camera=self.id,
                device=self.source.info.device,
                frames=self.frames,
                recorded=self.recorded,
                written=self.written,
                dropped=self.drops.total,
                dropped_sequence=self.drops.sequence_drops,
                dropped_timestamp=self.drops.timestamp_drops,
                discarded=self.discarded,
                collisions=self.collisions,
                measured_fps=self.watchdog.measured_fps,
                max_deviation_ms=self.max_deviation * 1e3,
                pending=self.pending.value,
                error=self.error,
                state=self.watchdog.state.value,
            )


@dataclass(eq=False)
class _Recording:
    """One session being recorded."""

    session: Session
    first_slot: int
    started: datetime
    started_at: float
    jobs: BoundedQueue[EncodeJob | EndMarker]
    encoded: BoundedQueue[EncodedFrame | EndMarker]
    encoders: EncoderPool | None = None
    writer: SessionWriter | None = None
    end_slot: int | None = None
    falling_behind: bool = False
    drops: dict[int, list[DropRecord]] = field(default_factory=lambda: {c: [] for c in CAMERA_IDS})
    discards: dict[int, IndexRuns] = field(default_factory=lambda: {c: IndexRuns() for c in CAMERA_IDS})
    stopped: datetime | None = None
    stopped_by: str | None = None
    first_fault: int = 0
    report_cache: ReportCache = field(default_factory=ReportCache)

    def accepts(self, index: int) -> bool:
        if index < 0 or (self.writer is not None and self.writer.failure is not None):
            return False
        return self.end_slot is None or index + self.first_slot < self.end_slot


class Recorder:
    """Records cameras 1-3 (any :class:`FrameSource`) into sessions.

    Use as a context manager or ``open()`` / ``close()``; between them any number of
    ``start_session`` / ``stop_session``. ``stats()`` is a snapshot for a live display.

    Args:
        sources: camera id (1, 2, 3) -> its source.
        options: see :class:`RecorderOptions`.
        clock: the recording clock (the one the sources stamp their frames with).
    """

    def __init__(
        self,
        sources: Mapping[int, FrameSource],
        *,
        options: RecorderOptions | None = None,
        clock: RecordingClock = CLOCK,
    ) -> None:
        if sorted(sources) != list(CAMERA_IDS):
            found = ", ".join(str(c) for c in sorted(sources)) or "none"
            raise CaptureError(f"the recorder needs cameras 1, 2 and 3; it was given {found}")
        self.options = options or RecorderOptions()
        self.clock = clock
        self.faults = FaultLog()
        self._origin = clock.now()
        self._cameras = {
            c: _Camera(
                c,
                sources[c],
                self.options.fps,
                CameraWatchdog(
                    c,
                    sources[c].info.device,
                    self.options.fps,
                    self.faults,
                    origin=lambda: self._origin,
                    limits=self.options.watchdog,
                ),
            )
            for c in CAMERA_IDS
        }
        self.matcher = SlotMatcher(CAMERA_IDS, fps=self.options.fps)
        self._closing = threading.Event()
        self._changed = threading.Condition()
        self._recent: OrderedDict[int, dict[int, Frame]] = OrderedDict()
        self._recording: _Recording | None = None
        self._fault: str | None = None
        self._opened = False
        self._control = threading.Lock()  # start/stop/snapshot one at a time

    # lifecycle ------------------------------------------------------------------------
    def __enter__(self) -> Recorder:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def open(self) -> None:
        """Open and start every camera and its capture thread.

        Every camera is opened first and its granted rate checked; streaming starts
        only when all three are right. OpenCV's thread pool is turned off in this process
        (:func:`~handle_app.core.capture.encoder.one_opencv_thread`).

        Raises:
            CaptureError: a camera cannot be opened or started, or its driver granted
                another rate than :attr:`RecorderOptions.fps` (the others are closed).
        """
        if self._opened:
            return
        one_opencv_thread()
        opened: list[_Camera] = []
        try:
            for camera in self._cameras.values():
                camera.source.open()
                opened.append(camera)
            check_granted_rates(
                {c.id: c.source.info for c in self._cameras.values()},
                self.options.fps,
                self.options.rate_tolerance,
            )
            for camera in self._cameras.values():
                camera.watchdog.device = camera.source.info.device
                camera.watchdog.fps = camera.source.info.fps
                camera.drops = DropDetector(fps=camera.source.info.fps)
                camera.source.start()
        except HandleError:
            for camera in opened:
                camera.source.close()
            raise
        self._origin = self.clock.now()
        self._closing.clear()
        for camera in self._cameras.values():
            camera.thread = threading.Thread(
                target=self._capture, args=(camera,), name=f"capture-{camera.id}"
            )
            camera.thread.daemon = True
            camera.thread.start()
        self._opened = True

    def close(self) -> None:
        """Stop any session, the capture threads and the cameras (joins with timeouts)."""
        if not self._opened:
            return
        if self._recording is not None:
            self.stop_session()
        self._closing.set()
        # the capture threads end within READ_TIMEOUT; only then is the stream stopped, so
        # no read waits on a stream turned off under it (VIDIOC_DQBUF would fail, EINVAL)
        for camera in self._cameras.values():
            if camera.thread is not None:
                camera.thread.join(self.options.join_timeout)
        for camera in self._cameras.values():
            camera.source.stop()
            camera.source.close()
        self._opened = False

    @property
    def session_start(self) -> float:
        """When the current (or last) session started, absolute seconds on :attr:`clock`."""
        return self._origin

    @property
    def recording(self) -> bool:
        """A session is being recorded."""
        return self._recording is not None

    @property
    def fault(self) -> str | None:
        """Why recording cannot go on (a camera failed, the disk failed), else None."""
        recording = self._recording
        if recording is not None and recording.writer is not None and recording.writer.failure:
            return recording.writer.failure
        return self._fault

    @property
    def sources_ended(self) -> bool:
        """Every camera has stopped delivering (finite sources at their end, or failed)."""
        return all(c.ended for c in self._cameras.values())

    def wait(self, timeout: float) -> None:
        """Sleep up to ``timeout`` s, waking early on a fault or when the sources end."""
        with self._changed:
            if self.fault is None and not self.sources_ended:
                self._changed.wait(timeout)

    def latest(self, camera: int) -> Frame | None:
        """The last frame camera ``camera`` delivered (for a live view)."""
        return self._cameras[camera].latest

    # capture threads ----------------------------------------------------------------------
    def _capture(self, camera: _Camera) -> None:
        watchdog = camera.watchdog
        try:
            while not self._closing.is_set():
                timeout = min(READ_TIMEOUT, watchdog.seconds_to_check(self.clock.now()))
                frame = camera.source.read(max(timeout, 0.001))
                if frame is None:
                    if camera.source.finished:
                        break
                    if self._faulted(camera, watchdog.check(self.clock.now())):
                        break
                    continue
                self._faulted(camera, watchdog.frame(frame.timestamp, frame.sequence))
                self._take(camera, frame)
        except HandleError as error:
            self._lose(camera, str(error))
        except Exception as error:  # a bug in a source must not hang the recording
            self._lose(camera, f"{camera.watchdog.name}: {type(error).__name__}: {error}")
        finally:
            camera.ended = True
            with self._changed:
                self._changed.notify_all()

    def _faulted(self, camera: _Camera, faults: list[CameraFault]) -> bool:
        """Note the watchdog's news; True if the camera is given up."""
        if not faults:
            return False
        lost = [f for f in faults if f.kind is FaultKind.LOST]
        if lost:
            camera.error = lost[-1].message
            if self._fault is None:
                self._fault = lost[-1].message
        with self._changed:
            self._changed.notify_all()
        return bool(lost)

    def _lose(self, camera: _Camera, message: str) -> None:
        camera.error = message
        if camera.watchdog.state is not CameraState.LOST:
            camera.watchdog.lose(self.clock.now(), message)
        if self._fault is None:
            self._fault = message

    def _take(self, camera: _Camera, frame: Frame) -> None:
        assignment = self.matcher.assign(camera.id, frame.timestamp, frame.sequence)
        drop = camera.drops.observe(frame.sequence, frame.timestamp)
        with camera.lock:
            camera.frames += 1
            camera.latest = frame
        if assignment is None:
            return
        with self._changed:
            members = self._recent.setdefault(assignment.slot, {})
            members[camera.id] = frame
            while len(self._recent) > RECENT_SLOTS:
                self._recent.popitem(last=False)
            recording = self._recording  # read with the frame kept: see start_session's backlog
            self._changed.notify_all()
        if recording is not None:
            self._offer(camera, recording, assignment.slot, frame, drop=drop, deviation=assignment.deviation)

    def _offer(
        self,
        camera: _Camera,
        recording: _Recording,
        slot: int,
        frame: Frame,
        *,
        drop: DropEvent | None = None,
        deviation: float | None = None,
    ) -> None:
        """Put camera ``camera``'s frame of ``slot`` into the session (if it is the session's)."""
        index = slot - recording.first_slot
        if not recording.accepts(index):
            return
        with camera.lock:
            if deviation is not None:
                camera.max_deviation = max(camera.max_deviation, abs(deviation))
            if drop is not None and camera.last_index >= 0:
                first = max(index - drop.count, camera.last_index + 1)
                if first < index:
                    recording.drops[camera.id].append(DropRecord(first, index - first, drop.kind))
                    if drop.kind is DropKind.SEQUENCE and camera.watchdog.state is CameraState.RUNNING:
                        self._note_drop(camera, frame, index - first)
            if index <= camera.last_index:
                camera.collisions += 1
                return
            camera.last_index = index
            camera.recorded += 1
        camera.pending.add()
        if not recording.jobs.offer(EncodeJob(camera.id, index, frame)):
            camera.pending.remove()
            recording.falling_behind = True
            with camera.lock:
                camera.discarded += 1
                recording.discards[camera.id].add(index)

    def _note_drop(self, camera: _Camera, frame: Frame, count: int) -> None:
        start = frame.timestamp - count / camera.watchdog.fps
        self.faults.add(
            CameraFault(
                camera.id,
                FaultKind.DROP,
                start,
                start - self._origin,
                f"{camera.watchdog.name} lost {count} frame{'s' if count > 1 else ''} (a gap in its driver's "
                "sequence counter); those frame sets lack it",
                duration=count / camera.watchdog.fps,
                reported=frame.timestamp,
            )
        )

    # sessions ---------------------------------------------------------------------------
    def start_session(
        self, path: str | Path, calibration: CalibrationSet, *, name: str | None = None, description: str = ""
    ) -> Session:
        """Create the session at ``path`` and record into it until ``stop_session``.

        Raises:
            SessionExistsError: ``path`` holds something already (nothing is touched).
            SessionError: the folder cannot be created or written.
            CaptureError: not open, already recording, a camera has failed, or a camera
                delivered no frame within ``anchor_timeout``.
        """
        with self._control:
            if not self._opened:
                raise CaptureError("the recorder is not open; open() it first")
            if self._recording is not None:
                raise CaptureError(
                    f"already recording {self._recording.session.path}; stop that session first"
                )
            if self._fault is not None:
                raise CaptureError(self._fault)
            self._wait_anchored()
            # the first frame set: the first tick whose frames (at most half a period early)
            # all come after this moment, so no camera misses it; the frames that come while
            # the session's files are made wait in the recent slots (see the backlog below)
            now = self.clock.now()  # the session's start: its fault times count from here
            first_slot = self.matcher.slot_at(now + 0.6 * self.matcher.period)
            cameras = []
            for camera in self._cameras.values():
                info = camera.source.info
                described = CameraDescription.default(camera.id, device=info.device, fps=info.fps)
                described.width, described.height = info.width, info.height
                described.extras = camera_extras(info, camera.source.controls())
                cameras.append(described)
            try:
                session = Session.create(
                    path,
                    calibration,
                    name=name,
                    description=description,
                    cameras=cameras,
                    created=self.clock.datetime(now),
                )
            except OSError as error:
                raise SessionError(
                    f"{path}: cannot create the session: {describe_os_error(error)}"
                ) from error
            for camera in self._cameras.values():
                camera.reset()
            self._origin = now
            recording = _Recording(
                session=session,
                first_slot=self.matcher.slot_at(now),
                started=self.clock.datetime(now),
                started_at=now,
                first_fault=len(self.faults),
                jobs=BoundedQueue(self.options.encode_queue),
                encoded=BoundedQueue(self.options.write_queue),
            )
            recording.encoders = EncoderPool(
                recording.jobs,
                recording.encoded,
                lost=lambda job: self._lost(recording, job.camera, job.index),
                workers=self.options.encoders,
                quality=self.options.jpeg_quality,
            )
            recording.writer = SessionWriter(
                session,
                recording.encoded,
                written=self._written,
                discarded=lambda item: self._lost(recording, item.camera, item.index),
                report=lambda: self._report_bytes(recording),
                flush_interval=self.options.flush_interval,
            )
            recording.encoders.start()
            recording.writer.start()
            with self._changed:
                # frames kept since the request join the session in slot order before any
                # newer frame (a capture thread reads the recording under this lock)
                kept = sorted(self._recent)
                recording.first_slot = max(first_slot, kept[0]) if kept else first_slot
                self._recording = recording
                for slot in kept:
                    for camera_id, frame in sorted(self._recent[slot].items()):
                        self._offer(self._cameras[camera_id], recording, slot, frame)
            return session

    def _wait_anchored(self) -> None:
        deadline = self.clock.now() + self.options.anchor_timeout
        with self._changed:
            while not self.matcher.anchored and self._fault is None:
                remaining = deadline - self.clock.now()
                if remaining <= 0 or self.sources_ended:
                    break
                self._changed.wait(remaining)
        if self._fault is not None:
            raise CaptureError(self._fault)
        if not self.matcher.anchored:
            silent = [c for c in self._cameras.values() if c.frames == 0]
            names = ", ".join(f"camera {c.id} ({c.source.info.device})" for c in silent) or "a camera"
            raise CaptureError(
                f"{names} delivered no frame in {self.options.anchor_timeout:g} s; check its cable and "
                "that no other program uses it"
            )

    def _written(self, item: EncodedFrame) -> None:
        camera = self._cameras[item.camera]
        camera.pending.remove()
        with camera.lock:
            camera.written += 1

    def _lost(self, recording: _Recording, camera_id: int, index: int) -> None:
        camera = self._cameras[camera_id]
        camera.pending.remove()
        with camera.lock:
            camera.discarded += 1
            recording.discards[camera_id].add(index)

    def stop_session(self) -> RecordingReport:
        """Finish the session: the frames queued are written, data.xml and recording.xml final.

        Raises:
            CaptureError: no session is being recorded.
        """
        with self._control:
            recording = self._recording
            if recording is None:
                raise CaptureError("no session is being recorded")
            assert recording.encoders is not None and recording.writer is not None
            recording.end_slot = self.matcher.slot_at(self.clock.now()) + 1
            # frames of the last slots may still be on their way from lagging cameras
            self._closing.wait(3 * self.matcher.period)
            fault = self.fault
            recording.stopped_by = fault or "request"
            self._recording = None
            if not recording.encoders.finish(self.options.join_timeout):
                recording.encoders.abort(self.options.join_timeout)
            recording.stopped = self.clock.datetime()
            recording.writer.finish(self.options.join_timeout)
            fault = recording.writer.failure or fault
            seconds = self.clock.now() - recording.started_at
            by_index: dict[int, int] = {}
            for camera_id, records in recording.writer.frame_records().items():
                recording.session.frames[camera_id].frames = records  # also if the writer is still busy
                for record in records:
                    by_index[record.index] = by_index.get(record.index, 0) + 1
            return RecordingReport(
                session=recording.session.path,
                seconds=seconds,
                frame_sets=(max(by_index) + 1) if by_index else 0,
                complete=sum(1 for n in by_index.values() if n == len(CAMERA_IDS)),
                cameras={c: cam.stats() for c, cam in self._cameras.items()},
                fault=fault,
                unlisted=recording.writer.unlisted,
                faults=tuple(self.faults.since(recording.first_fault)),
            )

    def _report_bytes(self, recording: _Recording) -> bytes:
        return recording_report_bytes(
            started=recording.started,
            stopped=recording.stopped,
            fps=self.options.fps,
            stopped_by=recording.stopped_by,
            cameras={c: cam.stats() for c, cam in self._cameras.items()},
            drops={c: list(d) for c, d in recording.drops.items()},
            discards={c: d.snapshot() for c, d in recording.discards.items()},
            faults=self.faults.since(recording.first_fault),
            cache=recording.report_cache,
        )

    # live ---------------------------------------------------------------------------------
    def stats(self) -> RecorderStats:
        """A snapshot of every counter (cheap; poll it a few times a second)."""
        recording = self._recording
        empty = QueueStats(0, 0, 0)
        seconds = self.clock.now() - recording.started_at if recording else 0.0
        return RecorderStats(
            recording=recording is not None,
            session=str(recording.session.path) if recording else None,
            seconds=seconds,
            frame_sets=max((c.last_index + 1 for c in self._cameras.values()), default=0) if recording else 0,
            cameras={c: cam.stats() for c, cam in self._cameras.items()},
            encode_queue=recording.jobs.stats() if recording else empty,
            write_queue=recording.encoded.stats() if recording else empty,
            falling_behind=bool(recording and recording.falling_behind),
            fault=self.fault,
            faults=tuple(self.faults.since(recording.first_fault if recording else 0)),
            writer_busy_seconds=recording.writer.busy_seconds if recording and recording.writer else 0.0,
            writer_cpu_seconds=recording.writer.cpu_seconds if recording and recording.writer else 0.0,
        )

    def latest_frame_set(
        self, *, after: int = -1, timeout: float = 0.0
    ) -> tuple[int, dict[int, Frame]] | None:
        """The newest frame set with a frame of every camera on a slot after ``after``: (slot,
        camera -> frame), waiting up to ``timeout`` s for one; None if none came.

        The frames are the ones the recorder keeps (never copied, never to be written to);
        a caller never holds up a capture thread (live displays, the live hand).
        """
        deadline = self.clock.now() + timeout
        with self._changed:
            while True:
                complete = [s for s, m in self._recent.items() if s > after and len(m) == len(CAMERA_IDS)]
                remaining = deadline - self.clock.now()
                if complete or remaining <= 0:
                    break
                self._changed.wait(remaining)
            if not complete:
                return None
            slot = complete[-1]
            return slot, dict(self._recent[slot])

    def snapshot(self, folder: str | Path, *, timeout: float = 1.0, quality: int = JPEG_QUALITY) -> Snapshot:
        """Write the three frames of the latest complete frame set as JPEGs into ``folder``.

        Files are ``SLOT_cam_N.jpg`` (the slot on the recorder's timeline); an existing
        file is never overwritten.

        Raises:
            CaptureError: no complete frame set came within ``timeout`` s, or ``folder``
                cannot be written.
        """
        folder = Path(folder)
        latest = self.latest_frame_set(timeout=timeout)
        if latest is None:
            raise CaptureError(f"no frame set with all three cameras came within {timeout:g} s; no snapshot")
        slot, frames = latest
        files: dict[int, Path] = {}
        try:
            folder.mkdir(parents=True, exist_ok=True)
            for camera_id, frame in sorted(frames.items()):
                path = folder / f"{slot:08d}_cam_{camera_id}.jpg"
                with path.open("xb") as handle:
                    handle.write(encode_yuyv_jpeg(frame.data, quality))
                files[camera_id] = path
        except FileExistsError as error:
            raise CaptureError(f"{error.filename}: a snapshot of this frame set exists already") from error
        except OSError as error:
            raise CaptureError(f"{folder}: cannot write the snapshot: {describe_os_error(error)}") from error
        return Snapshot(slot, frames[2].timestamp, files)
