"""Three synthetic cameras: the synthetic rig's renderings delivered on a real-time 60 Hz clock.

Rendering runs at about 5-8 frame sets per second, so a short loop of a motion is
rendered first (:func:`prerender_loop`, cached on disk under a key of motion, frame
count, seed and noise) and then played round and round: frame ``k`` of every camera is
loop frame ``k mod N``, captured at ``start + k / fps`` on a clock the three cameras
share, with sequence number ``k``, exactly as a camera would deliver it. For tests a
camera can drop chosen frames (with or without a gap in its sequence counter, the way
the ov534 driver drops some frames silently) and jitter its timestamps by a few ms;
on request (:mod:`~handle_app.core.capture.simulate`) it also stalls, drifts, grants
another rate than asked, loses frames with a counter gap, or is unplugged.
"""

from __future__ import annotations

import hashlib
import math
import os
import threading
from collections.abc import Callable, Collection, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from handle_app.core.capture.clock import CLOCK
from handle_app.core.capture.simulate import CameraFaults, FaultPlan
from handle_app.core.capture.source import (
    FPS,
    HEIGHT,
    WIDTH,
    ControlInfo,
    ControlKind,
    Frame,
    FrameSource,
    SharedClock,
    SourceInfo,
    wait_until,
)
from handle_app.core.errors import CaptureError, SynthError
from handle_app.core.processes import process_pool
from handle_app.core.session.root import CAMERA_IDS
from handle_app.core.synth.motions import FrameContent, Motion, motion_frames
from handle_app.core.synth.render import render_rig
from handle_app.core.synth.rig import Rig, thesis_rig
from handle_app.core.synth.sensor import NOISE_SIGMA, SensorModel, capture_yuyv

CACHE_VERSION = 1
DEFAULT_LOOP_FRAMES = 60


@dataclass(frozen=True, eq=False)
class SyntheticLoop:
    """Pre-rendered frame sets played in a loop.

    Attributes:
        frames: (N, 3, H, 2 W) uint8 YUYV; camera ``c`` is ``frames[:, c - 1]``. Read only.
        label: what it shows (the motion's name).
    """

    frames: np.ndarray
    label: str

    def __post_init__(self) -> None:
        shape = self.frames.shape
        if self.frames.ndim != 4 or shape[1] != 3 or shape[0] < 1 or shape[3] % 4:
            raise SynthError(f"a synthetic loop needs (N, 3, H, 2 W) YUYV frames, got {shape}")

    @property
    def n_frames(self) -> int:
        """Frame sets in the loop."""
        return int(self.frames.shape[0])

    def frame(self, camera: int, k: int) -> np.ndarray:
        """(H, 2 W) YUYV of camera ``camera`` at frame ``k`` (looped)."""
        return np.asarray(self.frames[k % self.n_frames, camera - 1])

    @classmethod
    def solid(cls, n_frames: int = 4, *, width: int = WIDTH, height: int = HEIGHT) -> SyntheticLoop:
        """A loop of uniform grey frames (luma ``16 + 20 k + 5 c``): for timing tests."""
        if n_frames < 1:
            raise SynthError(f"a loop needs at least one frame, not {n_frames}")
        frames = np.full((n_frames, 3, height, 2 * width), 128, dtype=np.uint8)
        for k in range(n_frames):
            for c in range(3):
                frames[k, c, :, 0::2] = (16 + 20 * k + 5 * c) % 236
        return cls(frames, "solid")


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/handle-app/synthetic`` (``~/.cache/...`` by default)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "handle-app" / "synthetic"


def loop_cache_name(motion: Motion, n_frames: int, seed: int, noise_sigma: float) -> str:
    """The cache file name of a loop: what it shows and a hash of everything that makes it."""
    key = f"v{CACHE_VERSION}|{motion.value}|{n_frames}|{seed}|{noise_sigma:.6g}|{WIDTH}x{HEIGHT}"
    digest = hashlib.sha1(key.encode()).hexdigest()[:10]
    return f"{motion.value}-{n_frames}f-seed{seed}-{digest}.npy"


_WORKER_RIG: Rig | None = None


def _rig() -> Rig:
    global _WORKER_RIG  # noqa: PLW0603  (one rig per process: its ray caches are kept)
    if _WORKER_RIG is None:
        _WORKER_RIG = thesis_rig()
    return _WORKER_RIG


def render_yuyv_frame_set(content: FrameContent, *, seed: int, noise_sigma: float) -> np.ndarray:
    """(3, H, 2 W) uint8: what cameras 1-3 send for one frame set of a motion."""
    sensor = SensorModel(noise_sigma=noise_sigma)
    renderings = render_rig(content.scene(), _rig())
    out = [
        capture_yuyv(r.image, sensor=sensor, rng=np.random.default_rng((seed, content.index, r.camera)))
        for r in renderings
    ]
    return np.stack(out)


def _render_task(task: tuple[FrameContent, int, float]) -> np.ndarray:
    return render_yuyv_frame_set(task[0], seed=task[1], noise_sigma=task[2])


def prerender_loop(
    motion: Motion | str,
    n_frames: int = DEFAULT_LOOP_FRAMES,
    *,
    seed: int = 0,
    noise_sigma: float = NOISE_SIGMA,
    fps: float = FPS,
    cache_dir: Path | None = None,
    workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
    stop_requested: Callable[[], bool] | None = None,
) -> SyntheticLoop:
    """Render ``n_frames`` frame sets of ``motion`` as YUYV, or load them from the cache.

    With ``cache_dir`` the loop is stored there as one ``.npy`` file (N x 1.8 MB) and
    memory-mapped when it is asked for again. ``progress(done, total)`` is called after
    each frame set rendered; ``stop_requested()`` True ends the rendering (nothing cached).

    Raises:
        SynthError: an unknown motion, a bad frame count, or the rendering was stopped.
    """
    motion = Motion.parse(motion)
    if n_frames < 1:
        raise SynthError(f"a synthetic loop needs at least one frame, not {n_frames}")
    cache_file = None
    if cache_dir is not None:
        cache_file = Path(cache_dir) / loop_cache_name(motion, n_frames, seed, noise_sigma)
        if cache_file.is_file():
            try:
                return SyntheticLoop(np.load(cache_file, mmap_mode="r"), motion.value)
            except (OSError, ValueError, SynthError):
                cache_file.unlink(missing_ok=True)  # a damaged cache entry: render again
    contents = motion_frames(motion, n_frames, fps=fps, seed=seed, rig=_rig())
    tasks = [(c, seed, noise_sigma) for c in contents]
    if workers > 1 and n_frames >= 4:
        with process_pool(workers) as pool:
            try:
                sets = _collect(
                    pool.map(_render_task, tasks, chunksize=2), n_frames, progress, stop_requested
                )
            except SynthError:
                pool.shutdown(wait=False, cancel_futures=True)
                raise
    else:
        sets = _collect(map(_render_task, tasks), n_frames, progress, stop_requested)
    frames = np.stack(sets)
    if cache_file is not None:
        cache_file.parent.mkdir(parents=True, exist_ok=True)
        partial = cache_file.with_suffix(f".{os.getpid()}.partial")
        with partial.open("wb") as out:
            np.save(out, frames)
        partial.replace(cache_file)
    return SyntheticLoop(frames, motion.value)


def _collect(
    rendered: Iterable[np.ndarray],
    total: int,
    progress: Callable[[int, int], None] | None,
    stop_requested: Callable[[], bool] | None,
) -> list[np.ndarray]:
    sets: list[np.ndarray] = []
    for frame_set in rendered:
        sets.append(frame_set)
        if progress is not None:
            progress(len(sets), total)
        if stop_requested is not None and stop_requested() and len(sets) < total:
            raise SynthError(
                f"rendering the synthetic loop was stopped after {len(sets)} of {total} frame sets"
            )
    return sets


@dataclass(frozen=True)
class DropPlan:
    """Frames a synthetic camera loses, for tests.

    Attributes:
        frames: frame numbers ``k`` (on the 60 Hz timeline from 0) never delivered.
        sequence_gap: the driver counted the lost frames (the sequence number skips
            them); False for a silent drop (the counter goes on as if none was lost).
    """

    frames: Collection[int] = frozenset()
    sequence_gap: bool = True


_CONTROL_DEFAULTS = {
    "brightness": ("Brightness", ControlKind.INTEGER, 0, 255, 0),
    "contrast": ("Contrast", ControlKind.INTEGER, 0, 255, 32),
    "gain": ("Gain", ControlKind.INTEGER, 0, 63, 20),
    "exposure": ("Exposure", ControlKind.INTEGER, 0, 255, 120),
    "gain_automatic": ("Gain, Automatic", ControlKind.BOOLEAN, 0, 1, 1),
    "white_balance_automatic": ("White Balance, Automatic", ControlKind.BOOLEAN, 0, 1, 1),
    "auto_exposure": ("Auto Exposure", ControlKind.MENU, 0, 1, 0),
}


@dataclass
class SyntheticCamera:
    """One synthetic camera (a :class:`~handle_app.core.capture.source.FrameSource`).

    Attributes:
        loop: the frames it plays.
        camera: 1, 2 or 3.
        clock: the start time shared with the other cameras.
        fps: frame rate of its clock.
        jitter: timestamps and delivery deviate uniformly within +-``jitter`` seconds.
        drops: frames it loses.
        max_frames: it ends (``finished``) after frame ``max_frames - 1``; None: never.
        seed: of the jitter.
        faults: stalls, drift, a granted rate, counted drops and an unplug, on request.
    """

    loop: SyntheticLoop
    camera: int
    clock: SharedClock = field(default_factory=SharedClock)
    fps: float = FPS
    jitter: float = 0.0
    drops: DropPlan = field(default_factory=DropPlan)
    max_frames: int | None = None
    seed: int = 0
    faults: CameraFaults = field(default_factory=CameraFaults)
    _k: int = field(default=0, init=False)
    _sequence: int = field(default=0, init=False)
    _streaming: bool = field(default=False, init=False)
    _opened: bool = field(default=False, init=False)
    _stop: threading.Event = field(default_factory=threading.Event, init=False, repr=False)
    _controls: dict[str, int] = field(default_factory=dict, init=False)
    _rng: np.random.Generator = field(init=False, repr=False)
    _drops: frozenset[int] = field(default=frozenset(), init=False, repr=False)

    def __post_init__(self) -> None:
        if self.camera not in CAMERA_IDS:
            raise CaptureError(f"synthetic camera {self.camera}: cameras are 1, 2 and 3")
        if self.faults.fps is not None:
            self.fps = self.faults.fps  # what its "driver" grants, whatever was asked
        if not self.fps > 0:
            raise CaptureError(f"synthetic camera {self.camera}: fps must be positive, is {self.fps}")
        if not 0 <= self.jitter < 0.5 / self.fps:
            raise CaptureError(
                f"synthetic camera {self.camera}: jitter {self.jitter * 1e3:.1f} ms must be below half "
                f"a frame interval ({500 / self.fps:.1f} ms)"
            )
        self._rng = np.random.default_rng((self.seed, self.camera))
        self._controls = {name: spec[4] for name, spec in _CONTROL_DEFAULTS.items()}
        self._drops = frozenset(self.drops.frames)
        self._period = 1.0 / (self.fps * (1.0 + self.faults.drift_ppm * 1e-6))

    def _fault_time(self, k: int) -> float:
        """Frame ``k``'s time in the fault plan's seconds (from the recording's start if known)."""
        anchor = self.clock.anchor()
        epoch = self.clock.epoch if self.clock.epoch is not None else anchor
        return anchor + k * self._period - epoch

    def _counted(self, k: int) -> bool:
        """Frame ``k`` is lost with a gap in the counter (``drop=CAM@START+FRAMES``)."""
        offset = self._fault_time(k)
        return any(start <= offset < start + frames * self._period for start, frames in self.faults.drops)

    def _stalled(self, k: int) -> bool:
        offset = self._fault_time(k)
        return any(start <= offset < start + seconds for start, seconds in self.faults.stalls)

    @property
    def info(self) -> SourceInfo:
        """``synthetic:MOTION`` at the loop's image size."""
        height, width2 = self.loop.frames.shape[2:]
        return SourceInfo(
            device=f"synthetic:{self.loop.label}",
            width=width2 // 2,
            height=height,
            fps=self.fps,
            description=f"synthetic camera {self.camera}: {self.loop.label} loop",
        )

    @property
    def finished(self) -> bool:
        """The camera has delivered its ``max_frames``."""
        return self.max_frames is not None and self._k >= self.max_frames

    def open(self) -> None:
        """Nothing to open."""
        self._opened = True

    def start(self) -> None:
        """Stream from the shared clock's start."""
        if not self._opened:
            raise CaptureError(f"synthetic camera {self.camera}: start() before open()")
        self._stop.clear()
        self._streaming = True
        anchor = self.clock.anchor()
        # resume on the timeline at the next frame due (a restart continues the clock)
        self._k = max(self._k, math.ceil((CLOCK.now() - anchor) / self._period))

    def read(self, timeout: float) -> Frame | None:
        """Wait for the next frame's capture time (at most ``timeout`` s) and return it."""
        if not self._streaming:
            raise CaptureError(f"synthetic camera {self.camera}: read() while not streaming; call start()")
        give_up = CLOCK.now() + timeout
        unplug = self.faults.unplug
        while not self.finished:
            k = self._k
            offset = float(self._rng.uniform(-self.jitter, self.jitter)) if self.jitter else 0.0
            captured = self.clock.anchor() + k * self._period + offset
            if unplug is not None and self._fault_time(k) >= unplug:
                epoch = self.clock.epoch if self.clock.epoch is not None else self.clock.anchor()
                unplugged = epoch + unplug
                if not wait_until(min(unplugged, give_up), self._stop):
                    return None
                if CLOCK.now() >= unplugged:
                    raise CaptureError(
                        f"synthetic camera {self.camera}: the camera was unplugged or stopped responding "
                        "(No such device); the frames recorded so far are kept"
                    )
                return None
            if captured > give_up:
                wait_until(give_up, self._stop)
                return None
            if not wait_until(captured, self._stop):
                return None
            self._k += 1
            if self._stalled(k):
                continue  # the driver saw no frame: its counter does not move
            counted = self._counted(k)
            if k in self._drops or counted:
                if self.drops.sequence_gap or counted:
                    self._sequence += 1
                continue
            sequence = self._sequence
            self._sequence += 1
            return Frame(self.loop.frame(self.camera, k), captured, sequence)
        return None

    def stop(self) -> None:
        """Stop streaming; a waiting ``read`` returns None at once."""
        self._streaming = False
        self._stop.set()

    def close(self) -> None:
        """Stop; nothing else to release."""
        self.stop()
        self._opened = False

    def controls(self) -> dict[str, ControlInfo]:
        """The PS Eye's main controls (values are kept but do not change the images)."""
        return {
            name: ControlInfo(name, label, kind, low, high, 1, default, self._controls[name])
            for name, (label, kind, low, high, default) in _CONTROL_DEFAULTS.items()
        }

    def set_control(self, name: str, value: int) -> None:
        """Set a control; CaptureError for an unknown name or a value out of range."""
        if name not in _CONTROL_DEFAULTS:
            raise CaptureError(
                f"synthetic camera {self.camera}: no control '{name}'; it has {', '.join(_CONTROL_DEFAULTS)}"
            )
        low, high = _CONTROL_DEFAULTS[name][2:4]
        if not low <= value <= high:
            raise CaptureError(f"synthetic camera {self.camera}: {name} must be {low}-{high}, not {value}")
        self._controls[name] = int(value)


def synthetic_cameras(
    loop: SyntheticLoop,
    *,
    fps: float = FPS,
    jitter: float = 0.0,
    drops: Mapping[int, DropPlan] | None = None,
    max_frames: int | None = None,
    seed: int = 0,
    faults: FaultPlan | None = None,
) -> dict[int, SyntheticCamera]:
    """Cameras 1-3 playing ``loop`` on one shared clock (``jitter`` in seconds).

    ``faults`` (from :func:`~handle_app.core.capture.simulate.parse_faults`) makes
    them misbehave; its jitter replaces ``jitter`` when given.
    """
    clock = SharedClock()
    drops = drops or {}
    plan = faults or FaultPlan()
    if plan.jitter_ms:
        jitter = plan.jitter_ms * 1e-3
    return {
        c: SyntheticCamera(
            loop,
            c,
            clock,
            fps=fps,
            jitter=jitter,
            drops=drops.get(c, DropPlan()),
            max_frames=max_frames,
            seed=seed,
            faults=plan.camera(c),
        )
        for c in CAMERA_IDS
    }


def count_faults_from(sources: Mapping[int, FrameSource], start: float) -> None:
    """Make the simulated faults of the synthetic cameras among ``sources`` count their
    times from ``start`` (absolute seconds on the recording clock: the session's start)."""
    for source in sources.values():
        if isinstance(source, SyntheticCamera):
            source.clock.epoch = start
