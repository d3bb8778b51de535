"""``root.xml``: the session's cameras, their image folders, and the calibration index."""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import UTC, datetime
from enum import StrEnum
from pathlib import Path

from lxml import etree

from handle_app.core.session.paths import check_relative_path
from handle_app.core.session.xmlio import (
    NO_EXTRAS,
    Node,
    XmlExtras,
    fmt_float,
    read_root,
    sub,
    write_xml_atomic,
)

FILE_NAME = "root.xml"
FORMAT_NAME = "handle-session"
FORMAT_VERSION = 1
CAMERA_IDS = (1, 2, 3)


class CameraPosition(StrEnum):
    """Where a camera stands in the rig, seen from behind it."""

    LEFT = "left"
    MIDDLE = "middle"
    RIGHT = "right"


CAMERA_POSITIONS = {1: CameraPosition.LEFT, 2: CameraPosition.MIDDLE, 3: CameraPosition.RIGHT}


@dataclass
class CameraDescription:
    """One ``<camera>`` of root.xml.

    Attributes:
        id: 1 (left), 2 (middle, reference) or 3 (right).
        folder: image folder relative to the session, e.g. ``cam_1``.
        data: the frame list relative to the session, e.g. ``cam_1/data.xml``.
        device: the capture device (``/dev/video0``), ``synthetic`` or None.
        fps: nominal frame rate.
    """

    id: int
    position: CameraPosition
    folder: str
    data: str
    device: str | None = None
    width: int = 640
    height: int = 480
    pixel_format: str = "YUYV"
    fps: float = 60.0
    extras: XmlExtras = NO_EXTRAS

    @classmethod
    def default(cls, camera_id: int, *, device: str | None = None, fps: float = 60.0) -> CameraDescription:
        """Camera ``camera_id`` laid out as the contract shows it (``cam_N``)."""
        return cls(
            id=camera_id,
            position=CAMERA_POSITIONS[camera_id],
            folder=f"cam_{camera_id}",
            data=f"cam_{camera_id}/data.xml",
            device=device,
            fps=fps,
        )


@dataclass
class SessionDescription:
    """The whole ``root.xml``."""

    name: str
    cameras: list[CameraDescription]
    created: datetime = field(default_factory=lambda: datetime.now(UTC))
    description: str = ""
    calibration_file: str = "calibration.xml"
    version: int = FORMAT_VERSION
    extras: XmlExtras = NO_EXTRAS
    cameras_extras: XmlExtras = NO_EXTRAS
    calibration_extras: XmlExtras = NO_EXTRAS

    def camera(self, camera_id: int) -> CameraDescription:
        """The camera with id ``camera_id``."""
        for camera in self.cameras:
            if camera.id == camera_id:
                return camera
        raise KeyError(camera_id)


def _read_camera(node: Node) -> CameraDescription:
    camera_id = node.attr_int("id")
    node.path = f"cameras/camera[@id='{camera_id}']"
    if camera_id not in CAMERA_IDS:
        raise node.error(f"camera id {camera_id} is not 1, 2 or 3")
    position_text = node.attr("position")
    try:
        position = CameraPosition(position_text)
    except ValueError:
        raise node.error(f"position '{position_text}' is not left, middle or right") from None
    if position is not CAMERA_POSITIONS[camera_id]:
        raise node.error(
            f"camera {camera_id} must be '{CAMERA_POSITIONS[camera_id].value}', not '{position.value}'"
        )
    folder = check_relative_path(node, node.attr("folder"), "folder")
    data = check_relative_path(node, node.attr("data"), "data")
    width = node.child("width").int_text()
    height = node.child("height").int_text()
    if width <= 0 or height <= 0:
        raise node.error(f"image size {width}x{height} must be positive")
    fps = node.float_child("fps")
    if fps <= 0:
        raise node.error(f"fps must be positive, is {fps}")
    return CameraDescription(
        id=camera_id,
        position=position,
        folder=folder,
        data=data,
        device=node.optional_text_child("device"),
        width=width,
        height=height,
        pixel_format=node.text_child("pixel_format"),
        fps=fps,
        extras=node.extras(),
    )


def read_session_description(path: Path, label: str = FILE_NAME) -> SessionDescription:
    """Read root.xml: three cameras with ids 1-3 and the calibration reference."""
    root = read_root(Path(path), label, "session")
    format_name = root.optional_attr("format")
    if format_name not in (None, FORMAT_NAME):
        raise root.error(f"format '{format_name}' is not '{FORMAT_NAME}'")
    version = root.optional_attr_int("version") or FORMAT_VERSION
    if version > FORMAT_VERSION:
        raise root.error(
            f"format version {version} is newer than this handle-app reads ({FORMAT_VERSION}); upgrade it"
        )
    created_text = root.optional_text_child("created")
    created = datetime.now(UTC)
    if created_text:
        try:
            created = datetime.fromisoformat(created_text)
        except ValueError:
            raise root.child("created").error(f"'{created_text}' is not an ISO 8601 time") from None
    cameras_node = root.child("cameras")
    cameras = [_read_camera(c) for c in cameras_node.children("camera")]
    ids = sorted(c.id for c in cameras)
    if ids != list(CAMERA_IDS):
        raise cameras_node.error(
            f"the session needs cameras 1, 2 and 3 exactly once each; it has {ids or 'none'}"
        )
    count = cameras_node.optional_attr_int("count")
    if count is not None and count != len(cameras):
        raise cameras_node.error(f"count says {count} but {len(cameras)} cameras are listed")
    calibration = root.child("calibration")
    calibration_file = check_relative_path(calibration, calibration.attr("file"), "file")
    return SessionDescription(
        name=root.optional_text_child("name") or Path(path).resolve().parent.name,
        cameras=sorted(cameras, key=lambda c: c.id),
        created=created,
        description=root.optional_text_child("description") or "",
        calibration_file=calibration_file,
        version=version,
        extras=root.extras(),
        cameras_extras=cameras_node.extras(),
        calibration_extras=calibration.extras(),
    )


def session_description_tree(session: SessionDescription) -> etree._Element:
    """The XML tree of root.xml."""
    root = etree.Element("session", format=FORMAT_NAME, version=str(session.version))
    sub(root, "name", session.name)
    sub(root, "created", session.created.isoformat(timespec="microseconds"))
    sub(root, "description", session.description)
    cameras = sub(root, "cameras", count=str(len(session.cameras)))
    for camera in session.cameras:
        node = sub(
            cameras,
            "camera",
            id=str(camera.id),
            position=camera.position.value,
            folder=camera.folder,
            data=camera.data,
        )
        if camera.device is not None:
            sub(node, "device", camera.device)
        sub(node, "width", str(camera.width))
        sub(node, "height", str(camera.height))
        sub(node, "pixel_format", camera.pixel_format)
        sub(
            node, "fps", fmt_float(camera.fps) if not float(camera.fps).is_integer() else str(int(camera.fps))
        )
        camera.extras.apply(node)
    session.cameras_extras.apply(cameras)
    calibration = sub(root, "calibration", file=session.calibration_file)
    session.calibration_extras.apply(calibration)
    session.extras.apply(root)
    return root


def write_session_description(path: Path, session: SessionDescription) -> None:
    """Write root.xml atomically."""
    write_xml_atomic(Path(path), session_description_tree(session))
