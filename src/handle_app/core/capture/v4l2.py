"""A PlayStation Eye (or any V4L2 camera) through linuxpy: YUYV 640x480 at 60 fps, mmap buffers.

Opening a camera sets the format (YUYV, 640x480) and the rate explicitly (the ov534
driver starts at 30 fps and echoes whatever rate is asked, so the recorder measures the
real rate from the timestamps), turns automatic gain, exposure and white balance off
(thesis figure 5.7: automatic adjustment makes segmentation unstable), applies the
controls asked for by name, and maps 4-8 kernel buffers. Each frame carries the
kernel's buffer timestamp (CLOCK_MONOTONIC) converted to Unix time with an offset
measured when the camera is opened, and the driver's sequence number.

linuxpy's functional layer (``linuxpy.video.device``: ``set_format``, ``dequeue_buffer``
...) is called on a file descriptor of our own; the tests fake its ``ioctl`` and
``mem_map`` with an in-memory device.
"""

from __future__ import annotations

import contextlib
import errno
import glob
import mmap
import os
import re
import select
import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from linuxpy.video import device as lpd

from handle_app.core.capture.source import (
    FPS,
    HEIGHT,
    PIXEL_FORMAT,
    WIDTH,
    ControlInfo,
    ControlKind,
    Frame,
    SourceInfo,
)
from handle_app.core.errors import CaptureError

DEFAULT_BUFFERS = 6
CAPTURE = lpd.BufferType.VIDEO_CAPTURE
MMAP = lpd.Memory.MMAP

# automatic adjustments turned off on open: control id -> the value that means "manual"
MANUAL_SETTINGS = {
    int(lpd.ControlID.AUTOGAIN): 0,
    int(lpd.ControlID.AUTO_WHITE_BALANCE): 0,
    int(lpd.ControlID.EXPOSURE_AUTO): int(lpd.raw.ExposureAutoType.MANUAL),
}
_KINDS = {
    int(lpd.ControlType.INTEGER): ControlKind.INTEGER,
    int(lpd.ControlType.BOOLEAN): ControlKind.BOOLEAN,
    int(lpd.ControlType.MENU): ControlKind.MENU,
}
_LOST = (errno.ENODEV, errno.EIO, errno.ENXIO, errno.EPIPE)


def control_name(label: str) -> str:
    """linuxpy's config name of a control: ``Gain, Automatic`` -> ``gain_automatic``."""
    name = label.lower().replace("(", "").replace(")", "")
    return name.replace(", ", "_").replace(" ", "_")


def monotonic_offset(samples: int = 5) -> float:
    """``time.time() - time.monotonic()``, taken from the tightest of ``samples`` readings."""
    best: tuple[float, float] | None = None
    for _ in range(samples):
        before = time.monotonic()
        wall = time.time()
        after = time.monotonic()
        if best is None or after - before < best[0]:
            best = (after - before, wall - (before + after) / 2)
    assert best is not None
    return best[1]


def _describe(error: OSError) -> str:
    if error.errno == errno.EBUSY:
        return "it is busy: another program (or another handle-app) is using it; close that first"
    if error.errno in (errno.ENOENT, errno.ENODEV, errno.ENXIO):
        return "no such camera; is it plugged in? (handle-app record --list)"
    if error.errno in (errno.EACCES, errno.EPERM):
        return "permission denied; add yourself to the 'video' group"
    return error.strerror or str(error)


@dataclass(frozen=True)
class CameraListing:
    """A video device found by :func:`list_cameras`.

    Attributes:
        path: ``/dev/videoN``.
        driver, card, bus: as the driver reports them (``ov534``, ``USB Camera-B4.09.24.1``).
        yuyv: it offers YUYV capture.
        problem: why it could not be queried (busy, no permission), else None.
    """

    path: str
    driver: str = ""
    card: str = ""
    bus: str = ""
    yuyv: bool = False
    problem: str | None = None

    def __str__(self) -> str:
        if self.problem:
            return f"{self.path}: {self.problem}"
        formats = "YUYV" if self.yuyv else "no YUYV"
        return f"{self.path}: {self.card} (driver {self.driver}, {self.bus}, {formats})"


def video_device_paths(pattern: str = "/dev/video*") -> list[str]:
    """``/dev/video*`` in numeric order."""
    found = glob.glob(pattern)
    return sorted(found, key=lambda p: (len(p), p))


def list_cameras(paths: list[str] | None = None) -> list[CameraListing]:
    """The video capture devices present (metadata-only nodes are left out)."""
    listings = []
    for path in video_device_paths() if paths is None else paths:
        try:
            fd = os.open(path, os.O_RDWR | os.O_NONBLOCK)
        except OSError as error:
            listings.append(CameraListing(path, problem=_describe(error)))
            continue
        try:
            caps = lpd.read_capabilities(fd)
            device_caps = (
                caps.device_caps if caps.capabilities & lpd.Capability.DEVICE_CAPS else caps.capabilities
            )
            if not device_caps & lpd.Capability.VIDEO_CAPTURE:
                continue
            formats = {f.pixel_format for f in lpd.iter_read_formats(fd, CAPTURE)}
            listings.append(
                CameraListing(
                    path,
                    driver=caps.driver.decode(errors="replace"),
                    card=caps.card.decode(errors="replace"),
                    bus=caps.bus_info.decode(errors="replace"),
                    yuyv=lpd.PixelFormat.YUYV in formats,
                )
            )
        except OSError as error:
            listings.append(CameraListing(path, problem=_describe(error)))
        finally:
            os.close(fd)
    return listings


class V4L2Camera:
    """One V4L2 camera (a :class:`~handle_app.core.capture.source.FrameSource`).

    Args:
        path: ``/dev/videoN``.
        width, height, fps: the format asked for (YUYV).
        buffers: kernel buffers to map, 4-8.
        controls: control name -> value, applied after the automatic ones are off.
        manual: turn automatic gain, exposure and white balance off on open.
    """

    def __init__(
        self,
        path: str,
        *,
        width: int = WIDTH,
        height: int = HEIGHT,
        fps: float = FPS,
        buffers: int = DEFAULT_BUFFERS,
        controls: Mapping[str, int] | None = None,
        manual: bool = True,
    ) -> None:
        if not 4 <= buffers <= 8:
            raise CaptureError(f"{path}: use 4-8 buffers, not {buffers}")
        self.path = path
        self.width, self.height, self.fps = width, height, fps
        self.buffer_count = buffers
        self.requested_controls = dict(controls or {})
        self.manual = manual
        self.driver_fps: float = fps
        self.card = ""
        self._fd: int | None = None
        self._buffers: list[mmap.mmap] = []
        self._controls: dict[str, lpd.raw.v4l2_query_ext_ctrl] = {}
        self._offset = 0.0
        self._streaming = False
        self._frame_bytes = width * height * 2

    # FrameSource ---------------------------------------------------------------------
    @property
    def info(self) -> SourceInfo:
        """The device and its negotiated format."""
        return SourceInfo(self.path, self.width, self.height, PIXEL_FORMAT, self.driver_fps, self.card)

    @property
    def finished(self) -> bool:
        """A camera never ends by itself."""
        return False

    def _error(self, what: str, error: OSError) -> CaptureError:
        return CaptureError(f"{self.path}: {what} failed: {_describe(error)}")

    def open(self) -> None:
        """Open, set format, rate, controls and buffers.

        Raises:
            CaptureError: no such device, busy, no YUYV at the size, no streaming.
        """
        if self._fd is not None:
            return
        try:
            self._fd = os.open(self.path, os.O_RDWR | os.O_NONBLOCK)
        except OSError as error:
            raise self._error("opening the camera", error) from error
        try:
            self._configure()
        except BaseException:
            self.close()
            raise

    def _configure(self) -> None:
        fd = self._fd
        step = "querying the camera"
        try:
            caps = lpd.read_capabilities(fd)
            self.card = caps.card.decode(errors="replace")
            device_caps = (
                caps.device_caps if caps.capabilities & lpd.Capability.DEVICE_CAPS else caps.capabilities
            )
            if not device_caps & lpd.Capability.VIDEO_CAPTURE or not device_caps & lpd.Capability.STREAMING:
                raise CaptureError(f"{self.path}: is not a streaming video capture device ({self.card})")
            step = "setting the format"
            lpd.set_format(fd, CAPTURE, self.width, self.height, PIXEL_FORMAT)
            fmt = lpd.get_format(fd, CAPTURE)
            if (fmt.width, fmt.height, fmt.pixel_format) != (self.width, self.height, lpd.PixelFormat.YUYV):
                raise CaptureError(
                    f"{self.path}: asked for YUYV {self.width}x{self.height}, the driver gives "
                    f"{fmt.pixel_format.name} {fmt.width}x{fmt.height}; this camera cannot be recorded"
                )
            self._frame_bytes = self.width * self.height * 2
            step = "setting the frame rate"
            lpd.set_fps(fd, CAPTURE, self.fps)
            self.driver_fps = float(lpd.get_fps(fd, CAPTURE))
            step = "reading the controls"
            self._controls = {}
            for ctrl in lpd.iter_read_controls(fd):
                if ctrl.type == lpd.ControlType.CTRL_CLASS:
                    continue
                self._controls[control_name(ctrl.name.decode(errors="replace"))] = ctrl
            if self.manual:
                step = "turning automatic gain, exposure and white balance off"
                by_id = {int(c.id): c for c in self._controls.values()}
                for control_id, value in MANUAL_SETTINGS.items():
                    if control_id in by_id:
                        lpd.set_control(fd, control_id, value)
            for name, value in self.requested_controls.items():
                self.set_control(name, value)
            step = "mapping the buffers"
            lpd.request_buffers(fd, CAPTURE, MMAP, self.buffer_count)
            for index in range(self.buffer_count):
                buffer = lpd.query_buffer(fd, CAPTURE, MMAP, index)
                self._buffers.append(lpd.mmap_from_buffer(fd, buffer))
            self._offset = monotonic_offset()
        except OSError as error:
            raise self._error(step, error) from error

    def start(self) -> None:
        """Queue every buffer and start streaming."""
        fd = self._require()
        try:
            for index in range(len(self._buffers)):
                lpd.enqueue_buffer(fd, CAPTURE, MMAP, 0, index)
            lpd.stream_on(fd, CAPTURE)
        except OSError as error:
            raise self._error("starting the stream", error) from error
        self._streaming = True
        self._offset = monotonic_offset()

    def _require(self) -> int:
        if self._fd is None:
            raise CaptureError(f"{self.path}: the camera is not open")
        return self._fd

    def read(self, timeout: float) -> Frame | None:
        """The next frame (waiting in ``select``), None after ``timeout`` s without one.

        A buffer the driver marks as broken, or that is short, is given back and not
        delivered (its frame counts as dropped from the sequence gap).

        Raises:
            CaptureError: the camera was unplugged or stopped responding.
        """
        fd = self._require()
        if not self._streaming:
            raise CaptureError(f"{self.path}: read() while not streaming; call start()")
        try:
            ready, _, _ = select.select([fd], [], [], timeout)
            if not ready:
                return None
            try:
                buffer = lpd.dequeue_buffer(fd, CAPTURE, MMAP)
            except BlockingIOError:
                return None
            try:
                broken = buffer.flags & lpd.BufferFlag.ERROR or buffer.bytesused < self._frame_bytes
                data = None
                if not broken:
                    raw = self._buffers[buffer.index][: self._frame_bytes]
                    data = np.frombuffer(raw, dtype=np.uint8).reshape(self.height, 2 * self.width)
            finally:
                lpd.enqueue_buffer(fd, CAPTURE, MMAP, 0, buffer.index)
        except OSError as error:
            if error.errno in _LOST:
                raise CaptureError(
                    f"{self.path}: the camera was unplugged or stopped responding ({error.strerror}); "
                    "the frames recorded so far are kept"
                ) from error
            raise self._error("reading a frame", error) from error
        if data is None:
            return None
        timestamp = buffer.timestamp.secs + buffer.timestamp.usecs * 1e-6 + self._offset
        return Frame(data, timestamp, int(buffer.sequence))

    def stop(self) -> None:
        """Stop streaming (errors of a vanished device are ignored)."""
        if self._fd is not None and self._streaming:
            self._streaming = False
            with contextlib.suppress(OSError):
                lpd.stream_off(self._fd, CAPTURE)

    def close(self) -> None:
        """Stop, unmap the buffers and close the device; safe to call twice."""
        if self._fd is None:
            return
        self.stop()
        for buffer in self._buffers:
            buffer.close()
        self._buffers = []
        with contextlib.suppress(OSError):
            lpd.free_buffers(self._fd, CAPTURE, MMAP)
        os.close(self._fd)
        self._fd = None

    def controls(self) -> dict[str, ControlInfo]:
        """The camera's controls by name, with their current values."""
        fd = self._require()
        out = {}
        for name, ctrl in self._controls.items():
            try:
                value = int(lpd.get_control(fd, ctrl.id))
            except OSError:
                value = int(ctrl.default_value)
            out[name] = ControlInfo(
                name=name,
                label=ctrl.name.decode(errors="replace"),
                kind=_KINDS.get(int(ctrl.type), ControlKind.OTHER),
                minimum=int(ctrl.minimum),
                maximum=int(ctrl.maximum),
                step=int(ctrl.step),
                default=int(ctrl.default_value),
                value=value,
            )
        return out

    def set_control(self, name: str, value: int) -> None:
        """Set control ``name`` (``brightness``, ``gain``, ``exposure`` ...).

        Raises:
            CaptureError: unknown name, value out of range, or the driver refused it.
        """
        fd = self._require()
        ctrl = self._controls.get(name)
        if ctrl is None:
            known = ", ".join(sorted(self._controls)) or "none"
            raise CaptureError(f"{self.path}: no control '{name}'; it has {known}")
        if not ctrl.minimum <= value <= ctrl.maximum:
            raise CaptureError(f"{self.path}: {name} must be {ctrl.minimum}-{ctrl.maximum}, not {value}")
        try:
            lpd.set_control(fd, ctrl.id, int(value))
        except OSError as error:
            raise self._error(f"setting {name} to {value}", error) from error


def parse_device_list(text: str) -> list[str]:
    """``/dev/video0,/dev/video2,4`` -> paths (a bare number is ``/dev/videoN``)."""
    paths = []
    for item in filter(None, (part.strip() for part in text.split(","))):
        paths.append(f"/dev/video{item}" if re.fullmatch(r"\d+", item) else item)
    return paths
