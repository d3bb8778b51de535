"""A PlayStation Eye (or any V4L2 camera) through linuxpy: YUYV 640x480 at 60 fps, mmap buffers.

Opening a camera sets the format (YUYV, 640x480, read back as the raw fourcc so a
format linuxpy does not know is named, not a traceback) and the rate explicitly (the
ov534 driver starts at 30 fps); the rate is checked against the rates the driver
lists for the format (``VIDIOC_ENUM_FRAMEINTERVALS``) and against the one it grants
(``VIDIOC_G_PARM``): the recorder refuses a camera that does not run at the rate
asked. Automatic gain, exposure and white balance are turned off by control id
(thesis figure 5.7: automatic adjustment makes segmentation unstable), the controls
asked for are applied by name (:mod:`~handle_app.core.capture.v4l2_controls`), and as
many kernel buffers are mapped as the driver grants (``VIDIOC_REQBUFS`` may give
fewer or more than asked). Each frame carries the kernel's buffer timestamp on the
recording clock when the buffer says it is CLOCK_MONOTONIC
(``V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC``; otherwise the time it was dequeued), and the
driver's sequence number. Rows are read with the driver's line stride
(``bytesperline``).

linuxpy's functional layer (``linuxpy.video.device``: ``set_format``, ``dequeue_buffer``
...) is called on a file descriptor of our own; the tests fake its ``ioctl`` and
``mem_map`` with an in-memory device that behaves as the kernel does.
"""

from __future__ import annotations

import contextlib
import errno
import glob
import mmap
import os
import re
import select
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
from linuxpy.video import device as lpd

from handle_app.core.capture.clock import CLOCK, RecordingClock
from handle_app.core.capture.identity import UsbLocation, by_path_names, resolve_device, usb_location
from handle_app.core.capture.source import (
    FPS,
    HEIGHT,
    PIXEL_FORMAT,
    WIDTH,
    ControlInfo,
    Frame,
    SourceInfo,
)
from handle_app.core.capture.v4l2_controls import (
    V4L2Control,
    control_name,
    find_control,
    manual_settings,
    read_controls,
    value_problem,
)
from handle_app.core.errors import CaptureError

__all__ = ["CameraListing", "V4L2Camera", "control_name", "list_cameras", "parse_device_list"]

DEFAULT_BUFFERS = 6
MIN_BUFFERS = 2
CAPTURE = lpd.BufferType.VIDEO_CAPTURE
MMAP = lpd.Memory.MMAP
YUYV = int(lpd.PixelFormat.YUYV)
TIMESTAMP_MASK = 0xE000  # V4L2_BUF_FLAG_TIMESTAMP_MASK
RATE_MATCH = 0.001
"""Rates closer than this fraction are the same rate (60 and 60000/1001 are not)."""
_LOST = (errno.ENODEV, errno.EIO, errno.ENXIO, errno.EPIPE)


def _describe(error: OSError) -> str:
    if error.errno == errno.EBUSY:
        return "it is busy: another program (or another handle-app) is using it; close that first"
    if error.errno in (errno.ENOENT, errno.ENODEV, errno.ENXIO):
        return "no such camera; is it plugged in? (handle-app record --list)"
    if error.errno in (errno.EACCES, errno.EPERM):
        return "permission denied; add yourself to the 'video' group (usermod -aG video $USER, log in again)"
    if error.errno == errno.ENOSPC:
        # uvcvideo and gspca fail STREAMON with ENOSPC when the USB bus has no isochronous
        # bandwidth left for the stream (uvc_video.c, gspca.c: "no space left on device")
        return (
            "the USB bus has no bandwidth left for this camera (the kernel says 'No space left on "
            "device'); plug it into a port of another USB controller (handle-app record --list shows "
            "which cameras share a bus)"
        )
    return error.strerror or str(error)


def fourcc(code: int) -> str:
    """A pixel format's four characters (``YUYV``), for formats linuxpy does not know too."""
    return "".join(chr((code >> (8 * i)) & 0xFF) for i in range(4)).strip() or f"0x{code:08x}"


@dataclass(frozen=True)
class RateRange:
    """Rates a driver offers for one format and size: one rate, or a range with a step."""

    minimum: float
    maximum: float
    step: float = 0.0

    def offers(self, fps: float) -> bool:
        """``fps`` is one of these rates."""
        if self.maximum <= 0:
            return True  # the driver lists no rates: nothing to check
        if abs(fps / self.maximum - 1) <= RATE_MATCH or abs(fps / max(self.minimum, 1e-9) - 1) <= RATE_MATCH:
            return True
        return self.minimum < fps < self.maximum and self.step == 0

    def __str__(self) -> str:
        if self.minimum == self.maximum:
            return f"{self.maximum:g}"
        return f"{self.minimum:g}-{self.maximum:g}"


def frame_rates(fd: int, width: int = WIDTH, height: int = HEIGHT) -> list[RateRange]:
    """The rates the driver lists for YUYV at ``width`` x ``height`` (VIDIOC_ENUM_FRAMEINTERVALS)."""
    rates = []
    for frame_type in lpd.iter_read_frame_intervals(fd, YUYV, width, height):
        low, high = float(frame_type.min_fps or 0), float(frame_type.max_fps or 0)
        rates.append(RateRange(min(low, high), max(low, high), float(frame_type.step_fps or 0)))
    return [r for r in rates if r.maximum > 0]


def _pixel_formats(fd: int) -> list[str]:
    description = lpd.raw.v4l2_fmtdesc()
    description.type = CAPTURE
    return [fourcc(int(f.pixelformat)) for f in lpd.iter_read(fd, lpd.IOC.ENUM_FMT, description)]


def _device_caps(caps: lpd.raw.v4l2_capability) -> int:
    return int(caps.device_caps if caps.capabilities & lpd.Capability.DEVICE_CAPS else caps.capabilities)


@dataclass(frozen=True)
class CameraListing:
    """A video device found by :func:`list_cameras`.

    Attributes:
        path: ``/dev/videoN``.
        driver, card, bus: as the driver reports them (``ov534``, ``USB Camera-B4.09.24.1``).
        yuyv: it offers YUYV capture.
        problem: why it cannot be used (no permission, no YUYV), else None.
        busy: another program streams from it now (``VIDIOC_REQBUFS`` says EBUSY).
        by_path: its ``/dev/v4l/by-path`` name (stable across reboots), "" if none.
        usb: its USB bus and port, None where sysfs does not tell.
        formats: the pixel formats it offers (fourcc).
        rates: the rates it offers for YUYV 640x480.
    """

    path: str
    driver: str = ""
    card: str = ""
    bus: str = ""
    yuyv: bool = False
    problem: str | None = None
    busy: bool = False
    by_path: str = ""
    usb: UsbLocation | None = None
    formats: tuple[str, ...] = ()
    rates: tuple[RateRange, ...] = field(default=())

    @property
    def usable(self) -> bool:
        """It can record: YUYV, and nothing in the way."""
        return self.yuyv and self.problem is None and not self.busy

    @property
    def name(self) -> str:
        """Its stable name where it has one, else its device."""
        return self.by_path or self.path

    def __str__(self) -> str:
        if self.problem and not self.driver:
            return f"{self.path}: {self.problem}"
        rates = ", ".join(str(r) for r in self.rates) or "not listed"
        lines = [
            f"{self.path}: {self.card} (driver {self.driver}, {self.bus})",
            f"    by-path: {self.by_path or 'none (udev gives it no stable name)'}",
            f"    usb: {self.usb or 'unknown'}",
            f"    formats: {', '.join(self.formats) or 'none'}; YUYV 640x480 fps: {rates}",
        ]
        if self.problem:
            lines.append(f"    cannot be used: {self.problem}")
        if self.busy:
            lines.append(f"    busy: {_describe(OSError(errno.EBUSY, 'busy'))}")
        return "\n".join(lines)


def video_device_paths(pattern: str = "/dev/video*") -> list[str]:
    """``/dev/video*`` in numeric order."""
    found = glob.glob(pattern)
    return sorted(found, key=lambda p: (len(p), p))


def _probe(path: str, fd: int, names: Mapping[str, str]) -> CameraListing | None:
    caps = lpd.read_capabilities(fd)
    if not _device_caps(caps) & lpd.Capability.VIDEO_CAPTURE:
        return None  # a metadata node (uvcvideo makes one per camera)
    formats = tuple(_pixel_formats(fd))
    busy = False
    try:
        lpd.free_buffers(fd, CAPTURE, MMAP)  # REQBUFS 0: EBUSY if another file streams (vb2)
    except OSError as error:
        busy = error.errno == errno.EBUSY
    problem = None if "YUYV" in formats else f"it offers no YUYV ({', '.join(formats) or 'no format'})"
    return CameraListing(
        path,
        driver=caps.driver.decode(errors="replace"),
        card=caps.card.decode(errors="replace"),
        bus=caps.bus_info.decode(errors="replace"),
        yuyv="YUYV" in formats,
        problem=problem,
        busy=busy,
        by_path=names.get(os.path.realpath(path), ""),
        usb=usb_location(path),
        formats=formats,
        rates=tuple(frame_rates(fd)) if "YUYV" in formats else (),
    )


def list_cameras(paths: list[str] | None = None) -> list[CameraListing]:
    """The video capture devices present, usable or not (metadata-only nodes are left out)."""
    listings = []
    names = by_path_names()
    for path in video_device_paths() if paths is None else paths:
        try:
            fd = os.open(resolve_device(path), os.O_RDWR | os.O_NONBLOCK)
        except OSError as error:
            listings.append(CameraListing(path, problem=_describe(error), by_path=names.get(path, "")))
            continue
        try:
            listing = _probe(path, fd, names)
            if listing is not None:
                listings.append(listing)
        except OSError as error:
            listings.append(CameraListing(path, problem=_describe(error)))
        finally:
            os.close(fd)
    return listings


class V4L2Camera:
    """One V4L2 camera (a :class:`~handle_app.core.capture.source.FrameSource`).

    Args:
        path: ``/dev/videoN`` or its ``/dev/v4l/by-path`` link.
        width, height, fps: the format asked for (YUYV).
        buffers: kernel buffers to ask for, 4-8 (the driver may grant other counts).
        controls: control name -> value, applied after the automatic ones are off.
        manual: turn automatic gain, exposure and white balance off on open.
        clock: the recording clock the frames are stamped on.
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
        clock: RecordingClock = CLOCK,
    ) -> None:
        if not 4 <= buffers <= 8:
            raise CaptureError(f"{path}: use 4-8 buffers, not {buffers}")
        self.path = path
        self.width, self.height, self.fps = width, height, fps
        self.buffer_count = buffers
        self.requested_controls = dict(controls or {})
        self.manual = manual
        self.clock = clock
        self.driver_fps: float = fps
        self.card = ""
        self.driver = ""
        self.bus = ""
        self.stable_name = path if path.startswith("/dev/v4l/") else ""
        self.warnings: list[str] = []
        self.kernel_timestamps = True
        self.rates: list[RateRange] = []
        self._fd: int | None = None
        self._buffers: list[mmap.mmap] = []
        self._controls: dict[str, V4L2Control] = {}
        self._streaming = False
        self._stride = 2 * width

    # FrameSource ---------------------------------------------------------------------
    @property
    def info(self) -> SourceInfo:
        """The device and its negotiated format."""
        return SourceInfo(
            self.path,
            self.width,
            self.height,
            PIXEL_FORMAT,
            self.driver_fps,
            self.card,
            stable_name=self.stable_name,
            bus=self.bus,
            driver=self.driver,
        )

    @property
    def finished(self) -> bool:
        """A camera never ends by itself."""
        return False

    def _error(self, what: str, error: OSError) -> CaptureError:
        return CaptureError(f"{self.path}: {what} failed: {_describe(error)}")

    def open(self) -> None:
        """Open, set format, rate, controls and buffers.

        Raises:
            CaptureError: no such device, busy, no YUYV at the size, the rate not
                offered or not granted, no streaming, too few buffers.
        """
        if self._fd is not None:
            return
        try:
            self._fd = os.open(resolve_device(self.path), os.O_RDWR | os.O_NONBLOCK)
        except OSError as error:
            raise self._error("opening the camera", error) from error
        try:
            self._configure(self._fd)
        except BaseException:
            self.close()
            raise

    def _configure(self, fd: int) -> None:
        step = "querying the camera"
        try:
            caps = lpd.read_capabilities(fd)
            self.card = caps.card.decode(errors="replace")
            self.driver = caps.driver.decode(errors="replace")
            self.bus = caps.bus_info.decode(errors="replace")
            if not self.stable_name:
                self.stable_name = by_path_names().get(os.path.realpath(self.path), "")
            device_caps = _device_caps(caps)
            if not device_caps & lpd.Capability.VIDEO_CAPTURE or not device_caps & lpd.Capability.STREAMING:
                raise CaptureError(f"{self.path}: is not a streaming video capture device ({self.card})")
            step = "setting the format"
            self._set_format(fd)
            step = "setting the frame rate"
            self._set_rate(fd)
            step = "reading the controls"
            self._controls = read_controls(fd)
            if self.manual:
                step = "turning automatic gain, exposure and white balance off"
                settings, self.warnings = manual_settings(self._controls)
                for control_id, value in settings.items():
                    lpd.set_control(fd, control_id, value)
                self._controls = read_controls(fd)  # flags change: exposure is no longer inactive
            for name, value in self.requested_controls.items():
                self.set_control(name, value)
            step = "mapping the buffers"
            self._map_buffers(fd)
        except OSError as error:
            raise self._error(step, error) from error

    def _set_format(self, fd: int) -> None:
        lpd.set_format(fd, CAPTURE, self.width, self.height, PIXEL_FORMAT)
        fmt = lpd.get_raw_format(fd, CAPTURE).fmt.pix  # raw: a fourcc linuxpy lacks is no error
        if (fmt.width, fmt.height, int(fmt.pixelformat)) != (self.width, self.height, YUYV):
            raise CaptureError(
                f"{self.path}: asked for YUYV {self.width}x{self.height}, the driver gives "
                f"{fourcc(int(fmt.pixelformat))} {fmt.width}x{fmt.height}; this camera cannot be recorded"
            )
        # the driver's line stride; 0 means packed rows (V4L2 spec, "struct v4l2_pix_format")
        self._stride = int(fmt.bytesperline) or 2 * self.width
        if self._stride < 2 * self.width:
            raise CaptureError(
                f"{self.path}: the driver gives {self._stride} bytes a line, fewer than YUYV "
                f"{self.width} pixels need ({2 * self.width}); this camera cannot be recorded"
            )

    def _set_rate(self, fd: int) -> None:
        self.rates = frame_rates(fd, self.width, self.height)
        if self.rates and not any(r.offers(self.fps) for r in self.rates):
            offered = ", ".join(str(r) for r in self.rates)
            raise CaptureError(
                f"{self.path}: the driver offers YUYV {self.width}x{self.height} at {offered} fps, not "
                f"{self.fps:g}; this camera cannot record at {self.fps:g} fps"
            )
        lpd.set_fps(fd, CAPTURE, self.fps)
        granted = lpd.get_fps(fd, CAPTURE)
        self.driver_fps = float(granted) if isinstance(granted, Fraction) and granted > 0 else 0.0

    def _map_buffers(self, fd: int) -> None:
        granted = lpd.request_buffers(fd, CAPTURE, MMAP, self.buffer_count)
        count = int(granted.count)  # the driver may grant fewer or more (VIDIOC_REQBUFS)
        if count < MIN_BUFFERS:
            raise CaptureError(
                f"{self.path}: the driver granted {count} buffer(s), at least {MIN_BUFFERS} are needed; "
                "close other programs using video memory"
            )
        self.buffer_count = count
        for index in range(count):
            buffer = lpd.query_buffer(fd, CAPTURE, MMAP, index)
            self._buffers.append(lpd.mmap_from_buffer(fd, buffer))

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

    def _require(self) -> int:
        if self._fd is None:
            raise CaptureError(f"{self.path}: the camera is not open")
        return self._fd

    def read(self, timeout: float) -> Frame | None:
        """The next frame (waiting in ``select``), None after ``timeout`` s without one.

        A buffer the driver marks as broken, or that is short, is given back and not
        delivered (its frame counts as dropped from the sequence gap). After
        :meth:`stop` it returns None (DQBUF on a stopped stream fails with EINVAL).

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
            received = self.clock.now()
            try:
                data = self._image(buffer)
            finally:
                lpd.enqueue_buffer(fd, CAPTURE, MMAP, 0, buffer.index)
        except OSError as error:
            if not self._streaming and error.errno == errno.EINVAL:
                return None  # stopped while waiting: not a fault
            if error.errno in _LOST:
                raise CaptureError(
                    f"{self.path}: the camera was unplugged or stopped responding ({error.strerror}); "
                    "the frames recorded so far are kept"
                ) from error
            raise self._error("reading a frame", error) from error
        if data is None:
            return None
        return Frame(data, self._timestamp(buffer, received), int(buffer.sequence))

    def _image(self, buffer: lpd.raw.v4l2_buffer) -> np.ndarray | None:
        row = 2 * self.width
        needed = self._stride * (self.height - 1) + row
        if buffer.flags & lpd.BufferFlag.ERROR or buffer.bytesused < needed:
            return None
        raw = self._buffers[buffer.index][: self._stride * self.height]
        if len(raw) < self._stride * self.height:
            raw = raw + bytes(self._stride * self.height - len(raw))
        rows = np.frombuffer(raw, dtype=np.uint8).reshape(self.height, self._stride)
        return rows if self._stride == row else np.ascontiguousarray(rows[:, :row])

    def _timestamp(self, buffer: lpd.raw.v4l2_buffer, received: float) -> float:
        if buffer.flags & TIMESTAMP_MASK == lpd.BufferFlag.TIMESTAMP_MONOTONIC:
            return self.clock.from_monotonic(buffer.timestamp.secs + buffer.timestamp.usecs * 1e-6)
        if self.kernel_timestamps:  # TIMESTAMP_UNKNOWN or COPY: not a capture time we can use
            self.kernel_timestamps = False
            self.warnings.append(
                f"{self.path}: the driver's buffer timestamps are not CLOCK_MONOTONIC; frames are timed "
                "when they are dequeued (less exact)"
            )
        return received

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
        for name, control in self._controls.items():
            try:
                value = int(lpd.get_control(fd, control.id))
            except OSError:
                value = control.default
            out[name] = control.info(value)
        return out

    def set_control(self, name: str, value: int) -> None:
        """Set control ``name`` (``brightness``, ``gain``, ``exposure`` ...), found by its id.

        Raises:
            CaptureError: unknown name, read-only, value out of range or not offered, or
                the driver refused it.
        """
        fd = self._require()
        control = find_control(self._controls, name)
        if control is None:
            known = ", ".join(sorted(self._controls)) or "none"
            raise CaptureError(f"{self.path}: no control '{name}'; it has {known}")
        problem = value_problem(control, int(value))
        if problem:
            raise CaptureError(f"{self.path}: {problem}")
        try:
            lpd.set_control(fd, control.id, int(value))
        except OSError as error:
            raise self._error(f"setting {control.name} to {value}", error) from error


def parse_device_list(text: str) -> list[str]:
    """``/dev/video0,/dev/video2,4`` -> paths (a bare number is ``/dev/videoN``)."""
    paths = []
    for item in filter(None, (part.strip() for part in text.split(","))):
        paths.append(f"/dev/video{item}" if re.fullmatch(r"\d+", item) else item)
    return paths
