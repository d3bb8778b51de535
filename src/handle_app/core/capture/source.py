"""The camera-source protocol the recorder reads from, and the frames it delivers.

Every source (a V4L2 camera, the synthetic rig's camera, a replayed session's camera)
delivers what a PS Eye on the ov534 driver delivers: packed YUYV frames (H, 2 W) uint8
(``Y0 U Y1 V`` per pair of pixels), each with the kernel's timestamp converted to
absolute Unix time and the driver's sequence number. The recorder never knows which
kind of source it has.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Protocol, runtime_checkable

import numpy as np

from handle_app.core.capture.clock import CLOCK

WIDTH = 640
HEIGHT = 480
FPS = 60.0
PIXEL_FORMAT = "YUYV"


@dataclass(frozen=True, slots=True, eq=False)
class Frame:
    """One frame as a camera delivers it.

    Attributes:
        data: (H, 2 W) uint8 packed YUYV; the source never reuses the array.
        timestamp: when the frame was captured, absolute seconds on the recording's
            one clock (:data:`~handle_app.core.capture.clock.CLOCK`: the kernel's
            CLOCK_MONOTONIC buffer timestamp plus the process's offset to Unix time).
        sequence: the driver's frame counter (gaps in it are dropped frames).
    """

    data: np.ndarray
    timestamp: float
    sequence: int

    @property
    def height(self) -> int:
        """Rows of the image."""
        return int(self.data.shape[0])

    @property
    def width(self) -> int:
        """Columns of the image (half the YUYV row length in bytes)."""
        return int(self.data.shape[1] // 2)


class ControlKind(StrEnum):
    """What values a camera control takes."""

    INTEGER = "integer"
    BOOLEAN = "boolean"
    MENU = "menu"
    OTHER = "other"


@dataclass(frozen=True)
class ControlInfo:
    """One camera control (``gain``, ``gain_automatic``).

    Attributes:
        name: its stable name: for a standard control the name of its V4L2 control
            id (``V4L2_CID_AUTOGAIN`` is ``gain_automatic`` whatever the driver calls
            it), else the driver's label in linuxpy's config form.
        label: the driver's name of it (``Gain, Automatic``).
        kind: integer, boolean, menu or other.
        minimum, maximum, step, default: its range as the driver gives it.
        value: its value when read.
        id: the V4L2 control id (``V4L2_CID_*``), 0 where there is none.
        inactive: the driver flags it inactive (``V4L2_CTRL_FLAG_INACTIVE``: it has
            no effect now, e.g. exposure while automatic exposure is on).
        read_only: it cannot be set (``V4L2_CTRL_FLAG_READ_ONLY``).
    """

    name: str
    label: str
    kind: ControlKind
    minimum: int
    maximum: int
    step: int
    default: int
    value: int
    id: int = 0
    inactive: bool = False
    read_only: bool = False


@dataclass(frozen=True)
class SourceInfo:
    """What a source delivers, for root.xml and the user.

    Attributes:
        device: ``/dev/video0``, ``synthetic:tip-to-tip`` or ``replay:SESSION/cam_1``.
        width, height: image size in pixels.
        pixel_format: always ``YUYV``.
        fps: the frame rate the driver grants (the recorder refuses a camera whose
            grant differs from the rate asked, and measures the real rate).
        description: a line for listings (driver, card, bus).
        stable_name: a name that survives reboots and replugs
            (``/dev/v4l/by-path/...``), "" where there is none.
        bus: the USB bus address (``usb-0000:00:14.0-1``), "" where there is none.
        driver: the kernel driver (``ov534``, ``uvcvideo``), "" where there is none.
    """

    device: str
    width: int = WIDTH
    height: int = HEIGHT
    pixel_format: str = PIXEL_FORMAT
    fps: float = FPS
    description: str = ""
    stable_name: str = ""
    bus: str = ""
    driver: str = ""


@runtime_checkable
class FrameSource(Protocol):
    """One camera: ``open``, ``start``, ``read`` frames, ``stop``, ``close``.

    ``read(timeout)`` blocks (without spinning) until the next frame and returns it, or
    returns None when no frame came within ``timeout`` seconds or the source has ended
    (a replay at its last frame: then :attr:`finished` is true). A camera that fails
    (unplugged, busy) raises :class:`~handle_app.core.errors.CaptureError` naming its
    device. Controls are read and set by name (:class:`ControlInfo`).
    """

    @property
    def info(self) -> SourceInfo:
        """The device and the format it delivers."""
        ...

    @property
    def finished(self) -> bool:
        """No more frames will come (a finite source at its end)."""
        ...

    def open(self) -> None:
        """Open the device and configure it (format, rate, buffers, controls)."""
        ...

    def start(self) -> None:
        """Start streaming."""
        ...

    def read(self, timeout: float) -> Frame | None:
        """The next frame, or None after ``timeout`` seconds without one."""
        ...

    def stop(self) -> None:
        """Stop streaming (``start`` may follow)."""
        ...

    def close(self) -> None:
        """Release the device; safe to call twice."""
        ...

    def controls(self) -> dict[str, ControlInfo]:
        """Every control by name, with its current value."""
        ...

    def set_control(self, name: str, value: int) -> None:
        """Set control ``name``; CaptureError for an unknown name or a refused value."""
        ...


@dataclass
class SharedClock:
    """A common start time for sources that pace themselves (synthetic, replay).

    The first source to start sets it; the others follow it, so their frames are
    captured at the same moments, as hardware-synchronised cameras would be.
    """

    start_time: float | None = None
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False)
    epoch: float | None = None
    """Where simulated faults count their times from (the recording's start), None: ``start_time``."""

    def anchor(self, *, lead: float = 0.05) -> float:
        """The shared start (on :data:`CLOCK`); set ``lead`` seconds ahead on first call."""
        with self.lock:
            if self.start_time is None:
                self.start_time = CLOCK.now() + lead
            return self.start_time

    def reset(self) -> None:
        """Forget the start (the sources restart together on the next ``anchor``)."""
        with self.lock:
            self.start_time = None


def wait_until(deadline: float, stop: threading.Event) -> bool:
    """Sleep until ``deadline`` on :data:`CLOCK` or until ``stop`` is set; True if the deadline came."""
    remaining = deadline - CLOCK.now()
    if remaining > 0:
        return not stop.wait(remaining)
    return not stop.is_set()
