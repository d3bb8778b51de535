"""``cam_N/data.xml``: one camera's frame list with absolute timestamps."""

from __future__ import annotations

import bisect
import math
import operator
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from itertools import chain
from pathlib import Path
from typing import cast

import numpy as np
from lxml import etree

from handle_app.core.errors import SessionFormatError
from handle_app.core.session import frames_cache
from handle_app.core.session.paths import check_relative_path
from handle_app.core.session.xmlio import (
    MAX_XML_BYTES,
    NO_EXTRAS,
    PLAIN_FLOAT,
    PLAIN_INT,
    Node,
    XmlExtras,
    parse_xml_bytes,
    read_regular_file,
    sub,
    write_xml_atomic,
)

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


_FRAME_ATTRIBUTES = frozenset({"index", "file", "timestamp", "sequence"})
_PLAIN_FILE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")
"""A file name in the camera's folder that needs no path check (no ``/``, ``\\``, ``..``)."""


_SPACE = rb"[ \t\r\n]*"
_FRAME_TEXT = b'<frame index="" file="" timestamp=""/>'
_SEQUENCE_TEXT = b' sequence=""'
_PLAIN_FRAME = re.compile(
    rb'([ \t\r\n]*)<frame index="([0-9]+)" file="([A-Za-z0-9_][A-Za-z0-9_.-]*)" '
    rb'timestamp="([0-9]+(?:\.[0-9]+)?)"(?: sequence="([0-9]+)")?/>'
)
_PLAIN_DOCUMENT = re.compile(
    rb'<\?xml version="1\.0" encoding="UTF-8"\?>' + _SPACE + rb'<data camera="([0-9]+)">(.*)</data>' + _SPACE,
    re.DOTALL,
)
"""data.xml as the recorder writes it: the declaration, ``<data camera>``, plain ``<frame>``
elements (the contract's attributes in its order, plain numbers and file names) and
whitespace; well-formed XML by its construction, read without building a tree."""


def _plain_document(data: bytes) -> CameraFrames | None:
    """The frames of a data.xml written as :data:`_PLAIN_DOCUMENT` says, in order (as
    :func:`_check_order` wants), or None for any other."""
    document = _PLAIN_DOCUMENT.fullmatch(data)
    if document is None:
        return None
    body = document.group(2).rstrip(b" \t\r\n")
    if b".." in body:  # "..": the path checks decide
        return None
    fields = _PLAIN_FRAME.findall(body)  # (space, index, file, timestamp, sequence) of each
    sequences = [f[4] for f in fields]
    with_sequence = len(sequences) - sequences.count(b"")
    matched = len(b"".join(chain.from_iterable(fields)))
    matched += len(fields) * len(_FRAME_TEXT) + with_sequence * len(_SEQUENCE_TEXT)
    if matched != len(body):  # the matches are disjoint: they cover the body, nothing else is in it
        return None
    indices = list(map(int, [f[1] for f in fields]))
    times = list(map(float, [f[3] for f in fields]))
    ordered = all(map(operator.lt, indices, indices[1:])) and all(map(operator.le, times, times[1:]))
    if not ordered or (times and times[0] < 0):  # the checking reader names the frame
        return None
    files = [f[2].decode("ascii") for f in fields]
    frames = list(map(FrameRecord, indices, files, times, [int(s) if s else None for s in sequences]))
    return CameraFrames(camera=int(document.group(1)), frames=frames)


_XPATH = {
    query: etree.XPath(query, smart_strings=False)
    for query in (
        "count(frame)",
        "count(frame/@*)",
        "count(frame/node())",
        *(f"frame/@{name}" for name in _FRAME_ATTRIBUTES),
    )
}


def _count(root: etree._Element, query: str) -> int:
    return int(cast(float, _XPATH[query](root)))


def _strings(root: etree._Element, query: str) -> list[str]:
    return cast(list[str], _XPATH[query](root))


def _plain_records(root: etree._Element) -> list[FrameRecord] | None:
    """Every ``<frame>``'s record where each holds only the contract's attributes, plainly
    written (read in bulk); None for anything else (then read with every check)."""
    count = _count(root, "count(frame)")
    indices, files, timestamps, sequences = (
        _strings(root, f"frame/@{name}") for name in ("index", "file", "timestamp", "sequence")
    )
    attributes = _count(root, "count(frame/@*)")
    if (
        len(indices) != count
        or len(files) != count
        or len(timestamps) != count
        or len(sequences) not in (0, count)
        or attributes != 3 * count + len(sequences)
        or _count(root, "count(frame/node())")
    ):
        return None
    if not all(map(_PLAIN_FILE.fullmatch, files)) or any(".." in f for f in files):
        return None
    # int() and float() also take "4_5", " 7", "inf" and non-ASCII digits: those go to the
    # checking reader, which says what is wrong
    numbers_plain = (
        all(map(PLAIN_INT.fullmatch, indices))
        and all(map(PLAIN_FLOAT.fullmatch, timestamps))
        and all(map(PLAIN_INT.fullmatch, sequences))
    )
    if not numbers_plain:
        return None
    try:
        index_values = list(map(int, indices))
        time_values = list(map(float, timestamps))
        sequence_values = list(map(int, sequences)) if sequences else [None] * count
    except ValueError:
        return None
    if not all(map(math.isfinite, time_values)):
        return None
    return list(map(FrameRecord, index_values, files, time_values, sequence_values))


def _checked_record(node: Node) -> FrameRecord:
    index = node.attr_int("index")
    node.path = f"frame[@index='{index}']"
    return FrameRecord(
        index=index,
        file=check_relative_path(node, node.attr("file"), "file"),
        timestamp=node.attr_float("timestamp"),
        sequence=node.optional_attr_int("sequence"),
        extras=node.extras(),
    )


def read_camera_frames(path: Path, label: str, *, named_by: str | None = None) -> CameraFrames:
    """Read a data.xml; frame indices strictly increasing, timestamps non-negative and never
    going back.

    A file as the recorder writes it is read without an XML tree (:data:`_PLAIN_DOCUMENT`)
    and remembered in the user's cache (:mod:`frames_cache`: the next open of the same file
    reads its columns back);
    one of plain ``<frame>`` elements (the contract's attributes only, plain decimal
    numbers) is read in bulk, any other through the checking reader, element by element:
    a 108,000-frame file reads in a fraction of the time.
    """
    key = frames_cache.identity(Path(path))
    cached = frames_cache.load(Path(path), key) if key is not None else None
    if cached is not None:
        return _cached_frames(cached)
    data = read_regular_file(Path(path), label, limit=MAX_XML_BYTES, named_by=named_by)
    plain_document = _plain_document(data)
    if plain_document is not None:  # in order (else it is None)
        after = frames_cache.identity(Path(path))  # the file did not change while it was read
        if key is not None and after is not None and np.array_equal(after, key):
            _remember(Path(path), key, plain_document)
        return plain_document
    element = parse_xml_bytes(data, label)
    if element.tag != "data":
        raise SessionFormatError(label, f"root element is <{element.tag}>, expected <data>")
    root = Node(element, label)
    camera = root.attr_int("camera")
    elements = root.take_child_elements("frame")
    plain = _plain_records(root.element)
    frames = plain if plain is not None else [_checked_record(Node(e, root.file, "frame")) for e in elements]
    _check_order(frames, root)
    return CameraFrames(camera=camera, frames=frames, extras=root.extras())


def _remember(path: Path, key: np.ndarray, read: CameraFrames) -> None:
    """Keep the plainly written ``read`` of ``path`` in :mod:`frames_cache`."""
    indices = [f.index for f in read.frames]
    files = [f.file for f in read.frames]
    named = files == [frame_file_name(index) for index in indices]
    sequences = [frames_cache.NO_SEQUENCE if f.sequence is None else f.sequence for f in read.frames]
    columns = frames_cache.FrameColumns(
        read.camera,
        np.array(indices, dtype=np.int64),
        None if named else files,
        np.array([f.timestamp for f in read.frames], dtype=np.float64),
        np.array(sequences, dtype=np.int64),
    )
    frames_cache.store(path, key, columns)


def _cached_frames(columns: frames_cache.FrameColumns) -> CameraFrames:
    indices = columns.indices.tolist()
    files = columns.files if columns.files is not None else [frame_file_name(index) for index in indices]
    sequences = [None if s == frames_cache.NO_SEQUENCE else s for s in columns.sequences.tolist()]
    records = list(map(FrameRecord, indices, files, columns.timestamps.tolist(), sequences))
    return CameraFrames(camera=columns.camera, frames=records)


def _check_order(frames: list[FrameRecord], root: Node) -> None:
    """Frame indices strictly increasing, timestamps non-negative and never going back.

    Raises:
        SessionFormatError: naming the first frame that is not.
    """
    previous = -1
    previous_time = 0.0
    for record in frames:
        if record.index <= previous:
            problem = f"frame index {record.index} follows {previous}; indices must be unique and increasing"
        elif record.timestamp < 0:
            problem = f"timestamp {record.timestamp} is negative; timestamps are Unix seconds"
        elif record.timestamp < previous_time:
            problem = (
                f"timestamp {record.timestamp:.6f} is before frame {previous}'s ({previous_time:.6f}); "
                "a camera's frames cannot go back in time"
            )
        else:
            previous, previous_time = record.index, record.timestamp
            continue
        raise Node(root.element, root.file, f"frame[@index='{record.index}']").error(problem)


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
