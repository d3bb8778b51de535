"""The hand live from the cameras: the newest frame set through the whole pipeline, latest-wins.

Worker processes (:data:`WORKERS`) run the image, stereo and hand stages
(:class:`~handle_app.core.pipeline.image_stage.FrameStage`,
:class:`~handle_app.core.hand.handed_reconstruction.HandedReconstructor`), each on one frame set
at a time. Each worker has a feeder thread in the driver that asks the frame-set source for a
frame set newer than the last one sent to any worker (the recorder's
:meth:`~handle_app.core.capture.recorder.Recorder.latest_frame_set`, which only hands out frames
it keeps anyway), copies its three YUYV frames into the worker's shared memory and tells the
worker; it sends that worker the next frame set only once it has answered, so the frame sets
that came meanwhile are skipped (latest-wins). The workers take turns a share of a round trip
apart, so their hands come evenly spaced; a hand that comes after a newer one is left out
(``stale``), the hand never goes back in time. On two cores a worker's frame set waits for a
core while the recording runs (its wall time far above its CPU time): a second worker works
meanwhile, so the rate is bound by the cores left over, not by one worker's round trip. Each
worker keeps the hand stage's state (tracks, bone lengths) of the frame sets it saw; on the
synthetic loop two alternating states put the joints within 0.15 mm of one state's.
Nothing here waits on the recorder or makes it wait, and the workers run at a lower priority
than the recording (``os.nice``), so when the machine is short of time the live hand slows
down, never the recording. Beyond that, ``hold()`` stops the feeding while it is True: with a
recorder (:meth:`LiveHand.for_recorder`) while frames wait for the JPEG encoders, so the
encoders (and the window's drawing of the hand) get the cores back before a frame could be
discarded.

No Qt here: the GUI polls :meth:`LiveHand.latest` and :meth:`LiveHand.stats` on its timer, and
may be told of each result as it arrives (``on_result``, called on the feeder thread), so that it
draws the hand at the rate the hands come rather than at its timer's.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from multiprocessing.shared_memory import SharedMemory
from typing import cast

import cv2
import numpy as np

from handle_app.core.capture.recorder import Recorder
from handle_app.core.capture.source import Frame
from handle_app.core.errors import HandleError
from handle_app.core.hand.handed_reconstruction import HandedReconstructor
from handle_app.core.imaging.decode import yuyv_to_bgr
from handle_app.core.imaging.segmentation import DEFAULT_PARAMETERS, ImagingParameters
from handle_app.core.memory import reuse_freed_memory
from handle_app.core.pipeline.image_stage import FrameStage
from handle_app.core.processes import process_context
from handle_app.core.session import CalibrationSet, HandConfiguration

CAMERAS = (1, 2, 3)
WAIT_S = 0.25
"""Seconds the feeder waits for a frame set or an answer before looking whether to stop."""
START_TIMEOUT_S = 30.0
"""Seconds the worker may take to start (imports, the stereo rig) before it counts as failed."""
HOLD_S = 0.05
"""Seconds the feeder waits while ``hold()`` is True before asking again."""
MAX_ENCODE_BACKLOG = 0.1
"""With a recorder: the share of its encode queue (frames waiting for a JPEG encoder) filled at
which the live hand holds."""
MAX_WRITE_BACKLOG = 0.5
"""With a recorder: the share of its write queue (JPEGs waiting for the disk) filled at which the
live hand holds."""
WORKER_NICENESS = 10
"""The workers' priority below the recording's."""
WORKERS = 2
"""Worker processes, each on a frame set of its own (one: a worker's round trip bounds the rate)."""
RATE_WINDOW_S = 2.0
"""Seconds of results the rate is measured over."""
TURN_SHARE = 0.75
"""With several workers: a worker starts a frame set no sooner than this share of a mean round
trip, divided by the workers, after the last start (their hands come evenly spaced)."""

FrameSetSource = Callable[[int, float], "tuple[int, Mapping[int, Frame]] | None"]
"""``source(after, timeout)``: the newest complete frame set on a slot after ``after`` as
(slot, camera -> frame), waiting up to ``timeout`` s; None if none came."""


_Answer = tuple[int, HandConfiguration, dict[int, int], float, float]
"""The worker's answer: slot, configuration, markers per camera, seconds, CPU seconds."""


@dataclass(frozen=True, eq=False)
class LiveHandResult:
    """One frame set's hand.

    Attributes:
        slot: the frame set's slot on the recorder's timeline.
        timestamp: its capture time (Unix s).
        configuration: the hand stage's result (``frame`` is the slot).
        markers_per_camera: blobs found per camera.
        seconds: the worker's time for it.
        latency: seconds from capture to the result's arrival.
        cpu_seconds: the worker's CPU time for it (``seconds`` less the time it waited for a
            core: ``seconds`` far above it means the worker was short of CPU, not slow).
    """

    slot: int
    timestamp: float
    configuration: HandConfiguration
    markers_per_camera: dict[int, int]
    seconds: float
    latency: float
    cpu_seconds: float = 0.0


@dataclass(frozen=True)
class LiveHandStats:
    """The live hand's counters.

    Attributes:
        running: the workers answer. processed: frame sets reconstructed.
        skipped: newer frame sets came while one was in work (latest-wins).
        failed: frame sets the worker could not reconstruct; problem: the last one's reason.
        held: times the feeder held back for the recording (``hold()``).
        stale: hands that came after a newer one's (left out: the hand never goes back).
        rate: results per second over the last couple of seconds.
        latency: mean seconds from capture to result over the same window.
        error: why the live hand stopped, else None.
        work, cpu: the worker's mean seconds and CPU seconds per result over the same window
            (the rate is bound by the worker where ``1 / work`` is near it; ``work`` far above
            ``cpu``: the worker waits for a core).
    """

    running: bool
    processed: int
    skipped: int
    rate: float
    latency: float
    failed: int = 0
    problem: str | None = None
    error: str | None = None
    held: int = 0
    work: float = 0.0
    cpu: float = 0.0
    stale: int = 0


@dataclass
class _Counters:
    processed: int = 0
    skipped: int = 0
    failed: int = 0
    problem: str | None = None
    held: int = 0
    stale: int = 0
    arrivals: deque[tuple[float, float, float, float]] = field(default_factory=deque)
    """(monotonic, latency, worker seconds, worker CPU seconds) of each result in the window."""
    round_trips: deque[float] = field(default_factory=lambda: deque(maxlen=8))
    """Seconds from sending a frame set to its answer, the last few (any worker)."""
    last_sent: int = -1
    """The newest slot sent to a worker."""
    sent_at: float = 0.0
    """When it was sent (monotonic)."""


@dataclass(eq=False)
class _Worker:
    """One worker process, its end of the pipe, its shared memory and its feeder thread."""

    process: BaseProcess
    connection: Connection
    memory: SharedMemory | None = None
    thread: threading.Thread | None = None


def _worker(connection: Connection, calibration: CalibrationSet, parameters: ImagingParameters) -> None:
    """The worker process: answers each (slot, timestamp, shapes, memory name) note with a result
    or an error."""
    with contextlib.suppress(OSError):
        os.nice(WORKER_NICENESS)
    cv2.setNumThreads(1)
    reuse_freed_memory()
    try:
        stage = FrameStage.create(calibration, parameters)
        hand = HandedReconstructor(calibration.hand_dimensions, calibration.color_thresholds)
    except HandleError as error:
        connection.send(("error", str(error)))
        return
    connection.send(("ready", None))
    memory: SharedMemory | None = None
    try:
        while (note := connection.recv()) is not None:
            slot, timestamp, shapes, memory_name = note
            if memory is None or memory.name != memory_name:  # the driver made a bigger one
                if memory is not None:
                    memory.close()
                memory = SharedMemory(memory_name)
            started, cpu_started = time.perf_counter(), time.process_time()
            try:
                images = _shared_images(memory, shapes)
                result = stage.run_images(slot, images)
                config = hand.reconstruct(result.stereo.points, frame=slot, timestamp=timestamp)
            except HandleError as error:
                connection.send(("error", f"frame set {slot}: {error}"))
                continue
            seconds, cpu = time.perf_counter() - started, time.process_time() - cpu_started
            connection.send(("result", (slot, config, result.markers_per_camera, seconds, cpu)))
    except (EOFError, OSError):
        pass  # the driver went away
    finally:
        if memory is not None:
            memory.close()


def _shared_images(memory: SharedMemory, shapes: list[tuple[int, tuple[int, int]]]) -> dict[int, np.ndarray]:
    """camera -> (H, W, 3) BGR of the YUYV frames laid one after the other in ``memory``."""
    images, offset = {}, 0
    for camera, (height, width2) in shapes:
        packed = np.ndarray((height, width2), np.uint8, memory.buf, offset)
        images[camera] = yuyv_to_bgr(packed, label=f"camera {camera}")
        offset += height * width2
    return images


class LiveHand:
    """Reconstructs the hand of the newest frame set, again and again (module docstring).

    Args:
        calibration: the rig's calibration, colours and hand (what the recording uses).
        source: the newest complete frame set after a slot (:data:`FrameSetSource`).
        hold: True while no frame set may be sent (the recording needs the cores).
        max_frame_bytes: the largest frame set taken (three YUYV frames; 1920 x 1080 by
            default); the shared memory is made as big as the frame sets that come.
        parameters: the image stage's parameters.
        on_result: called with each result as it arrives, on a feeder thread (keep it short:
            that worker's next frame set is sent after it returns).
        workers: worker processes (:data:`WORKERS`).
    """

    def __init__(
        self,
        calibration: CalibrationSet,
        source: FrameSetSource,
        *,
        hold: Callable[[], bool] | None = None,
        max_frame_bytes: int = 3 * 1080 * 1920 * 2,
        parameters: ImagingParameters = DEFAULT_PARAMETERS,
        on_result: Callable[[LiveHandResult], None] | None = None,
        workers: int = WORKERS,
    ) -> None:
        if workers < 1:
            raise HandleError(f"the live hand needs at least one worker, not {workers}")
        self.calibration = calibration
        self.source = source
        self.hold = hold
        self.on_result = on_result
        self.parameters = parameters
        self.max_frame_bytes = max_frame_bytes
        self.n_workers = workers
        self._workers: list[_Worker] = []
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._latest: LiveHandResult | None = None
        self._publishing = threading.Lock()  # one result published at a time, in slot order
        self._counters = _Counters()
        self._error: str | None = None
        self._ready = 0

    @classmethod
    def for_recorder(
        cls,
        calibration: CalibrationSet,
        recorder: Recorder,
        *,
        max_encode_backlog: float = MAX_ENCODE_BACKLOG,
        max_write_backlog: float = MAX_WRITE_BACKLOG,
        on_result: Callable[[LiveHandResult], None] | None = None,
        workers: int = WORKERS,
    ) -> LiveHand:
        """The live hand of ``recorder``'s frame sets, holding while a session records and more
        than ``max_encode_backlog`` of its encode queue or ``max_write_backlog`` of its write queue
        waits (the encoders or the disk fall behind); ``on_result`` and ``workers`` as for
        :class:`LiveHand`."""

        def source(after: int, timeout: float) -> tuple[int, Mapping[int, Frame]] | None:
            return recorder.latest_frame_set(after=after, timeout=timeout)

        def hold() -> bool:
            stats = recorder.stats()
            return any(
                queue.capacity > 0 and queue.depth > share * queue.capacity
                for queue, share in (
                    (stats.encode_queue, max_encode_backlog),
                    (stats.write_queue, max_write_backlog),
                )
            )

        return cls(calibration, source, hold=hold, on_result=on_result, workers=workers)

    # lifecycle ------------------------------------------------------------------------
    def start(self) -> None:
        """Start the worker processes and their feeder threads (returns at once)."""
        if self._workers:
            return
        self._stop.clear()
        self._error = None
        self._ready = 0
        with self._lock:
            self._counters.last_sent = -1
            self._counters.round_trips.clear()
        context = process_context()
        for number in range(self.n_workers):
            ours, theirs = context.Pipe()
            process = context.Process(  # type: ignore[attr-defined]
                target=_worker,
                args=(theirs, self.calibration, self.parameters),
                name=f"live-hand-{number + 1}",
                daemon=True,
            )
            process.start()
            theirs.close()
            worker = _Worker(process, ours)
            worker.thread = threading.Thread(
                target=self._feed, args=(worker,), name=f"live-hand-feeder-{number + 1}", daemon=True
            )
            self._workers.append(worker)
        for worker in self._workers:
            assert worker.thread is not None
            worker.thread.start()

    def stop(self) -> None:
        """Stop the feeders and the workers and free the shared memory."""
        self._stop.set()
        workers, self._workers = self._workers, []
        for worker in workers:
            if worker.thread is not None:
                worker.thread.join(5.0)
        for worker in workers:
            with contextlib.suppress(OSError, BrokenPipeError):
                worker.connection.send(None)
            worker.connection.close()
        for worker in workers:
            worker.process.join(2.0)
            if worker.process.is_alive():
                worker.process.terminate()
                worker.process.join(1.0)
            if worker.memory is not None:
                worker.memory.close()
                worker.memory.unlink()
                worker.memory = None
        self._ready = 0

    def __enter__(self) -> LiveHand:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # results ------------------------------------------------------------------------------
    def latest(self) -> LiveHandResult | None:
        """The newest result, or None before the first."""
        return self._latest

    def stats(self) -> LiveHandStats:
        """The counters now."""
        with self._lock:
            counters = self._counters
            now = time.monotonic()
            while counters.arrivals and now - counters.arrivals[0][0] > RATE_WINDOW_S:
                counters.arrivals.popleft()
            arrivals = list(counters.arrivals)
            processed, skipped = counters.processed, counters.skipped
            failed, problem, held, stale = counters.failed, counters.problem, counters.held, counters.stale
        rate = 0.0
        if len(arrivals) >= 2:
            span = max(now - arrivals[0][0], arrivals[-1][0] - arrivals[0][0])
            rate = (len(arrivals) - 1) / span if span > 0 else 0.0
        latency, work, cpu = (
            (float(np.mean([a[k] for a in arrivals])) for k in (1, 2, 3)) if arrivals else (0.0, 0.0, 0.0)
        )
        running = self._ready > 0 and bool(self._workers) and self._error is None
        return LiveHandStats(
            running, processed, skipped, rate, latency, failed, problem, self._error, held, work, cpu, stale
        )

    # the feeder threads ------------------------------------------------------------------------
    def _fail(self, message: str) -> None:
        """The live hand cannot go on: keep the first reason and stop every feeder."""
        if self._error is None:
            self._error = message
        self._stop.set()

    def _answer(self, worker: _Worker, *, starting: bool = False) -> tuple[str, object] | None:
        """The worker's next message (None when stopping or when it died, with the error set;
        ``starting``: its first, due within :data:`START_TIMEOUT_S`)."""
        started = time.monotonic()
        while not self._stop.is_set():
            try:
                if worker.connection.poll(WAIT_S):
                    kind, payload = worker.connection.recv()
                    return str(kind), payload
            except (EOFError, OSError):
                pass
            if not worker.process.is_alive():
                self._fail(f"the live hand's worker process ended (exit code {worker.process.exitcode})")
                return None
            if starting and time.monotonic() - started > START_TIMEOUT_S:
                self._fail(f"the live hand's worker did not start within {START_TIMEOUT_S:g} s")
                return None
        return None

    def _claim(self, slot: int) -> bool:
        """Take ``slot`` for a worker unless a worker has it or a newer one; count the skipped."""
        with self._lock:
            counters = self._counters
            if slot <= counters.last_sent:
                return False
            if counters.last_sent >= 0:
                counters.skipped += slot - counters.last_sent - 1
            counters.last_sent, counters.sent_at = slot, time.monotonic()
            return True

    def _turn_in(self) -> float:
        """Seconds until this worker's turn: the workers start a frame set a share of a round trip
        apart (0: now)."""
        with self._lock:
            trips = self._counters.round_trips
            if not trips or self.n_workers == 1:
                return 0.0
            spacing = TURN_SHARE * sum(trips) / len(trips) / self.n_workers
            return max(0.0, self._counters.sent_at + spacing - time.monotonic())

    def _feed(self, worker: _Worker) -> None:
        answer = self._answer(worker, starting=True)
        if answer is None:
            return
        if answer[0] == "error":
            self._fail(str(answer[1]))
            return
        with self._lock:
            self._ready += 1
        while not self._stop.is_set():
            if self.hold is not None and self.hold():
                with self._lock:
                    self._counters.held += 1
                self._stop.wait(HOLD_S)
                continue
            if (wait := self._turn_in()) > 0:
                self._stop.wait(min(wait, WAIT_S))
                continue
            found = self.source(self._counters.last_sent, WAIT_S)
            if found is None:
                continue
            slot, frames = found
            if not self._claim(slot):
                continue  # another worker took it
            sent = time.monotonic()
            if not self._send(worker, slot, frames):
                return
            answer = self._answer(worker)
            if answer is None:
                return
            self._take(answer, frames[CAMERAS[0]].timestamp, time.monotonic() - sent)

    def _take(self, answer: tuple[str, object], timestamp: float, round_trip: float) -> None:
        """Count the worker's ``answer`` and publish its hand unless a newer one is out already."""
        kind, payload = answer
        if kind == "error":
            with self._lock:
                self._counters.failed += 1
                self._counters.problem = str(payload)
            return
        result_slot, config, markers, seconds, cpu = cast(_Answer, payload)
        result = LiveHandResult(
            result_slot,
            timestamp,
            config,
            dict(markers),
            float(seconds),
            time.time() - timestamp,
            float(cpu),
        )
        with self._publishing:
            with self._lock:
                counters = self._counters
                counters.round_trips.append(round_trip)
                counters.processed += 1
                if self._latest is not None and self._latest.slot > result.slot:
                    counters.stale += 1
                    return
                self._latest = result
                counters.arrivals.append(
                    (time.monotonic(), result.latency, result.seconds, result.cpu_seconds)
                )
            if self.on_result is not None:
                self.on_result(result)

    def _send(self, worker: _Worker, slot: int, frames: Mapping[int, Frame]) -> bool:
        """Copy the frame set into the worker's shared memory and tell it; False if it cannot be."""
        packed = [(camera, np.asarray(frames[camera].data)) for camera in CAMERAS]
        needed = sum(data.nbytes for _camera, data in packed)
        if needed > self.max_frame_bytes:
            camera, data = packed[0]
            self._fail(
                f"camera {camera}'s frames ({data.shape[1] // 2} x {data.shape[0]}) are bigger than the "
                "live hand was set up for"
            )
            return False
        memory = worker.memory
        if memory is None or memory.size < needed:
            if memory is not None:  # the worker has answered: it no longer reads the old one
                memory.close()
                memory.unlink()
            memory = worker.memory = SharedMemory(create=True, size=needed)
        shapes, offset = [], 0
        for camera, data in packed:
            np.ndarray(data.shape, np.uint8, memory.buf, offset)[...] = data
            shapes.append((camera, data.shape))
            offset += data.nbytes
        try:
            worker.connection.send((slot, frames[CAMERAS[0]].timestamp, shapes, memory.name))
        except (OSError, BrokenPipeError):
            self._fail("the live hand's worker process is gone")
            return False
        return True
