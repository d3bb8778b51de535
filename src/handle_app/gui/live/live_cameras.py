"""The live cameras of one tab: a source choice, the recorder reading it, the latest images.

A ``QObject`` around the core :class:`~handle_app.core.capture.recorder.Recorder`
(which owns the capture threads). Opening builds the sources in a worker (the
synthetic cameras pre-render a loop first, cached on disk) and opens the recorder
there; the GUI thread then only reads ``latest(camera)`` frames and converts the
ones that changed for display.

The synthetic cameras start at once and refine later: when their loop is not cached
yet, a short preview of it (``SyntheticSpec.preview_frames``) is rendered first and
played while the whole loop renders in a second worker; the cameras then switch to it
(after the recording, if one runs). Both steps report progress with an estimate of the
time left and can be cancelled (:meth:`LiveCameras.cancel`). Signals:

- ``opened``: the cameras run (``recorder`` is set).
- ``closed``: they stopped (or failed to open).
- ``status_changed(str)``: a line for the user (preparing, running, why not).
- ``progress_changed(done, total)``: of the step running (0, 0: busy, no count yet;
  -1, -1: no step runs).
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from PySide6.QtCore import QObject, Signal

from handle_app.core.capture.recorder import Recorder, RecorderOptions
from handle_app.core.capture.replay import replay_cameras
from handle_app.core.capture.source import FrameSource
from handle_app.core.errors import CaptureError, HandleError
from handle_app.core.imaging.decode import yuyv_to_bgr
from handle_app.core.progress import EtaEstimator
from handle_app.core.session import Session
from handle_app.core.synth.motions import Motion
from handle_app.gui.workers import WorkContext, Worker, WorkerPool

if TYPE_CHECKING:  # the renderer is imported when synthetic cameras are first opened (start-up time)
    from handle_app.core.capture.synthetic import SyntheticLoop

CAMERAS = (1, 2, 3)


class SourceKind(StrEnum):
    """Where the live frames come from."""

    SYNTHETIC = "synthetic"
    V4L2 = "v4l2"
    REPLAY = "replay"


@dataclass(frozen=True)
class SourceChoice:
    """One entry of the camera-source selector.

    Attributes:
        kind: synthetic, V4L2 or replay.
        label: what the selector shows.
        devices: the three ``/dev/videoN`` paths (cameras 1, 2, 3) for V4L2.
        session: the session folder replayed.
    """

    kind: SourceKind
    label: str
    devices: tuple[str, ...] = ()
    session: Path | None = None


@dataclass(frozen=True)
class SyntheticSpec:
    """The synthetic loop a tab shows: ``frames`` frame sets of ``motion`` played at ``fps``;
    ``preview_frames`` of it are rendered first where it is not cached (0: no preview)."""

    motion: Motion
    frames: int
    fps: float = 60.0
    preview_frames: int = 0

    def preview(self) -> SyntheticSpec:
        """The short loop played while this one renders."""
        return dataclasses.replace(self, frames=self.preview_frames, preview_frames=0)

    @property
    def label(self) -> str:
        """``synthetic cameras (tip-to-tip loop)``."""
        return f"synthetic cameras ({self.motion.value} loop)"


def available_sources(
    spec: SyntheticSpec, session: Session | None, *, probe_v4l2: bool = True
) -> list[SourceChoice]:
    """Synthetic first, then three V4L2 cameras if found (looked for only with ``probe_v4l2``),
    then a replay of ``session``."""
    choices = [SourceChoice(SourceKind.SYNTHETIC, spec.label)]
    found: list[str] = []
    if probe_v4l2:
        from handle_app.core.capture.v4l2 import list_cameras  # noqa: PLC0415  (slow import: when asked)

        try:
            found = [c.path for c in list_cameras() if c.yuyv and c.problem is None]
        except OSError:
            found = []
    if len(found) >= 3:
        devices = tuple(found[:3])
        choices.append(SourceChoice(SourceKind.V4L2, f"V4L2 cameras {', '.join(devices)}", devices=devices))
    if session is not None and any(f.frames for f in session.frames.values()):
        choices.append(
            SourceChoice(SourceKind.REPLAY, f"replay of {session.description.name}", session=session.path)
        )
    return choices


@dataclass(frozen=True)
class LiveImage:
    """One camera's newest frame for display.

    Attributes:
        camera: 1, 2 or 3. bgr: (H, W, 3) uint8. timestamp: capture time (Unix s).
        sequence: the driver's frame counter.
    """

    camera: int
    bgr: np.ndarray
    timestamp: float
    sequence: int


LoopProvider = Callable[[SyntheticSpec, WorkContext], "SyntheticLoop"]
"""``provider(spec, context)``: the spec's loop, reporting progress and stopping on the context's asking."""


def prerendered_loop(spec: SyntheticSpec, context: WorkContext) -> SyntheticLoop:
    """The spec's loop from the on-disk cache (rendered with every core the first time)."""
    from handle_app.core.capture.synthetic import default_cache_dir, prerender_loop  # noqa: PLC0415

    return prerender_loop(
        spec.motion,
        spec.frames,
        cache_dir=default_cache_dir(),
        workers=os.cpu_count() or 1,
        progress=context.progress,
        stop_requested=context.stop_requested,
    )


def loop_is_cached(spec: SyntheticSpec) -> bool:
    """The spec's loop is in the on-disk cache (it opens at once)."""
    from handle_app.core.capture.synthetic import default_cache_dir, loop_cache_name  # noqa: PLC0415
    from handle_app.core.synth.sensor import NOISE_SIGMA  # noqa: PLC0415

    return (default_cache_dir() / loop_cache_name(spec.motion, spec.frames, 0, NOISE_SIGMA)).is_file()


class LiveCameras(QObject):
    """The three cameras one tab shows (see the module docstring)."""

    opened = Signal()
    closed = Signal()
    status_changed = Signal(str)
    progress_changed = Signal(int, int)

    def __init__(
        self,
        workers: WorkerPool,
        spec: SyntheticSpec,
        *,
        loop_provider: LoopProvider = prerendered_loop,
        loop_cached: Callable[[SyntheticSpec], bool] = loop_is_cached,
        parent: QObject | None = None,
    ) -> None:
        super().__init__(parent)
        self.workers = workers
        self.spec = spec
        self.loop_provider = loop_provider
        self.loop_cached = loop_cached
        self.previewing = False
        """The cameras play the preview; the whole loop is not there yet."""
        self._refining: Worker | None = None
        self.choice: SourceChoice | None = None
        self.recorder: Recorder | None = None
        self.sources: dict[int, FrameSource] = {}
        self.status = "cameras off"
        self._opening: Worker | None = None
        self._images: dict[int, LiveImage] = {}
        self._loop: SyntheticLoop | None = None

    @property
    def running(self) -> bool:
        """The cameras deliver frames."""
        return self.recorder is not None

    @property
    def opening(self) -> bool:
        """A worker is preparing the sources."""
        return self._opening is not None

    @property
    def busy(self) -> bool:
        """A step runs that can be cancelled (opening, rendering the whole loop)."""
        return self._opening is not None or self._refining is not None

    def cancel(self) -> None:
        """Stop the step running (the cameras stay as they are: off, or on the preview)."""
        for worker in (self._opening, self._refining):
            if worker is not None:
                worker.cancel()

    @property
    def fps(self) -> float:
        """The rate of the timeline (the synthetic spec's for synthetic cameras)."""
        return self.spec.fps if self.choice is None or self.choice.kind is SourceKind.SYNTHETIC else 60.0

    def _set_status(self, text: str) -> None:
        self.status = text
        self.status_changed.emit(text)

    def _build(self, choice: SourceChoice, context: WorkContext) -> tuple[dict[int, FrameSource], Recorder]:
        sources: dict[int, FrameSource]
        fps = 60.0
        if choice.kind is SourceKind.SYNTHETIC:
            if self._loop is None:
                context.progress(0, 0)
                preview = bool(self.spec.preview_frames) and not self.loop_cached(self.spec)
                self._loop = self.loop_provider(self.spec.preview() if preview else self.spec, context)
                self.previewing = preview
            from handle_app.core.capture.synthetic import synthetic_cameras  # noqa: PLC0415

            sources = dict(synthetic_cameras(self._loop, fps=self.spec.fps))
            fps = self.spec.fps
        elif choice.kind is SourceKind.V4L2:
            from handle_app.core.capture.v4l2 import V4L2Camera  # noqa: PLC0415  (slow import: when asked)

            if len(choice.devices) != 3:
                raise CaptureError(f"three cameras are needed, {len(choice.devices)} were chosen")
            sources = {c: V4L2Camera(p) for c, p in zip(CAMERAS, choice.devices, strict=True)}
        else:
            if choice.session is None:
                raise CaptureError("replay: no session chosen")
            sources = dict(replay_cameras(Session.open(choice.session)))
        recorder = Recorder(sources, options=RecorderOptions(fps=fps))
        recorder.open()
        return sources, recorder

    def open(self, choice: SourceChoice) -> Worker | None:
        """Start the cameras of ``choice`` (closing any running ones) in a worker."""
        if self._opening is not None:
            return None
        self.close()
        self.choice = choice
        rendering = choice.kind is SourceKind.SYNTHETIC and self._loop is None
        first = (
            "a short preview of the loop"
            if self.spec.preview_frames and not self.loop_cached(self.spec)
            else "the loop (it is cached)"
        )
        title = (
            f"preparing the {choice.label}: rendering {first}" if rendering else f"opening the {choice.label}"
        )
        self._set_status(f"{title}…")
        estimate = EtaEstimator(started=time.monotonic())

        def build(context: WorkContext) -> Any:
            try:
                return self._build(choice, context)
            except HandleError:
                if context.stop_requested():
                    return None  # cancelled: not an error
                raise

        def done(result: Any) -> None:
            if result is None:
                return
            self.sources, self.recorder = result
            self._set_status(self._live_status())
            self.opened.emit()
            if self.previewing and self._refining is None:
                self._refine()

        def finished() -> None:
            self._opening = None
            self.progress_changed.emit(-1, -1)
            if self.recorder is None:
                self._set_status(f"cameras off (the {choice.label} was not opened)")
                self.closed.emit()

        def progress(done_steps: int, total: int) -> None:
            self.progress_changed.emit(done_steps, total)
            if total > 0:
                self._set_status(f"{title}: {estimate.describe(done_steps, total)}")

        worker = Worker(build, title=f"Opening the {choice.label}")
        self._opening = worker
        self.progress_changed.emit(0, 0)
        return self.workers.start(worker, on_success=done, on_progress=progress, on_finished=finished)

    def _live_status(self) -> str:
        choice = self.choice
        label = choice.label if choice is not None else "cameras"
        return f"live: {label}" + (" (a preview while the whole loop renders)" if self.previewing else "")

    def _refine(self) -> None:
        """Render the whole loop while the preview plays, then switch to it."""
        spec, estimate = self.spec, EtaEstimator(started=time.monotonic())

        def render(context: WorkContext) -> SyntheticLoop | None:
            try:
                return self.loop_provider(spec, context)
            except HandleError:
                if context.stop_requested():
                    return None
                raise

        def progress(done_steps: int, total: int) -> None:
            self.progress_changed.emit(done_steps, total)
            if total > 0:
                self._set_status(
                    f"{self._live_status()}; the whole loop: {estimate.describe(done_steps, total)}"
                )

        def done(loop: SyntheticLoop | None) -> None:
            if loop is None:
                self._set_status(f"{self._live_status()}; rendering the whole loop was cancelled")
                return
            self._loop, self.previewing = loop, False
            choice = self.choice
            if self.recorder is not None and not self.recorder.recording and choice is not None:
                if choice.kind is SourceKind.SYNTHETIC:
                    self.open(choice)
            else:
                self._set_status(f"{self._live_status()}; the whole loop plays from the next start")

        def finished() -> None:
            self._refining = None
            self.progress_changed.emit(-1, -1)

        worker = Worker(render, title="Rendering the synthetic loop")
        self._refining = worker
        self.workers.start(worker, on_success=done, on_progress=progress, on_finished=finished)

    def close(self) -> None:
        """Stop the cameras (a recording in progress is finished first by the recorder)."""
        recorder, self.recorder = self.recorder, None
        self.sources = {}
        self._images.clear()
        if recorder is not None:
            try:
                recorder.close()
            finally:
                self._set_status("cameras off")
                self.closed.emit()

    def image(self, camera: int) -> LiveImage | None:
        """Camera ``camera``'s newest frame as BGR (converted once per new frame), or None."""
        if self.recorder is None:
            return None
        frame = self.recorder.latest(camera)
        if frame is None:
            return None
        cached = self._images.get(camera)
        if cached is not None and cached.sequence == frame.sequence and cached.timestamp == frame.timestamp:
            return cached
        try:
            bgr = yuyv_to_bgr(frame.data, label=f"camera {camera}")
        except HandleError:
            return None
        image = LiveImage(camera, bgr, frame.timestamp, frame.sequence)
        self._images[camera] = image
        return image
