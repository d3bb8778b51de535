"""The one writer of a recording: JPEG files and data.xml kept current on disk.

Images are written as they come; each camera's data.xml is rewritten atomically
(temporary file, fsync, rename) every ``flush_interval`` seconds, listing exactly the
frames whose image is already written. If the process is killed, the session on disk
is valid and lists all but the last ``flush_interval`` s of frames (images written
after the last rewrite stay on disk, unlisted). The frame elements are serialised once
each and kept, so a rewrite costs a copy, not a new XML tree.

When a write fails (the disk is full, the folder not writable) the writer stops
writing images, keeps draining its queue (so nothing upstream blocks), records why in
:attr:`SessionWriter.failure`, and still tries to write the data.xml of what it wrote.
"""

from __future__ import annotations

import bisect
import errno
import threading
import time
from collections.abc import Callable
from pathlib import Path

from lxml import etree

from handle_app.core.capture.encoder import EncodedFrame
from handle_app.core.capture.queues import END, BoundedQueue, EndMarker
from handle_app.core.session import FrameRecord, Session, frame_file_name
from handle_app.core.session.frames import frame_element
from handle_app.core.session.xmlio import XML_DECLARATION, write_bytes_atomic

FLUSH_INTERVAL = 0.5
"""Seconds between rewrites of the data.xml files while recording."""


def describe_os_error(error: OSError) -> str:
    """Words for a failed write, with what to do."""
    if error.errno == errno.ENOSPC:
        return "the disk is full; free space or record to another disk"
    if error.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        return f"it is not writable ({error.strerror}); record to a folder you may write"
    return f"{error.strerror or error}"


class SessionWriter:
    """Writes the encoded frames of one session from ``frames`` (a thread).

    Args:
        session: the session, created; its data.xml lists grow as frames are written.
        frames: the queue the encoders fill; :data:`END` ends the writer.
        written: called with each frame once its image is written.
        discarded: called with each frame that could not be written.
        report: bytes of recording.xml, written beside data.xml at every flush.
        flush_interval: seconds between data.xml rewrites.
    """

    def __init__(
        self,
        session: Session,
        frames: BoundedQueue[EncodedFrame | EndMarker],
        *,
        written: Callable[[EncodedFrame], None],
        discarded: Callable[[EncodedFrame], None],
        report: Callable[[], bytes] | None = None,
        flush_interval: float = FLUSH_INTERVAL,
    ) -> None:
        self.session = session
        self.frames = frames
        self.flush_interval = flush_interval
        self._written = written
        self._discarded = discarded
        self._report = report
        self.failure: str | None = None
        self.unlisted = 0  # images written but not in data.xml (the last flush failed)
        self._elements: dict[int, list[bytes]] = {c: [] for c in session.frames}
        self._indices: dict[int, list[int]] = {c: [] for c in session.frames}
        self._listed = dict.fromkeys(session.frames, 0)
        self._folders = {c: session.camera_folder(c) for c in session.frames}
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name="session-writer", daemon=True)

    def start(self) -> None:
        """Start writing."""
        self._thread.start()

    def finish(self, timeout: float) -> bool:
        """Write what is queued, the final data.xml files, and stop; False if not done in time."""
        self.frames.put_always(END)
        self._thread.join(timeout)
        return not self._thread.is_alive()

    @property
    def listed(self) -> dict[int, int]:
        """Frames per camera that the data.xml on disk lists."""
        with self._lock:
            return dict(self._listed)

    # the thread ---------------------------------------------------------------------
    def _run(self) -> None:
        next_flush = time.monotonic() + self.flush_interval
        while True:
            item = self.frames.get(timeout=max(next_flush - time.monotonic(), 0.0))
            if isinstance(item, EndMarker):
                break
            if item is not None:
                self._take(item)
            if time.monotonic() >= next_flush:
                self.flush()
                next_flush = time.monotonic() + self.flush_interval
        self.flush()

    def _take(self, item: EncodedFrame) -> None:
        if self.failure is not None:
            self._discarded(item)
            return
        name = frame_file_name(item.index)
        path = self._folders[item.camera] / name
        try:
            self._write_image(path, item.jpeg)
        except OSError as error:
            label = f"{self.session.description.camera(item.camera).folder}/{name}"
            self.failure = (
                f"{self.session.path}: writing {label} failed: {describe_os_error(error)}; recording "
                "stopped, the frames written before are kept"
            )
            self._discarded(item)
            return
        record = FrameRecord(item.index, name, item.timestamp, sequence=item.sequence)
        element = b"  " + etree.tostring(frame_element(etree.Element("data"), record))
        # encoders run in parallel: a camera's frames may come a little out of order
        indices = self._indices[item.camera]
        at = bisect.bisect(indices, item.index)
        indices.insert(at, item.index)
        self._elements[item.camera].insert(at, element)
        self.session.frames[item.camera].frames.insert(at, record)
        self._written(item)

    @staticmethod
    def _write_image(path: Path, data: bytes) -> None:
        """Write one image file (a seam for tests of a failing disk)."""
        with path.open("wb") as handle:
            handle.write(data)

    def flush(self) -> None:
        """Rewrite every data.xml (and recording.xml) that is behind the frames written."""
        try:
            for camera, elements in self._elements.items():
                count = len(elements)
                if count == self._listed[camera]:
                    continue
                head = f'<data camera="{camera}">\n'.encode()
                body = b"\n".join(elements[:count])
                data = XML_DECLARATION + head + body + (b"\n" if count else b"") + b"</data>\n"
                write_bytes_atomic(self.session.path / self.session.description.camera(camera).data, data)
                with self._lock:
                    self._listed[camera] = count
            if self._report is not None:
                write_bytes_atomic(self.session.path / REPORT_FILE, self._report())
            self.unlisted = 0
        except OSError as error:
            self.unlisted = sum(len(e) for e in self._elements.values()) - sum(self._listed.values())
            if self.failure is None:
                self.failure = (
                    f"{self.session.path}: updating the frame lists failed: {describe_os_error(error)}; "
                    "recording stopped, the frames listed before are kept"
                )


REPORT_FILE = "recording.xml"
"""The recording report in the session folder (not part of the contract; readers ignore it)."""
