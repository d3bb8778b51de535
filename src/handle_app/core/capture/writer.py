"""The one writer of a recording: JPEG files and growing data.xml frame lists.

Images are written as they come, and each image's frame is listed in its camera's
data.xml right after (:class:`~handle_app.core.capture.frame_index.GrowingFrameList`:
one small in-place write per frame, so the cost per frame stays the same for hours).
Every ``flush_interval`` seconds the lists are fsynced and recording.xml is rewritten.
If the process is killed, the session on disk is valid and lists every frame whose
image was written; at the end each data.xml is fsynced and closed as it is.

When a write fails (the disk is full, the folder not writable) the writer stops
writing images, keeps draining its queue (so nothing upstream blocks), records why in
:attr:`SessionWriter.failure`, and keeps the frame lists of what it wrote.
"""

from __future__ import annotations

import errno
import threading
import time
from collections.abc import Callable
from pathlib import Path

from handle_app.core.capture.encoder import EncodedFrame
from handle_app.core.capture.frame_index import GrowingFrameList
from handle_app.core.capture.queues import END, BoundedQueue, EndMarker
from handle_app.core.session import FrameRecord, Session, frame_file_name
from handle_app.core.session.xmlio import write_bytes_atomic

FLUSH_INTERVAL = 0.5
"""Seconds between fsyncs of the frame lists (and rewrites of recording.xml) while recording."""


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
        report: bytes of recording.xml, written beside root.xml at every flush.
        flush_interval: seconds between fsyncs of the frame lists.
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
        self.unlisted = 0  # images written but not in data.xml (listing them failed)
        self.busy_seconds = 0.0  # wall time spent writing (images, lists, fsyncs, report)
        self.cpu_seconds = 0.0  # CPU time of the writer thread
        self._lists = {
            c: GrowingFrameList(session.path / session.description.camera(c).data, c) for c in session.frames
        }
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
            return {c: frame_list.count for c, frame_list in self._lists.items()}

    # the thread ---------------------------------------------------------------------
    def _run(self) -> None:
        next_flush = time.monotonic() + self.flush_interval
        try:
            while True:
                item = self.frames.get(timeout=max(next_flush - time.monotonic(), 0.0))
                if isinstance(item, EndMarker):
                    break
                began = time.perf_counter()
                if item is not None:
                    self._take(item)
                if time.monotonic() >= next_flush:
                    self.flush()
                    next_flush = time.monotonic() + self.flush_interval
                self.busy_seconds += time.perf_counter() - began
                self.cpu_seconds = time.thread_time()
            self.flush()
        finally:
            self._close_lists()

    def _close_lists(self) -> None:
        for camera, frame_list in self._lists.items():
            try:
                with self._lock:
                    frame_list.close()
            except OSError as error:
                self._fail(f"writing {frame_list.path.name} of camera {camera} failed", error)
            self.session.frames[camera].frames = frame_list.records

    def frame_records(self) -> dict[int, list[FrameRecord]]:
        """The frames listed so far, camera -> records in index order (a copy)."""
        with self._lock:
            return {camera: frame_list.records for camera, frame_list in self._lists.items()}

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
        try:
            with self._lock:
                self._lists[item.camera].add(record)
        except OSError as error:
            self.unlisted += 1
            self._fail("updating the frame lists failed", error)
        self._written(item)

    @staticmethod
    def _write_image(path: Path, data: bytes) -> None:
        """Write one image file (a seam for tests of a failing disk)."""
        with path.open("wb") as handle:
            handle.write(data)

    def flush(self) -> None:
        """Make the frame lists durable and rewrite recording.xml."""
        try:
            for frame_list in self._lists.values():
                frame_list.sync()
            if self._report is not None:
                write_bytes_atomic(self.session.path / REPORT_FILE, self._report())
        except OSError as error:
            self._fail("updating the frame lists failed", error)

    def _fail(self, what: str, error: OSError) -> None:
        if self.failure is None:
            self.failure = (
                f"{self.session.path}: {what}: {describe_os_error(error)}; recording stopped, the frames "
                "listed before are kept"
            )


REPORT_FILE = "recording.xml"
"""The recording report in the session folder (not part of the contract; readers ignore it)."""
