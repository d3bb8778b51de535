"""A camera's ``data.xml`` grown in place while recording: valid after every frame, cost flat.

Rewriting a whole data.xml at every flush costs more and more as a recording grows
(20 MB/s after ten minutes of three cameras). Here the file is the contract's
``data.xml`` from the start, and a frame is added by overwriting the closing
``</data>`` with the frame's element and a new ``</data>``: one small ``pwrite`` per
frame, an ``fsync`` per flush, whatever the length of the recording. Frames that come a
little out of order (the encoders run in parallel) are put in place by rewriting the
last few elements after the insertion point, so the indices stay increasing as the
contract's readers require.

A process that is killed leaves the file as it was after its last complete write
(the kernel keeps what ``pwrite`` handed it): valid, listing every frame whose image
was written. A power cut in the middle of a write can leave a torn tail;
:func:`repair_frame_list` cuts it back to the last complete frame and closes the
element again.
"""

from __future__ import annotations

import bisect
import os
import re
from collections import deque
from pathlib import Path

from lxml import etree

from handle_app.core.errors import SessionError
from handle_app.core.session import FrameRecord
from handle_app.core.session.frames import frame_element
from handle_app.core.session.xmlio import XML_DECLARATION, fsync_directory, write_bytes_atomic

FOOTER = b"</data>\n"
TAIL_FRAMES = 256
"""Recent frames kept with their file offsets, for out-of-order insertion."""
_FRAME_LINE = re.compile(rb"^\s*<frame\b[^>]*/>\s*$")


def _index(record: FrameRecord) -> int:
    return record.index


def _header(camera: int) -> bytes:
    return XML_DECLARATION + f'<data camera="{camera}">\n'.encode()


def frame_line(record: FrameRecord) -> bytes:
    """The ``<frame .../>`` line of ``record`` (with its indentation and newline)."""
    return b"  " + etree.tostring(frame_element(etree.Element("data"), record)) + b"\n"


class GrowingFrameList:
    """One camera's data.xml, opened for appending frames (one writer thread).

    Args:
        path: the data.xml (created or replaced: it must list no frames yet).
        camera: its camera id.
    """

    def __init__(self, path: Path, camera: int) -> None:
        self.path = Path(path)
        self.camera = camera
        self.count = 0
        self._tail: deque[tuple[int, int, bytes]] = deque(maxlen=TAIL_FRAMES)  # (index, offset, line)
        self._records: list[FrameRecord] = []
        header = _header(camera)
        self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_TRUNC, 0o666)
        os.write(self._fd, header + FOOTER)
        self._end = len(header)  # where the closing tag starts

    def add(self, record: FrameRecord) -> None:
        """List ``record`` (in index order, whatever order the frames come in).

        Raises:
            OSError: the write failed (the file still lists the frames before).
        """
        line = frame_line(record)
        indices = [entry[0] for entry in self._tail]
        at = bisect.bisect(indices, record.index)
        if at < len(indices):
            if at > 0 and indices[at - 1] == record.index:
                return  # listed already
            if at == 0 and len(self._tail) == self._tail.maxlen:
                self._rewrite_with(record)
                return
            offset = self._tail[at][1]
            moved = [entry[2] for entry in list(self._tail)[at:]]
            os.pwrite(self._fd, line + b"".join(moved) + FOOTER, offset)
            entries = list(self._tail)
            position = offset
            rebuilt = entries[:at]
            for index, text in [(record.index, line), *((e[0], e[2]) for e in entries[at:])]:
                rebuilt.append((index, position, text))
                position += len(text)
            self._tail = deque(rebuilt, maxlen=TAIL_FRAMES)
            self._end = position
        else:
            os.pwrite(self._fd, line + FOOTER, self._end)
            self._tail.append((record.index, self._end, line))
            self._end += len(line)
        bisect.insort(self._records, record, key=_index)
        self.count += 1

    def _rewrite_with(self, record: FrameRecord) -> None:
        """A frame older than every recent one: rewrite the file whole (rare)."""
        at = bisect.bisect_left(self._records, record.index, key=_index)
        if at < len(self._records) and self._records[at].index == record.index:
            return  # listed already
        bisect.insort(self._records, record, key=_index)
        self.count += 1
        self._write_all()

    def _write_all(self) -> None:
        header = _header(self.camera)
        lines = [frame_line(r) for r in self._records]
        os.pwrite(self._fd, header + b"".join(lines) + FOOTER, 0)
        position = len(header)
        entries = []
        for record, text in zip(self._records, lines, strict=True):
            entries.append((record.index, position, text))
            position += len(text)
        self._tail = deque(entries[-TAIL_FRAMES:], maxlen=TAIL_FRAMES)
        self._end = position
        os.ftruncate(self._fd, position + len(FOOTER))

    def sync(self) -> None:
        """Make what is listed durable (``fsync``)."""
        os.fsync(self._fd)

    def close(self) -> None:
        """Stop appending: the file is fsynced and closed as it is (the contract's data.xml
        already; rewriting it would cost seconds after an hour). Safe to call twice."""
        if self._fd < 0:
            return
        try:
            os.fsync(self._fd)
        finally:
            os.close(self._fd)
            self._fd = -1

    @property
    def records(self) -> list[FrameRecord]:
        """The frames listed, in index order."""
        return list(self._records)


def repair_frame_list(path: Path) -> int:
    """Cut a data.xml torn by a power cut back to its last complete frame; frames it keeps.

    A file that is whole is left untouched. The repaired file is written atomically.

    Raises:
        SessionError: the file is not a data.xml that was being recorded.
    """
    path = Path(path)
    data = path.read_bytes()
    try:
        etree.fromstring(data)
        return data.count(b"<frame ")
    except etree.XMLSyntaxError:
        pass
    lines = data.split(b"\n")
    if len(lines) < 2 or not lines[1].startswith(b"<data camera="):
        raise SessionError(f"{path}: not a data.xml being recorded (no <data camera=...>); cannot repair")
    complete = [line for line in lines[2:] if _FRAME_LINE.match(line)]
    body = b"".join(line + b"\n" for line in complete)
    write_bytes_atomic(path, lines[0] + b"\n" + lines[1] + b"\n" + body + FOOTER)
    fsync_directory(path.parent)
    return len(complete)
