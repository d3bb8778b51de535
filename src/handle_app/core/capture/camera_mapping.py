"""Cameras 1, 2, 3 -> the physical cameras, saved with the rig's calibration.

A calibration belongs to physical cameras: the stereo pairs were measured with the left
camera at one USB port and the middle one at another. So the mapping is kept in the
calibration folder's ``calibration.xml``, as an optional element the session format
does not name (readers keep and ignore it; it travels into every session recorded
with that calibration)::

    <calibration>
      ...
      <camera_devices>
        <camera id="1" device="/dev/v4l/by-path/pci-0000:00:14.0-usb-0:1:1.0-video-index0"/>
        <camera id="2" device="/dev/v4l/by-path/pci-0000:00:14.0-usb-0:2:1.0-video-index0"/>
        <camera id="3" device="/dev/v4l/by-path/pci-0000:00:1a.0-usb-0:1:1.0-video-index0"/>
      </camera_devices>
    </calibration>
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path

from lxml import etree

from handle_app.core.capture.identity import resolve_device
from handle_app.core.errors import CaptureError
from handle_app.core.session.calibration_index import FILE_NAME as INDEX_FILE
from handle_app.core.session.calibration_index import (
    CalibrationIndex,
    read_calibration_index,
    write_calibration_index,
)
from handle_app.core.session.root import CAMERA_IDS
from handle_app.core.session.xmlio import XmlExtras

ELEMENT = "camera_devices"


@dataclass(frozen=True)
class CameraMapping:
    """Camera id -> its device name (a ``/dev/v4l/by-path`` link where there is one)."""

    devices: dict[int, str]

    def __post_init__(self) -> None:
        if sorted(self.devices) != list(CAMERA_IDS):
            raise CaptureError(f"a camera mapping needs cameras 1, 2 and 3; it has {sorted(self.devices)}")
        if len(set(self.devices.values())) != len(CAMERA_IDS):
            raise CaptureError(f"a camera mapping names one device twice: {self.devices}")

    def swapped(self, a: int, b: int) -> CameraMapping:
        """The mapping with cameras ``a`` and ``b`` exchanged."""
        devices = dict(self.devices)
        devices[a], devices[b] = devices[b], devices[a]
        return CameraMapping(devices)

    def resolved(self) -> dict[int, str]:
        """Camera id -> ``/dev/videoN`` now.

        Raises:
            CaptureError: a mapped camera is not plugged in (its link is gone), named.
        """
        missing = [f"camera {c} ({d})" for c, d in sorted(self.devices.items()) if not os.path.exists(d)]
        if missing:
            raise CaptureError(
                f"{', '.join(missing)} not found: plug the camera into the USB port it was calibrated at "
                "(handle-app record --list shows the ports in use), or map the cameras again with "
                "--devices A,B,C --save-mapping"
            )
        return {c: resolve_device(d) for c, d in self.devices.items()}


def _index(directory: Path) -> CalibrationIndex:
    path = Path(directory) / INDEX_FILE
    return read_calibration_index(path, str(path)) if path.is_file() else CalibrationIndex()


def mapping_from_extras(extras: XmlExtras, *, source: str = INDEX_FILE) -> CameraMapping | None:
    """The ``<camera_devices>`` among the extras of the calibration.xml ``source``, None if
    there is none.

    Raises:
        CaptureError: the element is not a mapping of cameras 1, 2, 3 to three devices;
            the message names ``source`` and how to save the mapping again.
    """
    fix = "save the mapping again (handle-app record --devices A,B,C --save-mapping)"
    for child in extras.children:
        node = etree.fromstring(child)
        if node.tag == ELEMENT:
            try:
                devices = {int(c.get("id", "0")): c.get("device", "") for c in node.iter("camera")}
                return CameraMapping(devices)
            except ValueError:
                raise CaptureError(f"{source}: <{ELEMENT}>: a camera id is no number; {fix}") from None
            except CaptureError as error:
                raise CaptureError(f"{source}: <{ELEMENT}>: {error}; {fix}") from None
    return None


def read_camera_mapping(directory: Path) -> CameraMapping | None:
    """The mapping saved with the calibration in ``directory``, None if none is.

    Raises:
        CaptureError: the saved mapping is broken (see :func:`mapping_from_extras`).
    """
    return mapping_from_extras(_index(directory).extras, source=str(Path(directory) / INDEX_FILE))


def mapping_extras(extras: XmlExtras, mapping: CameraMapping) -> XmlExtras:
    """``extras`` with its ``<camera_devices>`` replaced by ``mapping``'s."""
    node = etree.Element(ELEMENT)
    for camera, device in sorted(mapping.devices.items()):
        etree.SubElement(node, "camera", id=str(camera), device=device)
    kept = tuple(c for c in extras.children if etree.fromstring(c).tag != ELEMENT)
    return replace(extras, children=(*kept, etree.tostring(node)))


def save_camera_mapping(directory: Path, mapping: CameraMapping) -> Path:
    """Save ``mapping`` into ``directory``'s calibration.xml (written atomically); its path."""
    index = _index(directory)
    index.extras = mapping_extras(index.extras, mapping)
    path = Path(directory) / INDEX_FILE
    write_calibration_index(path, index)
    return path
