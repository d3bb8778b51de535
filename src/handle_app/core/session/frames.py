"""``cam_N/data.xml``: one camera's frame list with absolute timestamps."""

from __future__ import annotations

import bisect
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from lxml import etree

from handle_app.core.session.paths import check_relative_path
from handle_app.core.session.xmlio import NO_EXTRAS, XmlExtras, read_root, sub, write_xml_atomic

FILE_NAME = "data.xml"


def frame_file_name(index: int, extension: str = "jpg") -> str:
    """The contract's image name of frame ``index``: six digits, ``000012.jpg``."""
    return f"{index:06d}.{extension}"


@dataclass(frozen=True, slots=True)
class FrameRecord:
    """One ``<frame>``.

    Attributes:
        index: the frame set this frame belongs to.
        file: image file relative to the camera's folder.
        timestamp: absolute Unix time in seconds.
        sequence: the driver's frame counter, where the camera gives one.
    """

    index: int
    file: str
    timestamp: float
    sequence: int | None = None
    extras: XmlExtras = NO_EXTRAS


@dataclass
class CameraFrames:
    """The whole data.xml of one camera: its frames in index order."""

    camera: int
    frames: list[FrameRecord] = field(default_factory=list)
    extras: XmlExtras = NO_EXTRAS

    def by_index(self) -> dict[int, FrameRecord]:
        """Frame index -> record."""
        return {f.index: f for f in self.frames}

    def record(self, index: int) -> FrameRecord | None:
        """The record of frame ``index``, or None; a binary search (frames are in ascending
        index order, as data.xml requires)."""
        position = bisect.bisect_left(self.frames, index, key=_frame_index)
        if position < len(self.frames) and self.frames[position].index == index:
            return self.frames[position]
        return None

    def indices(self) -> list[int]:
        """The frame indices present, ascending."""
        return [f.index for f in self.frames]


def _frame_index(record: FrameRecord) -> int:
    return record.index


def read_camera_frames(path: Path, label: str, *, named_by: str | None = None) -> CameraFrames:
    """Read a data.xml; frame indices must be non-negative and strictly increasing."""
    root = read_root(Path(path), label, "data", named_by=named_by)
    camera = root.attr_int("camera")
    frames: list[FrameRecord] = []
    previous = -1
    for node in root.children("frame"):
        index = node.attr_int("index")
        node.path = f"frame[@index='{index}']"
        if index <= previous:
            raise node.error(f"frame index {index} follows {previous}; indices must be unique and increasing")
        previous = index
        frames.append(
            FrameRecord(
                index=index,
                file=check_relative_path(node, node.attr("file"), "file"),
                timestamp=node.attr_float("timestamp"),
                sequence=node.optional_attr_int("sequence"),
                extras=node.extras(),
            )
        )
    return CameraFrames(camera=camera, frames=frames, extras=root.extras())


def frame_element(parent: etree._Element, frame: FrameRecord) -> etree._Element:
    """Append the ``<frame>`` of ``frame`` to ``parent``."""
    attributes = {"index": str(frame.index), "file": frame.file, "timestamp": f"{frame.timestamp:.6f}"}
    if frame.sequence is not None:
        attributes["sequence"] = str(frame.sequence)
    node = sub(parent, "frame", **attributes)
    frame.extras.apply(node)
    return node


def camera_frames_tree(frames: CameraFrames, records: Iterable[FrameRecord] | None = None) -> etree._Element:
    """The XML tree of data.xml (``records`` overrides ``frames.frames`` if given)."""
    root = etree.Element("data", camera=str(frames.camera))
    for frame in frames.frames if records is None else records:
        frame_element(root, frame)
    frames.extras.apply(root)
    return root


def write_camera_frames(path: Path, frames: CameraFrames) -> None:
    """Write data.xml atomically."""
    write_xml_atomic(Path(path), camera_frames_tree(frames))
