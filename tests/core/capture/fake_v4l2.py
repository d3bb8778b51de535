"""An in-memory V4L2 camera that behaves as the kernel does, for :class:`V4L2Camera` tests.

linuxpy's functions are kept; its ``ioctl`` and ``mem_map`` are replaced by this fake,
the way linuxpy's own tests fake a device. The device node is a FIFO, so ``select`` on
the camera's file descriptor really blocks until the fake's capture thread has filled a
buffer, and really times out while the camera stalls. What it models, and where the
kernel does it:

- frames paced at the rate the sensor really runs, stamped with CLOCK_MONOTONIC
  (``time.monotonic``) and ``V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC`` (videobuf2 sets the
  flag from the queue's ``timestamp_flags``); the sequence counter counts every frame
  the sensor captured, so a frame with no queued buffer to go into is a counter gap
  (uvc_video.c increments ``stream->sequence`` per frame, buffer or not);
- ``VIDIOC_S_FMT`` adjusts an unsupported size to the nearest supported one and an
  unsupported pixel format to the default (V4L2 spec, VIDIOC_G_FMT: "drivers should not
  return an error code unless the type field is invalid"), ``bytesperline`` may pad rows;
- ``VIDIOC_S_PARM``: the ov534 way (the rate asked is echoed by ``G_PARM`` while the
  sensor runs at the nearest table rate not above it: ov534.c ``set_frame_rate``) or
  the uvcvideo way (rounded to the nearest listed interval, which ``G_PARM`` returns);
  ``VIDIOC_ENUM_FRAMEINTERVALS`` lists the rates (uvcvideo) or fails with EINVAL
  (a gspca subdriver without ``enum_frameintervals``);
- ``VIDIOC_REQBUFS`` grants at most ``max_buffers`` (vb2 ``queue_setup`` may lower the
  count), ``VIDIOC_DQBUF`` fails with EAGAIN when no buffer is done (O_NONBLOCK) and
  with EINVAL once the stream is off (vb2 ``__vb2_wait_for_done_vb``: "streaming off,
  will not wait for buffers"), and ``poll`` reports the file ready (EPOLLERR) when not
  streaming (vb2_core_poll), so a waiting ``select`` returns at once;
- ``VIDIOC_STREAMON`` may fail with ENOSPC (uvcvideo / gspca when the USB bus has no
  isochronous bandwidth left), ``REQBUFS`` with EBUSY while another file owns the queue
  (vb2_queue_is_busy); an unplugged device fails every ioctl with ENODEV;
- controls: ``VIDIOC_QUERY_EXT_CTRL`` with ``NEXT_CTRL`` walks the ids, flags
  (DISABLED, INACTIVE, READ_ONLY) as given, ``S_CTRL`` clamps integers into range and
  steps (v4l2-ctrls ``validate_new``), fails with EINVAL for a menu index the driver
  skips and with EACCES for a read-only control, ``VIDIOC_QUERYMENU`` fails with EINVAL
  for a skipped index.
"""

from __future__ import annotations

import contextlib
import errno
import os
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from linuxpy.video import device as lpd

IOC = lpd.IOC
CID = lpd.ControlID
YUYV = int(lpd.PixelFormat.YUYV)
OV534_RATES = (60, 50, 40, 30, 15)


@dataclass
class FakeControl:
    """One control: its query fields, value and flags."""

    label: str
    type: lpd.ControlType
    minimum: int
    maximum: int
    default: int
    step: int = 1
    flags: int = 0
    menu: dict[int, str] | None = None


def ov534_controls() -> dict[int, FakeControl]:
    """The PS Eye's controls (gspca ov534.c ``sd_init_controls``)."""
    return {
        int(CID.BRIGHTNESS): FakeControl("Brightness", lpd.ControlType.INTEGER, 0, 255, 0),
        int(CID.CONTRAST): FakeControl("Contrast", lpd.ControlType.INTEGER, 0, 255, 32),
        int(CID.AUTO_WHITE_BALANCE): FakeControl(
            "White Balance, Automatic", lpd.ControlType.BOOLEAN, 0, 1, 1
        ),
        int(CID.EXPOSURE): FakeControl(
            "Exposure", lpd.ControlType.INTEGER, 0, 255, 120, flags=int(lpd.ControlFlag.INACTIVE)
        ),
        int(CID.AUTOGAIN): FakeControl("Gain, Automatic", lpd.ControlType.BOOLEAN, 0, 1, 1),
        int(CID.GAIN): FakeControl(
            "Gain", lpd.ControlType.INTEGER, 0, 63, 20, flags=int(lpd.ControlFlag.INACTIVE)
        ),
        int(CID.EXPOSURE_AUTO): FakeControl(
            "Auto Exposure", lpd.ControlType.MENU, 0, 1, 0, menu={0: "Auto Mode", 1: "Manual Mode"}
        ),
    }


class FakeMap(bytearray):
    """A mapped buffer."""

    def close(self) -> None:
        """Nothing to unmap."""


@dataclass
class FakeCamera:
    """The kernel side of one camera (see the module docstring).

    Attributes:
        node: the FIFO that stands for ``/dev/videoN``.
        rates: the sensor's rates for 640x480 (ov534: 60, 50, 40, 30, 15).
        echo_rate: G_PARM echoes the rate asked (ov534) instead of the one granted (uvcvideo).
        enumerates_rates: VIDIOC_ENUM_FRAMEINTERVALS lists ``rates`` (else EINVAL).
        max_buffers: REQBUFS grants at most this many.
        row_padding: bytes after each row (bytesperline = 2 width + padding).
        timestamp_flags: the buffer's timestamp type flags.
        formats: the pixel formats it offers (the first is the default).
        stall: ``(after_frames, seconds)``: the sensor stops delivering for a while.
        unplug_after: frames after which the device is gone (ENODEV).
    """

    node: Path
    driver: str = "ov534"
    card: str = "USB Camera-B4.09.24.1"
    bus_info: str = "usb-0000:00:14.0-1"
    rates: tuple[int, ...] = OV534_RATES
    echo_rate: bool = True
    enumerates_rates: bool = False
    sizes: tuple[tuple[int, int], ...] = ((640, 480), (320, 240))
    max_buffers: int = 32
    row_padding: int = 0
    timestamp_flags: int = int(lpd.BufferFlag.TIMESTAMP_MONOTONIC)
    formats: tuple[int, ...] = (YUYV,)
    controls: dict[int, FakeControl] = field(default_factory=ov534_controls)
    busy: bool = False
    streamon_errno: int | None = None
    stall: tuple[int, float] | None = None
    unplug_after: int | None = None

    def __post_init__(self) -> None:
        self.width, self.height = self.sizes[-1]
        self.pixelformat = self.formats[0]
        self.asked_rate = (1, 30)  # the ov534 default rate
        self.values = {cid: c.default for cid, c in self.controls.items()}
        self.buffers: list[FakeMap] = []
        self.queued: deque[int] = deque()
        self.done: deque[tuple[int, int, float]] = deque()  # (index, sequence, monotonic time)
        self.streaming = False
        self.gone = False
        self.captured = 0
        self.sequence = 0
        self.lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        os.mkfifo(self.node)
        self._signal = os.open(self.node, os.O_RDWR | os.O_NONBLOCK)

    # sizes and rates ------------------------------------------------------------------
    @property
    def bytesperline(self) -> int:
        return 2 * self.width + self.row_padding

    @property
    def sizeimage(self) -> int:
        return self.bytesperline * self.height

    @property
    def sensor_fps(self) -> float:
        """The rate the sensor really runs at."""
        asked = self.asked_rate[1] / self.asked_rate[0]
        if self.echo_rate:  # ov534: the nearest table rate not above the one asked
            return float(next((r for r in sorted(self.rates, reverse=True) if r <= asked), min(self.rates)))
        return float(min(self.rates, key=lambda r: abs(r - asked)))

    # the capture thread ------------------------------------------------------------------
    def _wake(self) -> None:
        os.write(self._signal, b"x")

    def _drain(self) -> None:
        with contextlib.suppress(BlockingIOError):
            os.read(self._signal, 1)

    def _capture(self) -> None:
        period = 1.0 / self.sensor_fps
        start = time.monotonic()
        k = 0
        while not self._stop.is_set():
            due = start + k * period
            if self.stall is not None and k >= self.stall[0]:
                due += self.stall[1]
            if self._stop.wait(max(due - time.monotonic(), 0.0)):
                return
            k += 1
            with self.lock:
                if self.unplug_after is not None and self.captured >= self.unplug_after:
                    self.gone = True
                    self._wake()  # poll: EPOLLERR | EPOLLHUP
                    return
                self.captured += 1
                sequence, self.sequence = self.sequence, self.sequence + 1
                if not self.queued:
                    continue  # no buffer to fill: the frame is lost, the counter moved on
                index = self.queued.popleft()
                self.buffers[index][:] = bytes([sequence % 256]) * self.sizeimage
                self.done.append((index, sequence, time.monotonic()))
            self._wake()

    def _stream_off(self) -> None:
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(2)
        with self.lock:
            self.streaming = False
            self.queued.clear()
            self.done.clear()
        self._wake()  # poll on a queue not streaming: EPOLLERR

    def close(self) -> None:
        """Stop the capture thread and remove the node."""
        self._stream_off()
        os.close(self._signal)
        self.node.unlink(missing_ok=True)

    # ioctls ----------------------------------------------------------------------------
    def ioctl(self, request: int, arg: Any) -> Any:
        if self.gone:
            raise OSError(errno.ENODEV, "No such device")
        handler = _HANDLERS.get(request)
        if handler is None:
            raise OSError(errno.ENOTTY, "Inappropriate ioctl for device")
        return handler(self, arg)

    def _querycap(self, arg: Any) -> Any:
        arg.driver, arg.card, arg.bus_info = self.driver.encode(), self.card.encode(), self.bus_info.encode()
        arg.device_caps = lpd.Capability.VIDEO_CAPTURE | lpd.Capability.STREAMING
        arg.capabilities = arg.device_caps | lpd.Capability.DEVICE_CAPS
        return arg

    def _enum_fmt(self, arg: Any) -> Any:
        if arg.index >= len(self.formats):
            raise OSError(errno.EINVAL, "Invalid argument")
        arg.pixelformat, arg.description = self.formats[arg.index], b"format"
        return arg

    def _s_fmt(self, arg: Any) -> Any:
        if self.streaming:
            raise OSError(errno.EBUSY, "Device or resource busy")  # vb2: no format change while busy
        pix = arg.fmt.pix
        self.width, self.height = min(
            self.sizes, key=lambda s: abs(s[0] - pix.width) + abs(s[1] - pix.height)
        )
        self.pixelformat = pix.pixelformat if pix.pixelformat in self.formats else self.formats[0]
        return self._g_fmt(arg)

    def _g_fmt(self, arg: Any) -> Any:
        pix = arg.fmt.pix
        pix.width, pix.height, pix.pixelformat = self.width, self.height, self.pixelformat
        pix.bytesperline, pix.sizeimage = self.bytesperline, self.sizeimage
        return arg

    def _s_parm(self, arg: Any) -> Any:
        tpf = arg.parm.capture.timeperframe
        self.asked_rate = (tpf.numerator, tpf.denominator)
        return self._g_parm(arg)

    def _g_parm(self, arg: Any) -> Any:
        tpf = arg.parm.capture.timeperframe
        if self.echo_rate:
            tpf.numerator, tpf.denominator = self.asked_rate
        else:
            tpf.numerator, tpf.denominator = 1, int(self.sensor_fps)
        return arg

    def _enum_frameintervals(self, arg: Any) -> Any:
        if not self.enumerates_rates or arg.index >= len(self.rates):
            raise OSError(errno.EINVAL, "Invalid argument")
        arg.type = int(lpd.FrameIntervalType.DISCRETE)
        arg.discrete.numerator, arg.discrete.denominator = 1, self.rates[arg.index]
        return arg

    def _query_ext_ctrl(self, arg: Any) -> Any:
        after = arg.id & ~int(lpd.ControlFlag.NEXT_CTRL | lpd.ControlFlag.NEXT_COMPOUND)
        following = sorted(c for c in self.controls if c > after)
        if not following:
            raise OSError(errno.EINVAL, "Invalid argument")
        cid = following[0]
        control = self.controls[cid]
        arg.id, arg.type, arg.name, arg.flags = cid, int(control.type), control.label.encode(), control.flags
        arg.minimum, arg.maximum, arg.step, arg.default_value = (
            control.minimum,
            control.maximum,
            control.step,
            control.default,
        )
        return arg

    def _querymenu(self, arg: Any) -> Any:
        control = self.controls.get(arg.id)
        if control is None or control.menu is None or arg.index not in control.menu:
            raise OSError(errno.EINVAL, "Invalid argument")
        arg.m1.name = control.menu[arg.index].encode()
        return arg

    def _g_ctrl(self, arg: Any) -> Any:
        if arg.id not in self.controls:
            raise OSError(errno.EINVAL, "Invalid argument")
        arg.value = self.values[arg.id]
        return arg

    def _s_ctrl(self, arg: Any) -> Any:
        control = self.controls.get(arg.id)
        if control is None or control.flags & lpd.ControlFlag.DISABLED:
            raise OSError(errno.EINVAL, "Invalid argument")
        if control.flags & lpd.ControlFlag.READ_ONLY:
            raise OSError(errno.EACCES, "Permission denied")
        value = arg.value
        if control.menu is not None:
            if value not in control.menu:
                raise OSError(errno.EINVAL, "Invalid argument")
        else:
            value = min(max(value, control.minimum), control.maximum)
            value = control.minimum + round((value - control.minimum) / control.step) * control.step
        self.values[arg.id] = value
        if arg.id == int(CID.AUTOGAIN):  # gain is inactive while automatic gain is on
            self._set_inactive(int(CID.GAIN), bool(value))
        if arg.id == int(CID.EXPOSURE_AUTO):
            self._set_inactive(int(CID.EXPOSURE), value != 1)
        return arg

    def _set_inactive(self, cid: int, inactive: bool) -> None:
        if cid in self.controls:
            flag = int(lpd.ControlFlag.INACTIVE)
            control = self.controls[cid]
            control.flags = control.flags | flag if inactive else control.flags & ~flag

    def _reqbufs(self, arg: Any) -> Any:
        if self.busy:
            raise OSError(errno.EBUSY, "Device or resource busy")
        if self.streaming:
            raise OSError(errno.EBUSY, "Device or resource busy")
        arg.count = min(arg.count, self.max_buffers)
        self.buffers = [FakeMap(self.sizeimage) for _ in range(arg.count)]
        return arg

    def _querybuf(self, arg: Any) -> Any:
        if arg.index >= len(self.buffers):
            raise OSError(errno.EINVAL, "Invalid argument")
        arg.length, arg.m.offset = self.sizeimage, arg.index * self.sizeimage
        return arg

    def _qbuf(self, arg: Any) -> Any:
        if arg.index >= len(self.buffers):
            raise OSError(errno.EINVAL, "Invalid argument")
        with self.lock:
            self.queued.append(arg.index)
        return arg

    def _streamon(self, arg: Any) -> Any:
        if self.streamon_errno is not None:
            raise OSError(self.streamon_errno, os.strerror(self.streamon_errno))
        self.streaming = True
        self._stop.clear()
        self._thread = threading.Thread(target=self._capture, daemon=True)
        self._thread.start()
        return arg

    def _streamoff(self, arg: Any) -> Any:
        self._stream_off()
        return arg

    def _dqbuf(self, arg: Any) -> Any:
        with self.lock:
            if not self.streaming:
                self._drain()
                raise OSError(errno.EINVAL, "Invalid argument")
            if not self.done:
                raise BlockingIOError(errno.EAGAIN, "Resource temporarily unavailable")
            index, sequence, stamp = self.done.popleft()
            self._drain()
        arg.index, arg.bytesused, arg.sequence = index, self.sizeimage, sequence
        arg.timestamp.secs, arg.timestamp.usecs = int(stamp), round((stamp % 1) * 1e6)
        arg.flags = self.timestamp_flags
        return arg


_HANDLERS = {
    IOC.QUERYCAP: FakeCamera._querycap,
    IOC.ENUM_FMT: FakeCamera._enum_fmt,
    IOC.S_FMT: FakeCamera._s_fmt,
    IOC.G_FMT: FakeCamera._g_fmt,
    IOC.S_PARM: FakeCamera._s_parm,
    IOC.G_PARM: FakeCamera._g_parm,
    IOC.ENUM_FRAMEINTERVALS: FakeCamera._enum_frameintervals,
    IOC.QUERY_EXT_CTRL: FakeCamera._query_ext_ctrl,
    IOC.QUERYMENU: FakeCamera._querymenu,
    IOC.G_CTRL: FakeCamera._g_ctrl,
    IOC.S_CTRL: FakeCamera._s_ctrl,
    IOC.REQBUFS: FakeCamera._reqbufs,
    IOC.QUERYBUF: FakeCamera._querybuf,
    IOC.QBUF: FakeCamera._qbuf,
    IOC.STREAMON: FakeCamera._streamon,
    IOC.STREAMOFF: FakeCamera._streamoff,
    IOC.DQBUF: FakeCamera._dqbuf,
}


class FakeKernel:
    """Routes linuxpy's ``ioctl`` and ``mem_map`` to the fake camera a descriptor belongs to."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.cameras: list[FakeCamera] = []
        self.denied: set[str] = set()

    def add(self, name: str = "video0", **options: Any) -> FakeCamera:
        """A new camera at ``folder/name``."""
        camera = FakeCamera(self.folder / name, **options)
        self.cameras.append(camera)
        return camera

    def _camera(self, fd: int) -> FakeCamera:
        inode = os.fstat(fd).st_ino
        for camera in self.cameras:
            if camera.node.exists() and camera.node.stat().st_ino == inode:
                return camera
        raise OSError(errno.ENOTTY, "Inappropriate ioctl for device")

    def ioctl(self, fd: int, request: int, *args: Any) -> Any:
        return self._camera(fd).ioctl(request, args[0] if args else None)

    def mem_map(self, fd: int, length: int, offset: int) -> FakeMap:
        camera = self._camera(fd)
        return camera.buffers[offset // camera.sizeimage]

    def close(self) -> None:
        for camera in self.cameras:
            camera.close()
