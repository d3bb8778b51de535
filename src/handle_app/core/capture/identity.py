"""Which physical camera is which: stable names, USB buses, the bandwidth they share.

``/dev/videoN`` numbers follow the order the kernel found the devices in, which changes
across reboots and replugs; PS Eyes have no serial number, so the only stable name of
a camera is the USB port it is plugged into: udev's ``/dev/v4l/by-path/...`` link
(``pci-0000:00:14.0-usb-0:1:1.0-video-index0``). This module resolves those links,
reads a device's USB bus from sysfs (``/sys/class/video4linux/videoN/device`` is the
USB interface; its parent device has ``busnum``, ``devnum`` and ``speed``), and warns
when cameras share a bus that cannot carry them all: YUYV 640x480 at 60 fps is
295 Mbit/s of isochronous data, and USB 2.0 reserves at most 80 % of a high-speed bus
(384 of 480 Mbit/s) for periodic transfers (USB 2.0 specification, 5.6.4), so two PS
Eyes at full rate need two buses.
"""

from __future__ import annotations

import os
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

BY_PATH = Path("/dev/v4l/by-path")
SYSFS_VIDEO = Path("/sys/class/video4linux")
PERIODIC_SHARE = 0.8
"""Fraction of a USB 2.0 bus's bandwidth that isochronous (periodic) transfers may use."""
HIGH_SPEED_MBPS = 480.0


@dataclass(frozen=True)
class UsbLocation:
    """Where a camera is plugged in.

    Attributes:
        bus: the USB bus number (``busnum``: one per root hub).
        device: its device number on that bus (``devnum``).
        port: the sysfs name of the USB device (``1-1.2``: bus 1, port 1, hub port 2).
        speed_mbps: the link speed (480 for USB 2.0 high speed).
    """

    bus: int
    device: int
    port: str
    speed_mbps: float

    def __str__(self) -> str:
        return f"USB bus {self.bus} device {self.device} (port {self.port}, {self.speed_mbps:g} Mbit/s)"


def by_path_names(directory: Path = BY_PATH) -> dict[str, str]:
    """``/dev/videoN`` -> its ``/dev/v4l/by-path`` link (the ``video-index0`` one if several)."""
    names: dict[str, str] = {}
    if not directory.is_dir():
        return names
    for link in sorted(directory.iterdir()):
        target = os.path.realpath(link)
        current = names.get(target)
        if current is None or (link.name.endswith("index0") and not current.endswith("index0")):
            names[target] = str(link)
    return names


def resolve_device(name: str) -> str:
    """The ``/dev/videoN`` a name (by-path link or device) stands for; the name if it is no link."""
    return os.path.realpath(name) if os.path.islink(name) else name


def usb_location(device: str, sysfs: Path = SYSFS_VIDEO) -> UsbLocation | None:
    """The USB bus and port of ``/dev/videoN`` from sysfs; None if it is not a USB device."""
    node = sysfs / Path(resolve_device(device)).name / "device"
    if not node.exists():
        return None
    current = Path(os.path.realpath(node))
    for _ in range(4):  # the interface's parent is the USB device
        if (current / "busnum").is_file():
            try:
                bus = int((current / "busnum").read_text().strip())
                number = int((current / "devnum").read_text().strip())
                speed = float((current / "speed").read_text().strip())
            except (OSError, ValueError):
                return None
            return UsbLocation(bus, number, current.name, speed)
        current = current.parent
    return None


def stream_mbps(width: int, height: int, fps: float, bits_per_pixel: int = 16) -> float:
    """Mbit/s of an uncompressed stream (YUYV: 16 bits a pixel)."""
    return width * height * bits_per_pixel * fps / 1e6


def bus_warnings(
    locations: dict[int, UsbLocation | None], *, width: int, height: int, fps: float
) -> list[str]:
    """A warning per USB bus whose cameras need more than it can carry."""
    by_bus: dict[int, list[int]] = defaultdict(list)
    speeds: dict[int, float] = {}
    for camera, location in sorted(locations.items()):
        if location is not None:
            by_bus[location.bus].append(camera)
            speeds[location.bus] = min(location.speed_mbps, HIGH_SPEED_MBPS)
    warnings = []
    need = stream_mbps(width, height, fps)
    for bus, cameras in sorted(by_bus.items()):
        capacity = PERIODIC_SHARE * speeds[bus]
        if len(cameras) > 1 and need * len(cameras) > capacity:
            names = " and ".join(f"camera {c}" for c in cameras)
            warnings.append(
                f"{names} share USB bus {bus}: together they need {need * len(cameras):.0f} Mbit/s of "
                f"YUYV {width}x{height} at {fps:g} fps, the bus carries {capacity:.0f}; plug them into "
                "ports of different USB controllers (or the stream fails with 'no space left on device')"
            )
    return warnings
