"""Camera identity: by-path links, USB buses from sysfs, bandwidth warnings, the saved mapping."""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import pytest

from handle_app.core.capture.calibration import DEFAULT_CALIBRATION
from handle_app.core.capture.camera_mapping import CameraMapping, read_camera_mapping, save_camera_mapping
from handle_app.core.capture.identity import (
    UsbLocation,
    bus_warnings,
    by_path_names,
    resolve_device,
    stream_mbps,
    usb_location,
)
from handle_app.core.errors import CaptureError
from handle_app.core.session import CalibrationSet, Session


def _sysfs_camera(sysfs: Path, video: str, bus: int, port: str, speed: str = "480") -> None:
    """A sysfs tree as the kernel makes it: class link -> USB interface -> USB device."""
    device = sysfs / "devices" / "pci0000:00" / f"usb{bus}" / port
    interface = device / f"{port}:1.0"
    (interface / "video4linux" / video).mkdir(parents=True)
    for name, value in (("busnum", str(bus)), ("devnum", "5"), ("speed", speed)):
        (device / name).write_text(value + "\n")
    (sysfs / "class" / video).mkdir(parents=True)
    os.symlink(interface, sysfs / "class" / video / "device")


def test_by_path_links_name_the_usb_port(tmp_path: Path) -> None:
    (tmp_path / "video0").touch()
    (tmp_path / "video1").touch()
    links = tmp_path / "by-path"
    links.mkdir()
    os.symlink(tmp_path / "video0", links / "pci-0000:00:14.0-usb-0:1:1.0-video-index0")
    os.symlink(tmp_path / "video1", links / "pci-0000:00:14.0-usb-0:1:1.0-video-index1")  # its metadata node
    names = by_path_names(links)
    assert names[str(tmp_path / "video0")].endswith("usb-0:1:1.0-video-index0")
    assert resolve_device(names[str(tmp_path / "video0")]) == str(tmp_path / "video0")
    assert by_path_names(tmp_path / "none") == {}


def test_usb_location_and_a_bus_that_cannot_carry_two_ps_eyes(tmp_path: Path) -> None:
    sysfs = tmp_path / "sys"
    _sysfs_camera(sysfs, "video0", 1, "1-1")
    _sysfs_camera(sysfs, "video2", 1, "1-2")
    _sysfs_camera(sysfs, "video4", 3, "3-1")
    found = {c: usb_location(f"/dev/video{2 * (c - 1)}", sysfs / "class") for c in (1, 2, 3)}
    assert found[1] == UsbLocation(1, 5, "1-1", 480.0) and found[3] is not None and found[3].bus == 3
    assert usb_location("/dev/video9", sysfs / "class") is None
    assert stream_mbps(640, 480, 60) == pytest.approx(294.9, abs=0.1)
    (warning,) = bus_warnings(found, width=640, height=480, fps=60)
    assert warning.startswith("camera 1 and camera 2 share USB bus 1") and "384" in warning
    assert bus_warnings(found, width=320, height=240, fps=60) == []  # 74 Mbit/s each fit


def test_the_mapping_travels_with_the_calibration_into_every_session(tmp_path: Path) -> None:
    folder = tmp_path / "rig"
    shutil.copytree(DEFAULT_CALIBRATION, folder)
    mapping = CameraMapping({1: "/dev/v4l/by-path/a", 2: "/dev/v4l/by-path/b", 3: "/dev/v4l/by-path/c"})
    save_camera_mapping(folder, mapping.swapped(1, 3))
    assert read_camera_mapping(folder) == CameraMapping(
        {1: "/dev/v4l/by-path/c", 2: "/dev/v4l/by-path/b", 3: "/dev/v4l/by-path/a"}
    )
    save_camera_mapping(folder, mapping)  # replaced, not added twice
    assert read_camera_mapping(folder) == mapping
    calibration = CalibrationSet.load(folder)
    Session.create(tmp_path / "s", calibration)
    assert read_camera_mapping(tmp_path / "s") == mapping  # the session's calibration.xml keeps it
    assert read_camera_mapping(tmp_path) is None
    with pytest.raises(CaptureError, match=r"camera 1 \(/dev/v4l/by-path/a\), camera 2 .* not found"):
        mapping.resolved()
    with pytest.raises(CaptureError, match="names one device twice"):
        CameraMapping({1: "x", 2: "x", 3: "y"})


@pytest.mark.parametrize(
    ("cameras", "problem"),
    [
        ('<camera id="one" device="/dev/a"/>', "no number"),
        ('<camera id="1" device="/dev/a"/><camera id="2" device="/dev/b"/>', "needs cameras 1, 2 and 3"),
        (
            '<camera id="1" device="/dev/a"/><camera id="2" device="/dev/a"/>'
            '<camera id="3" device="/dev/c"/>',
            "names one device twice",
        ),
    ],
)
def test_a_broken_saved_mapping_names_its_file_and_the_fix(
    tmp_path: Path, cameras: str, problem: str
) -> None:
    folder = tmp_path / "rig"
    shutil.copytree(DEFAULT_CALIBRATION, folder)
    save_camera_mapping(folder, CameraMapping({1: "/dev/a", 2: "/dev/b", 3: "/dev/c"}))
    index = folder / "calibration.xml"
    text = index.read_text()
    start, end = text.index("<camera_devices>"), text.index("</camera_devices>")
    index.write_text(text[: start + len("<camera_devices>")] + cameras + text[end:])
    with pytest.raises(
        CaptureError, match=rf"{re.escape(str(index))}: <camera_devices>.*{problem}.*--save-mapping"
    ):
        read_camera_mapping(folder)
