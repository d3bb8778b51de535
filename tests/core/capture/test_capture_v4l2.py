"""The V4L2 camera against a fake of the kernel interface that behaves as the kernel does.

See ``fake_v4l2.py`` for what the fake models (pacing, select, driver rounding, EINVAL
after stream-off, EBUSY, ENOSPC, control flags and menus) and where the kernel does it.
"""

from __future__ import annotations

import errno
import os
import re
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from linuxpy.video import device as lpd

from core.capture.fake_v4l2 import FakeControl, FakeKernel
from handle_app.core.capture.clock import CLOCK
from handle_app.core.capture.faults import FaultKind
from handle_app.core.capture.recorder import Recorder, RecorderOptions
from handle_app.core.capture.v4l2 import V4L2Camera, control_name, list_cameras, parse_device_list
from handle_app.core.capture.v4l2 import os as v4l2_os
from handle_app.core.capture.watchdog import WatchdogLimits
from handle_app.core.errors import CaptureError
from handle_app.core.session import CalibrationSet, Session
from helpers.sessions import thesis_calibration

CID = lpd.ControlID


@pytest.fixture
def kernel(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Iterator[FakeKernel]:
    fake = FakeKernel(tmp_path)
    monkeypatch.setattr(lpd, "ioctl", fake.ioctl)
    monkeypatch.setattr(lpd, "mem_map", fake.mem_map)
    real_open = os.open

    def guarded_open(path: str, flags: int, *args: int, **kwargs: int) -> int:
        if str(path) in fake.denied:
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(v4l2_os, "open", guarded_open)
    yield fake
    fake.close()


def _opened(camera: V4L2Camera) -> V4L2Camera:
    camera.open()
    return camera


def test_format_rate_and_automatic_controls_off(kernel: FakeKernel) -> None:
    fake = kernel.add()
    camera = _opened(V4L2Camera(str(fake.node), controls={"gain": 30, "exposure": 200}))
    try:
        assert (fake.width, fake.height) == (640, 480)
        assert fake.asked_rate == (1, 60)  # set explicitly: the default is 30
        assert camera.info.fps == 60.0 and camera.info.driver == "ov534"
        assert fake.values[int(CID.AUTOGAIN)] == 0
        assert fake.values[int(CID.AUTO_WHITE_BALANCE)] == 0
        assert fake.values[int(CID.EXPOSURE_AUTO)] == int(lpd.raw.ExposureAutoType.MANUAL)
        controls = camera.controls()
        assert controls["gain"].value == 30 and controls["exposure"].value == 200
        assert controls["gain"].id == int(CID.GAIN) and not controls["gain"].inactive
        assert controls["gain_automatic"].value == 0
        assert len(fake.buffers) == 6
        camera.set_control("brightness", 40)
        assert fake.values[int(CID.BRIGHTNESS)] == 40
        camera.set_control("autogain", 0)  # the id's constant name works too
        with pytest.raises(CaptureError, match="no control 'zoom'"):
            camera.set_control("zoom", 1)
        with pytest.raises(CaptureError, match="gain must be 0-63"):
            camera.set_control("gain", 99)
        with pytest.raises(CaptureError, match="auto_exposure must be 0-1, not 3"):
            camera.set_control("auto_exposure", 3)
    finally:
        camera.close()


def test_frames_are_paced_stamped_on_the_recording_clock_and_rows_read_with_the_stride(
    kernel: FakeKernel,
) -> None:
    fake = kernel.add(row_padding=64)
    camera = _opened(V4L2Camera(str(fake.node)))
    camera.start()
    began = time.monotonic()
    frames = [camera.read(0.5) for _ in range(12)]
    elapsed = time.monotonic() - began
    camera.close()
    got = [f for f in frames if f is not None]
    assert len(got) == 12 and elapsed >= 10 / 60  # select waited for each frame
    assert got[0].data.shape == (480, 1280) and got[0].data.flags.c_contiguous
    assert all(int(f.data[0, 0]) == f.sequence % 256 for f in got)
    assert np.median(np.diff([f.timestamp for f in got])) == pytest.approx(1 / 60, abs=0.004)
    assert abs(got[-1].timestamp - CLOCK.now()) < 0.5  # kernel CLOCK_MONOTONIC on the recording clock


def test_frames_without_a_buffer_are_a_sequence_gap(kernel: FakeKernel) -> None:
    fake = kernel.add(max_buffers=2)
    camera = _opened(V4L2Camera(str(fake.node)))
    assert camera.buffer_count == 2  # the driver granted fewer than the 6 asked; all are mapped
    camera.start()
    first = camera.read(0.5)
    time.sleep(0.12)  # ~7 frames captured, only two buffers to put them in
    later = [camera.read(0.5) for _ in range(3)]
    camera.close()
    assert first is not None and all(f is not None for f in later)
    sequences = [first.sequence, *(f.sequence for f in later if f is not None)]
    assert max(np.diff(sequences)) >= 3


def test_a_stall_times_the_select_out_and_the_stream_recovers(kernel: FakeKernel) -> None:
    fake = kernel.add(stall=(3, 0.4))
    camera = _opened(V4L2Camera(str(fake.node)))
    camera.start()
    assert all(camera.read(0.5) is not None for _ in range(3))
    began = time.monotonic()
    assert camera.read(0.2) is None  # select timed out: no frame, no error
    assert time.monotonic() - began >= 0.19
    assert camera.read(0.5) is not None
    camera.close()


def test_stopping_while_a_read_waits_is_no_fault(kernel: FakeKernel) -> None:
    fake = kernel.add(stall=(1, 5.0))
    camera = _opened(V4L2Camera(str(fake.node)))
    camera.start()
    assert camera.read(0.5) is not None
    results: list[object] = []
    reader = threading.Thread(target=lambda: results.append(camera.read(2.0)))
    reader.start()
    time.sleep(0.1)
    camera.stop()  # poll says ready (EPOLLERR), DQBUF fails with EINVAL
    reader.join(3)
    camera.close()
    assert results == [None]


def test_a_driver_that_grants_another_rate_is_refused_before_recording(kernel: FakeKernel) -> None:
    for name in ("video0", "video1"):
        kernel.add(name)
    uvc = kernel.add("video2", driver="uvcvideo", rates=(30, 15), echo_rate=False)
    sources = {c: V4L2Camera(str(kernel.folder / f"video{c - 1}")) for c in (1, 2, 3)}
    with pytest.raises(CaptureError, match=r"camera 3 \(.*video2\) runs at 30 fps, not the 60 fps asked"):
        Recorder(sources).open()
    assert not uvc.streaming and not kernel.cameras[0].streaming


def test_rates_the_driver_lists_are_checked_on_open(kernel: FakeKernel) -> None:
    fake = kernel.add(driver="uvcvideo", rates=(30, 20, 15), echo_rate=False, enumerates_rates=True)
    with pytest.raises(CaptureError, match="offers YUYV 640x480 at 30, 20, 15 fps, not 60"):
        V4L2Camera(str(fake.node)).open()


def test_an_ov534_that_echoes_a_rate_it_cannot_run_is_caught_by_the_measured_rate(kernel: FakeKernel) -> None:
    for c in (1, 2, 3):
        kernel.add(f"video{c - 1}")
    sources = {c: V4L2Camera(str(kernel.folder / f"video{c - 1}"), fps=55) for c in (1, 2, 3)}
    options = RecorderOptions(fps=55, watchdog=WatchdogLimits(rate_settle=0.6))
    with Recorder(sources, options=options) as recorder:
        deadline = time.monotonic() + 4
        while len(recorder.faults) < 3 and time.monotonic() < deadline:
            time.sleep(0.1)
        faults = recorder.faults.faults()
    assert sorted(f.camera for f in faults) == [1, 2, 3]
    assert all(f.kind.value == "rate" for f in faults)
    matches = [re.search(r"runs at ([\d.]+) fps", f.message) for f in faults]
    measured = [float(m.group(1)) if m else 0.0 for m in matches]
    assert all(46 < m < 51 for m in measured), measured  # the sensor's table rate 50, not the 55 echoed


def test_controls_by_id_flags_and_menus(kernel: FakeKernel) -> None:
    controls = {
        int(CID.BRIGHTNESS): FakeControl("Brightness", lpd.ControlType.INTEGER, 0, 255, 0),
        int(CID.SATURATION): FakeControl(
            "Saturation", lpd.ControlType.INTEGER, 0, 100, 50, flags=int(lpd.ControlFlag.DISABLED)
        ),
        int(CID.HUE): FakeControl(
            "Hue", lpd.ControlType.INTEGER, -180, 180, 0, flags=int(lpd.ControlFlag.READ_ONLY)
        ),
        # uvcvideo before 5.x: "Exposure (Absolute)"; today "Exposure Time, Absolute"
        int(CID.EXPOSURE_ABSOLUTE): FakeControl("Exposure (Absolute)", lpd.ControlType.INTEGER, 3, 2047, 250),
        # many UVC cameras offer aperture priority only (and shutter priority, index 2, skipped here)
        int(CID.EXPOSURE_AUTO): FakeControl(
            "Exposure, Auto",
            lpd.ControlType.MENU,
            0,
            3,
            3,
            menu={3: "Aperture Priority Mode"},
        ),
    }
    fake = kernel.add(
        driver="uvcvideo", controls=controls, rates=(60, 30), echo_rate=False, enumerates_rates=True
    )
    camera = _opened(V4L2Camera(str(fake.node), controls={"exposure_time_absolute": 500}))
    try:
        found = camera.controls()
        assert "saturation" not in found  # disabled
        assert found["exposure_time_absolute"].value == 500  # by id, whatever the driver calls it
        assert found["auto_exposure"].value == 3  # no manual mode: left as it was, not an abort
        assert any("no manual mode" in w for w in camera.warnings)
        with pytest.raises(CaptureError, match=r"auto_exposure offers 3 \(Aperture Priority Mode\), not 1"):
            camera.set_control("auto_exposure", 1)
        with pytest.raises(CaptureError, match="hue is read-only"):
            camera.set_control("hue", 10)
        camera.set_control("exposure_absolute", 300)  # the old name finds the same id
        assert fake.values[int(CID.EXPOSURE_ABSOLUTE)] == 300
    finally:
        camera.close()


def test_a_busy_device_is_named(kernel: FakeKernel) -> None:
    fake = kernel.add(busy=True)
    with pytest.raises(CaptureError, match=f"{fake.node}: mapping the buffers failed: it is busy"):
        V4L2Camera(str(fake.node)).open()


def test_no_bandwidth_at_stream_start_says_usb(kernel: FakeKernel) -> None:
    fake = kernel.add(streamon_errno=errno.ENOSPC)
    camera = _opened(V4L2Camera(str(fake.node)))
    with pytest.raises(CaptureError, match="starting the stream failed: the USB bus has no bandwidth left"):
        camera.start()
    camera.close()


def test_an_unknown_pixel_format_is_named_not_a_traceback(kernel: FakeKernel) -> None:
    xyz1 = int.from_bytes(b"XYZ1", "little")  # a fourcc linuxpy does not know
    fake = kernel.add(formats=(xyz1,))
    with pytest.raises(CaptureError, match="asked for YUYV 640x480, the driver gives XYZ1 640x480"):
        V4L2Camera(str(fake.node)).open()


def test_timestamps_that_are_not_monotonic_are_replaced_by_the_dequeue_time(kernel: FakeKernel) -> None:
    fake = kernel.add(timestamp_flags=0)  # V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN
    camera = _opened(V4L2Camera(str(fake.node)))
    camera.start()
    frame = camera.read(0.5)
    camera.close()
    assert frame is not None and abs(frame.timestamp - CLOCK.now()) < 0.5
    assert not camera.kernel_timestamps and "not CLOCK_MONOTONIC" in camera.warnings[-1]


def test_a_missing_device_is_named(tmp_path: Path) -> None:
    with pytest.raises(CaptureError, match="video7: opening the camera failed: no such camera"):
        V4L2Camera(str(tmp_path / "video7")).open()


def test_a_device_that_disappears_mid_stream(kernel: FakeKernel) -> None:
    fake = kernel.add(unplug_after=3)
    camera = _opened(V4L2Camera(str(fake.node)))
    camera.start()
    assert [camera.read(0.5) is not None for _ in range(3)] == [True] * 3
    with pytest.raises(CaptureError, match=f"{fake.node}: the camera was unplugged"):
        camera.read(0.5)
    camera.close()


def test_listing_names_refused_and_busy_devices(kernel: FakeKernel) -> None:
    good = kernel.add("video0", enumerates_rates=True)
    busy = kernel.add("video1", busy=True)
    denied = kernel.add("video2")
    kernel.denied.add(str(denied.node))
    listings = {
        Path(item.path).name: item
        for item in list_cameras([str(good.node), str(busy.node), str(denied.node)])
    }
    assert (
        listings["video0"].usable
        and "60" in str(listings["video0"])
        and listings["video0"].formats == ("YUYV",)
    )
    assert not listings["video1"].usable and listings["video1"].busy and "busy:" in str(listings["video1"])
    assert not listings["video2"].usable and "permission denied" in (listings["video2"].problem or "")
    assert parse_device_list("/dev/video0, 2,/dev/video4") == ["/dev/video0", "/dev/video2", "/dev/video4"]
    assert control_name("White Balance, Automatic") == "white_balance_automatic"


def test_a_recording_from_fake_kernel_cameras_stores_identity_and_controls(
    kernel: FakeKernel, tmp_path: Path
) -> None:
    calibration: CalibrationSet = thesis_calibration()
    for c in (1, 2, 3):
        kernel.add(f"video{c - 1}", bus_info=f"usb-0000:00:14.0-{c}")
    sources = {c: V4L2Camera(str(kernel.folder / f"video{c - 1}"), controls={"gain": 11}) for c in (1, 2, 3)}
    with Recorder(sources) as recorder:
        recorder.start_session(tmp_path / "s", calibration)
        time.sleep(0.5)
        report = recorder.stop_session()
    # closing waited for the capture threads: no EINVAL fault (a loaded machine may drop frames)
    assert report.fault is None and all(f.kind is FaultKind.DROP for f in report.faults), report.faults
    session = Session.open(tmp_path / "s")
    text = (tmp_path / "s" / "root.xml").read_text()
    assert 'bus="usb-0000:00:14.0-2"' in text and 'driver="ov534"' in text
    assert f'<control id="0x{int(CID.GAIN):08x}" name="gain" value="11"/>' in text
    assert all(len(f.frames) >= 20 for f in session.frames.values())


@pytest.mark.hardware
@pytest.mark.skipif(not list(Path("/dev").glob("video*")), reason="no /dev/video* camera")
def test_a_real_camera_delivers_frames() -> None:
    (first, *_) = [c for c in list_cameras() if c.usable]
    camera = V4L2Camera(first.path)
    camera.open()
    camera.start()
    try:
        frames = [camera.read(1.0) for _ in range(30)]
    finally:
        camera.close()
    assert all(f is not None and f.data.shape == (480, 1280) for f in frames)
