"""Faults the synthetic cameras can be asked to show (``record --simulate FAULTS``).

``FAULTS`` is a comma-separated list of::

    stall=CAM@START+SECONDS   camera CAM delivers nothing from START for SECONDS
                              (its sequence counter does not move: the driver saw no frame)
    drift=CAM:PPM             camera CAM's clock runs PPM parts per million fast (negative: slow)
    jitter=MS                 every camera's timestamps jitter uniformly within +-MS ms
    fps=CAM:RATE              camera CAM's "driver" grants (and runs at) RATE fps
    drop=CAM@START+FRAMES     camera CAM loses FRAMES frames from START, with a counter gap
    unplug=CAM@START          camera CAM is unplugged at START (reads fail with ENODEV)

Times are seconds after the recording started where the cameras are told when that was
(:func:`~handle_app.core.capture.synthetic.count_faults_from`, as ``record`` does), else
after the cameras started streaming.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from handle_app.core.errors import CaptureError
from handle_app.core.session.root import CAMERA_IDS

_NUMBER = r"[-+]?\d+(?:\.\d*)?"
_PATTERNS = {
    "stall": re.compile(rf"([123])@({_NUMBER})\+({_NUMBER})"),
    "drift": re.compile(rf"([123]):({_NUMBER})"),
    "jitter": re.compile(rf"({_NUMBER})"),
    "fps": re.compile(rf"([123]):({_NUMBER})"),
    "drop": re.compile(rf"([123])@({_NUMBER})\+(\d+)"),
    "unplug": re.compile(rf"([123])@({_NUMBER})"),
}
_SYNTAX = {
    "stall": "stall=CAM@START+SECONDS",
    "drift": "drift=CAM:PPM",
    "jitter": "jitter=MS",
    "fps": "fps=CAM:RATE",
    "drop": "drop=CAM@START+FRAMES",
    "unplug": "unplug=CAM@START",
}


@dataclass(frozen=True)
class CameraFaults:
    """What one synthetic camera is asked to do wrong.

    Attributes:
        stalls: ``(start, seconds)`` windows without frames.
        drops: ``(start, frames)``: frames lost with a gap in the sequence counter.
        drift_ppm: its clock's rate error, parts per million.
        fps: the rate its driver grants, None for the rate asked.
        unplug: when it is unplugged, None for never.
    """

    stalls: tuple[tuple[float, float], ...] = ()
    drops: tuple[tuple[float, int], ...] = ()
    drift_ppm: float = 0.0
    fps: float | None = None
    unplug: float | None = None


@dataclass(frozen=True)
class FaultPlan:
    """The faults of all three synthetic cameras (from :func:`parse_faults`)."""

    cameras: dict[int, CameraFaults] = field(default_factory=lambda: {c: CameraFaults() for c in CAMERA_IDS})
    jitter_ms: float = 0.0

    def camera(self, camera: int) -> CameraFaults:
        """Camera ``camera``'s faults."""
        return self.cameras.get(camera, CameraFaults())


def parse_faults(text: str) -> FaultPlan:
    """Read ``stall=2@2+1.5,drift=3:200,jitter=1`` ...

    Raises:
        CaptureError: a fault that is not one of the forms above, or a value out of range.
    """
    drift_ppm: dict[int, float] = {}
    fps: dict[int, float] = {}
    unplug: dict[int, float] = {}
    stalls: dict[int, list[tuple[float, float]]] = {c: [] for c in CAMERA_IDS}
    drops: dict[int, list[tuple[float, int]]] = {c: [] for c in CAMERA_IDS}
    jitter = 0.0
    for item in filter(None, (part.strip() for part in text.split(","))):
        kind, _, value = item.partition("=")
        kind = kind.strip().lower()
        pattern = _PATTERNS.get(kind)
        match = pattern.fullmatch(value.strip()) if pattern else None
        if match is None:
            forms = ", ".join(_SYNTAX.values())
            raise CaptureError(f"--simulate {item}: not a fault; use {forms}")
        groups = match.groups()
        if kind == "jitter":
            jitter = float(groups[0])
            if not 0 <= jitter < 8:
                raise CaptureError(f"--simulate {item}: jitter must be 0-8 ms (under half a frame interval)")
            continue
        camera = int(groups[0])
        if kind == "stall":
            start, seconds = float(groups[1]), float(groups[2])
            if start < 0 or seconds <= 0:
                raise CaptureError(f"--simulate {item}: START must be >= 0 and SECONDS positive")
            stalls[camera].append((start, seconds))
        elif kind == "drop":
            start, frames = float(groups[1]), int(groups[2])
            if start < 0 or frames <= 0:
                raise CaptureError(f"--simulate {item}: START must be >= 0 and FRAMES positive")
            drops[camera].append((start, frames))
        elif kind == "drift":
            ppm = float(groups[1])
            if abs(ppm) >= 100_000:
                raise CaptureError(f"--simulate {item}: a drift of {ppm:g} ppm is not a clock error")
            drift_ppm[camera] = ppm
        elif kind == "fps":
            rate = float(groups[1])
            if not 0 < rate <= 240:
                raise CaptureError(f"--simulate {item}: RATE must be 0-240 fps")
            fps[camera] = rate
        else:  # unplug
            start = float(groups[1])
            if start < 0:
                raise CaptureError(f"--simulate {item}: START must be >= 0")
            unplug[camera] = start
    plan = {
        c: CameraFaults(
            stalls=tuple(stalls[c]),
            drops=tuple(drops[c]),
            drift_ppm=drift_ppm.get(c, 0.0),
            fps=fps.get(c),
            unplug=unplug.get(c),
        )
        for c in CAMERA_IDS
    }
    return FaultPlan(plan, jitter)
