"""The V4L2 camera against an in-memory fake of the kernel interface.

linuxpy's functions (``linuxpy.video.device``) are kept; its ``ioctl`` and ``mem_map``
are replaced by a fake ov534 camera, the way linuxpy's own tests fake the device. The
device node is a real temporary file (``select`` says it is always ready).
"""

from __future__ import annotations

import errno
import os
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from linuxpy.video import device as lpd

from handle_app.core.capture.v4l2 import V4L2Camera, control_name, list_cameras, parse_device_list
from handle_app.core.errors import CaptureError

IOC = lpd.IOC
CID = lpd.ControlID


class FakeMap(bytearray):
    """A mapped buffer."""

    def close(self) -> None:
        """Nothing to unmap."""


class FakeOv534:
    """The kernel side of one PS Eye: format, rate, controls, mmap buffers, a 60 Hz stream."""

    def __init__(self) -> None:
        self.width, self.height, self.pixelformat = 320, 240, int(lpd.PixelFormat.YUYV)
        self.timeperframe = (1, 30)  # the ov534 default rate
        self.controls = {
            int(CID.BRIGHTNESS): ("Brightness", lpd.ControlType.INTEGER, 0, 255, 0),
            int(CID.CONTRAST): ("Contrast", lpd.ControlType.INTEGER, 0, 255, 32),
            int(CID.AUTO_WHITE_BALANCE): ("White Balance, Automatic", lpd.ControlType.BOOLEAN, 0, 1, 1),
            int(CID.EXPOSURE): ("Exposure", lpd.ControlType.INTEGER, 0, 255, 120),
            int(CID.AUTOGAIN): ("Gain, Automatic", lpd.ControlType.BOOLEAN, 0, 1, 1),
            int(CID.GAIN): ("Gain", lpd.ControlType.INTEGER, 0, 63, 20),
            int(CID.EXPOSURE_AUTO): ("Auto Exposure", lpd.ControlType.MENU, 0, 1, 0),
        }
        self.values = {cid: spec[4] for cid, spec in self.controls.items()}
        self.buffers: list[FakeMap] = []
        self.queued: deque[int] = deque()
        self.streaming = False
        self.k = 0
        self.sequence = 0
        self.lost_with_gap: set[int] = set()
        self.busy = False
        self.unplug_at: int | None = None
        self.monotonic_start = 5000.0

    @property
    def size(self) -> int:
        return self.width * self.height * 2

    def ioctl(self, fd: int, request: int, *args: Any) -> Any:
        arg = args[0] if args else None
        if self.unplug_at is not None and self.k >= self.unplug_at and request == IOC.DQBUF:
            raise OSError(errno.ENODEV, "No such device")
        if request == IOC.QUERYCAP:
            arg.driver, arg.card, arg.bus_info = b"ov534", b"USB Camera-B4.09.24.1", b"usb-0000:00:14.0-1"
            arg.device_caps = lpd.Capability.VIDEO_CAPTURE | lpd.Capability.STREAMING
            arg.capabilities = arg.device_caps | lpd.Capability.DEVICE_CAPS
        elif request == IOC.ENUM_FMT:
            if arg.index > 0:
                raise OSError(errno.EINVAL, "Invalid argument")
            arg.pixelformat, arg.description = int(lpd.PixelFormat.YUYV), b"YUYV 4:2:2"
        elif request == IOC.S_FMT:
            if self.busy:
                raise OSError(errno.EBUSY, "Device or resource busy")
            pix = arg.fmt.pix
            self.width, self.height = pix.width, pix.height  # the ov534 offers 640x480 and 320x240
            self.pixelformat = int(lpd.PixelFormat.YUYV)
        elif request == IOC.G_FMT:
            pix = arg.fmt.pix
            pix.width, pix.height, pix.pixelformat = self.width, self.height, self.pixelformat
            pix.sizeimage, pix.bytesperline = self.size, 2 * self.width
        elif request == IOC.S_PARM:
            tpf = arg.parm.capture.timeperframe
            self.timeperframe = (tpf.numerator, tpf.denominator)  # echoed back, as the driver does
        elif request == IOC.G_PARM:
            tpf = arg.parm.capture.timeperframe
            tpf.numerator, tpf.denominator = self.timeperframe
        elif request == IOC.QUERY_EXT_CTRL:
            after = arg.id & ~int(lpd.ControlFlag.NEXT_CTRL | lpd.ControlFlag.NEXT_COMPOUND)
            following = sorted(c for c in self.controls if c > after)
            if not following:
                raise OSError(errno.EINVAL, "Invalid argument")
            cid = following[0]
            name, kind, low, high, default = self.controls[cid]
            arg.id, arg.type, arg.name = cid, int(kind), name.encode()
            arg.minimum, arg.maximum, arg.step, arg.default_value = low, high, 1, default
        elif request == IOC.G_CTRL:
            arg.value = self.values[arg.id]
        elif request == IOC.S_CTRL:
            if arg.id not in self.controls:
                raise OSError(errno.EINVAL, "Invalid argument")
            self.values[arg.id] = arg.value
        elif request == IOC.REQBUFS:
            self.buffers = [FakeMap(self.size) for _ in range(arg.count)]
        elif request == IOC.QUERYBUF:
            arg.length, arg.m.offset = self.size, arg.index * self.size
        elif request == IOC.QBUF:
            self.queued.append(arg.index)
        elif request == IOC.STREAMON:
            self.streaming = True
        elif request == IOC.STREAMOFF:
            self.streaming = False
        elif request == IOC.DQBUF:
            return self._dequeue(arg)
        return arg

    def _dequeue(self, arg: lpd.raw.v4l2_buffer) -> object:
        if not self.streaming or not self.queued:
            raise BlockingIOError(errno.EAGAIN, "Resource temporarily unavailable")
        while self.k in self.lost_with_gap:  # frames the driver counted but lost
            self.k += 1
            self.sequence += 1
        index = self.queued.popleft()
        self.buffers[index][:] = bytes([self.k % 256]) * self.size
        t = self.monotonic_start + self.k / 60
        arg.index, arg.bytesused, arg.sequence = index, self.size, self.sequence
        arg.timestamp.secs, arg.timestamp.usecs = int(t), round((t % 1) * 1e6)
        arg.flags = int(lpd.BufferFlag.TIMESTAMP_MONOTONIC)
        self.k += 1
        self.sequence += 1
        return arg

    def mem_map(self, fd: int, length: int, offset: int) -> FakeMap:
        return self.buffers[offset // self.size]


@pytest.fixture
def fake(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> tuple[FakeOv534, str]:
    camera = FakeOv534()
    monkeypatch.setattr(lpd, "ioctl", camera.ioctl)
    monkeypatch.setattr(lpd, "mem_map", camera.mem_map)
    node = tmp_path / "video0"
    node.write_bytes(b"")
    return camera, str(node)


def test_format_rate_and_automatic_controls_off(fake: tuple[FakeOv534, str]) -> None:
    kernel, path = fake
    camera = V4L2Camera(path, controls={"gain": 30, "exposure": 200})
    camera.open()
    try:
        assert (kernel.width, kernel.height) == (640, 480)
        assert kernel.timeperframe == (1, 60)  # set explicitly: the default is 30
        assert camera.info.fps == 60.0
        assert kernel.values[int(CID.AUTOGAIN)] == 0
        assert kernel.values[int(CID.AUTO_WHITE_BALANCE)] == 0
        assert kernel.values[int(CID.EXPOSURE_AUTO)] == int(lpd.raw.ExposureAutoType.MANUAL)
        controls = camera.controls()
        assert controls["gain"].value == 30 and controls["exposure"].value == 200
        assert controls["gain_automatic"].value == 0
        assert len(kernel.buffers) == 6
        camera.set_control("brightness", 40)
        assert kernel.values[int(CID.BRIGHTNESS)] == 40
        with pytest.raises(CaptureError, match="no control 'zoom'"):
            camera.set_control("zoom", 1)
        with pytest.raises(CaptureError, match="gain must be 0-63"):
            camera.set_control("gain", 99)
    finally:
        camera.close()


def test_frames_carry_yuyv_absolute_timestamps_and_sequence_gaps(fake: tuple[FakeOv534, str]) -> None:
    kernel, path = fake
    kernel.lost_with_gap = {3, 4}
    camera = V4L2Camera(path)
    camera.open()
    camera.start()
    frames = [camera.read(0.1) for _ in range(6)]
    camera.close()
    assert all(f is not None for f in frames)
    got = [f for f in frames if f is not None]
    assert got[0].data.shape == (480, 1280) and got[0].data.dtype == np.uint8
    assert [f.sequence for f in got] == [0, 1, 2, 5, 6, 7]
    assert [int(f.data[0, 0]) for f in got] == [0, 1, 2, 5, 6, 7]
    intervals = np.diff([f.timestamp for f in got])
    assert intervals[2] == pytest.approx(3 / 60, abs=1e-5)
    import time

    offset = time.time() - time.monotonic()
    assert got[0].timestamp == pytest.approx(kernel.monotonic_start + offset, abs=0.01)


def test_a_busy_device_is_named(fake: tuple[FakeOv534, str]) -> None:
    kernel, path = fake
    kernel.busy = True
    with pytest.raises(CaptureError, match=f"{path}: setting the format failed: it is busy"):
        V4L2Camera(path).open()


def test_a_missing_device_is_named(tmp_path: Path) -> None:
    with pytest.raises(CaptureError, match="video7: opening the camera failed: no such camera"):
        V4L2Camera(str(tmp_path / "video7")).open()


def test_a_device_that_disappears_mid_stream(fake: tuple[FakeOv534, str]) -> None:
    kernel, path = fake
    kernel.unplug_at = 3
    camera = V4L2Camera(path)
    camera.open()
    camera.start()
    assert [camera.read(0.1) is not None for _ in range(3)] == [True] * 3
    with pytest.raises(CaptureError, match=f"{path}: the camera was unplugged"):
        camera.read(0.1)
    camera.close()


def test_listing_and_device_lists(fake: tuple[FakeOv534, str]) -> None:
    _, path = fake
    (listing,) = list_cameras([path])
    assert listing.driver == "ov534" and listing.yuyv and listing.problem is None
    assert "USB Camera" in str(listing)
    assert parse_device_list("/dev/video0, 2,/dev/video4") == ["/dev/video0", "/dev/video2", "/dev/video4"]
    assert control_name("White Balance, Automatic") == "white_balance_automatic"
    assert os.path.exists(path)


@pytest.mark.hardware
@pytest.mark.skipif(not list(Path("/dev").glob("video*")), reason="no /dev/video* camera")
def test_a_real_camera_delivers_frames() -> None:
    (first, *_) = [c for c in list_cameras() if c.yuyv]
    camera = V4L2Camera(first.path)
    camera.open()
    camera.start()
    try:
        frames = [camera.read(1.0) for _ in range(30)]
    finally:
        camera.close()
    assert all(f is not None and f.data.shape == (480, 1280) for f in frames)
