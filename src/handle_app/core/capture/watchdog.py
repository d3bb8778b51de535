"""A per-camera watchdog: stalls, a camera given up, and a measured rate off the granted one.

The capture thread of each camera feeds its watchdog every frame (:meth:`frame`) and
asks it between reads (:meth:`check`, at the latest when :meth:`seconds_to_check`
says). No frame for :data:`~handle_app.core.capture.faults.STALL_SECONDS` is a stall,
reported at once with its start (the first frame that did not come) and, when frames
come again, its duration; no frame for
:data:`~handle_app.core.capture.faults.LOST_SECONDS` gives the camera up. After
:data:`~handle_app.core.capture.faults.RATE_SETTLE_SECONDS` of steady frames, a
measured rate more than :data:`~handle_app.core.capture.faults.RATE_TOLERANCE` off
the granted rate is a fault (it ends when the rate is back).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

from handle_app.core.capture.faults import (
    LOST_SECONDS,
    RATE_SETTLE_SECONDS,
    RATE_TOLERANCE,
    STALL_SECONDS,
    CameraFault,
    FaultKind,
    FaultLog,
)
from handle_app.core.capture.stats import RateMeter

RATE_CHECK_INTERVAL = 1.0
"""Seconds between two judgements of the measured rate."""


class CameraState(StrEnum):
    """What the watchdog makes of a camera."""

    WAITING = "waiting"  # no frame yet
    RUNNING = "running"
    STALLED = "stalled"
    LOST = "lost"


@dataclass(frozen=True)
class WatchdogLimits:
    """The watchdog's thresholds (seconds, and the rate tolerance as a fraction)."""

    stall: float = STALL_SECONDS
    lost: float = LOST_SECONDS
    rate_tolerance: float = RATE_TOLERANCE
    rate_settle: float = RATE_SETTLE_SECONDS


class CameraWatchdog:
    """Watches one camera's frames (called from its capture thread only).

    Args:
        camera: 1, 2 or 3.
        device: its device, for messages.
        fps: the rate its driver granted.
        faults: where faults go.
        origin: the session's start (absolute seconds), for fault offsets.
        limits: see :class:`WatchdogLimits`.
    """

    def __init__(
        self,
        camera: int,
        device: str,
        fps: float,
        faults: FaultLog,
        *,
        origin: Callable[[], float],
        limits: WatchdogLimits | None = None,
    ) -> None:
        self.camera = camera
        self.device = device
        self.fps = fps
        self.faults = faults
        self.origin = origin
        self.limits = limits or WatchdogLimits()
        self.state = CameraState.WAITING
        self.rate = RateMeter(window=max(round(fps * self.limits.rate_settle), 2))
        self.last_frame: float | None = None
        self._steady_since: float | None = None
        self._next_rate_check = 0.0
        self._stall: int | None = None
        self._rate_fault: int | None = None

    @property
    def name(self) -> str:
        """``camera 2 (/dev/video2)``."""
        return f"camera {self.camera} ({self.device})"

    def _add(self, kind: FaultKind, start: float, message: str, reported: float) -> int:
        fault = CameraFault(self.camera, kind, start, start - self.origin(), message, reported=reported)
        return self.faults.add(fault)

    def frame(self, timestamp: float, sequence: int) -> list[CameraFault]:
        """Take a frame captured at ``timestamp``; the faults it ended or began."""
        changed: list[CameraFault] = []
        if self._stall is not None:
            fault = self.faults.faults()[self._stall]
            changed.append(self.faults.end(self._stall, max(timestamp - fault.start, 0.0)))
            self._stall = None
            self.rate.reset()
            self._steady_since = None
        self.state = CameraState.RUNNING
        self.last_frame = timestamp
        self.rate.add(timestamp, sequence)
        if self._steady_since is None:
            self._steady_since = timestamp
            self._next_rate_check = timestamp + self.limits.rate_settle
        if timestamp >= self._next_rate_check:
            self._next_rate_check = timestamp + RATE_CHECK_INTERVAL
            changed.extend(self._judge_rate(timestamp))
        return changed

    def _judge_rate(self, now: float) -> list[CameraFault]:
        measured = self.rate.fps
        if measured <= 0:
            return []
        off = abs(measured / self.fps - 1.0)
        if off > self.limits.rate_tolerance and self._rate_fault is None:
            self._rate_fault = self._add(
                FaultKind.RATE,
                now,
                f"{self.name} runs at {measured:.2f} fps, {off:.1%} off the {self.fps:g} fps its driver "
                "granted; its frames will not match the others' (check the camera's mode and USB bus)",
                now,
            )
            return [self.faults.faults()[self._rate_fault]]
        if off <= self.limits.rate_tolerance and self._rate_fault is not None:
            fault = self.faults.faults()[self._rate_fault]
            number, self._rate_fault = self._rate_fault, None
            return [self.faults.end(number, now - fault.start)]
        return []

    def seconds_to_check(self, now: float) -> float:
        """Seconds until :meth:`check` must run next (a large number when nothing is due)."""
        if self.last_frame is None or self.state is CameraState.LOST:
            return 1e9
        limit = self.limits.lost if self.state is CameraState.STALLED else self.limits.stall
        return max(self.last_frame + limit - now, 0.0)

    def check(self, now: float) -> list[CameraFault]:
        """Look at the clock: a stall that began or a camera given up."""
        if self.last_frame is None or self.state is CameraState.LOST:
            return []
        silent = now - self.last_frame
        if self.state is CameraState.RUNNING and silent >= self.limits.stall:
            self.state = CameraState.STALLED
            start = self.last_frame + 1.0 / self.fps  # the first frame that did not come
            self._stall = self._add(
                FaultKind.STALL,
                start,
                f"{self.name} delivered no frame for {self.limits.stall:g} s; its frame sets lack it "
                "until it recovers (check its cable and USB port)",
                now,
            )
            return [self.faults.faults()[self._stall]]
        if self.state is CameraState.STALLED and silent >= self.limits.lost:
            self.state = CameraState.LOST
            assert self._stall is not None
            fault = self.faults.faults()[self._stall]
            ended = self.faults.end(self._stall, now - fault.start)
            self._stall = None
            lost = self.lose(
                now,
                f"{self.name} delivered no frame for {self.limits.lost:g} s and is given up; recording "
                "stopped, the frames recorded so far are kept (check its cable, replug it and record again)",
            )
            return [ended, lost]
        return []

    def lose(self, now: float, message: str) -> CameraFault:
        """The camera is gone for good (unplugged, failed): a LOST fault at ``now``."""
        self.state = CameraState.LOST
        number = self._add(FaultKind.LOST, now, message, now)
        return self.faults.faults()[number]

    @property
    def measured_fps(self) -> float:
        """The measured rate; 0 while the camera is stalled or lost."""
        return self.rate.fps if self.state is CameraState.RUNNING else 0.0
