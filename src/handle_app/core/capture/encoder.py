"""JPEG encoding of recorded frames: a pool of threads (OpenCV releases the GIL).

Each job is one camera's frame of one frame set, YUYV (H, 2 W); an encoder converts it
to BGR (``cv2.COLOR_YUV2BGR_YUY2``, BT.601 studio range like the camera's encoding),
encodes it as JPEG and hands it to the writer's queue, waiting for room there: when the
disk is slow the encoders wait, their own queue fills, and the capture threads discard
frames by policy rather than grow memory.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from handle_app.core.capture.queues import END, BoundedQueue, EndMarker
from handle_app.core.capture.source import Frame
from handle_app.core.errors import CaptureError

JPEG_QUALITY = 90
"""JPEG quality of recorded frames (the synthetic sessions' default too)."""

_POLL = 0.25  # seconds a blocked thread waits before checking whether it should stop


def one_opencv_thread() -> None:
    """Turn OpenCV's own thread pool off in this process (``cv2.setNumThreads(1)``).

    The encoders are threads of their own; OpenCV's pool would split each small conversion
    across the cores again and its idle workers wait actively, on two cores a VGA YUYV-to-BGR
    conversion cost 1.6 ms of CPU with it and 0.44 ms without (the recording alone: 0.51 ->
    0.40 cores at 3 x 60 fps). It is a setting of the whole process: the live views' conversions
    and everything else OpenCV does here run on the calling thread too.
    """
    cv2.setNumThreads(1)


@dataclass(frozen=True, slots=True, eq=False)
class EncodeJob:
    """A frame to encode: camera ``camera``'s frame of frame set ``index``."""

    camera: int
    index: int
    frame: Frame


@dataclass(frozen=True, slots=True, eq=False)
class EncodedFrame:
    """An encoded frame for the writer."""

    camera: int
    index: int
    timestamp: float
    sequence: int
    jpeg: bytes


def yuyv_to_bgr(data: np.ndarray) -> np.ndarray:
    """Packed YUYV (H, 2 W) uint8 to BGR (H, W, 3) uint8 (OpenCV, BT.601 studio range)."""
    height, width2 = data.shape
    return cv2.cvtColor(np.asarray(data).reshape(height, width2 // 2, 2), cv2.COLOR_YUV2BGR_YUY2)


def encode_yuyv_jpeg(data: np.ndarray, quality: int = JPEG_QUALITY) -> bytes:
    """JPEG bytes of a YUYV (H, 2 W) frame.

    Raises:
        CaptureError: OpenCV could not encode it.
    """
    ok, encoded = cv2.imencode(".jpg", yuyv_to_bgr(data), [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise CaptureError(f"OpenCV could not encode a {data.shape} frame as JPEG")
    return encoded.tobytes()


class EncoderPool:
    """``workers`` threads: :class:`EncodeJob` from ``jobs``, :class:`EncodedFrame` onto ``out``.

    Args:
        jobs: the queue the capture threads fill; :data:`END` ends one worker.
        out: the writer's queue.
        lost: called with each job that left the pool without reaching ``out``.
        workers: encoder threads.
        quality: JPEG quality.
    """

    def __init__(
        self,
        jobs: BoundedQueue[EncodeJob | EndMarker],
        out: BoundedQueue[EncodedFrame | EndMarker],
        *,
        lost: Callable[[EncodeJob], None],
        workers: int = 2,
        quality: int = JPEG_QUALITY,
    ) -> None:
        if workers < 1:
            raise ValueError(f"an encoder pool needs at least one worker, not {workers}")
        self.jobs = jobs
        self.out = out
        self.quality = quality
        self._lost = lost
        self._abort = threading.Event()
        self.error: str | None = None
        self._threads = [
            threading.Thread(target=self._run, name=f"jpeg-encoder-{n}", daemon=True) for n in range(workers)
        ]

    def start(self) -> None:
        """Start the workers."""
        for thread in self._threads:
            thread.start()

    def _run(self) -> None:
        while True:
            job = self.jobs.get(timeout=_POLL)
            if job is None:
                if self._abort.is_set():
                    return
                continue  # a timeout
            if isinstance(job, EndMarker):
                return
            delivered = False
            try:
                if not self._abort.is_set():
                    encoded = EncodedFrame(
                        job.camera,
                        job.index,
                        job.frame.timestamp,
                        job.frame.sequence,
                        encode_yuyv_jpeg(job.frame.data, self.quality),
                    )
                    while not self._abort.is_set():
                        if self.out.put(encoded, timeout=_POLL):
                            delivered = True
                            break
            except CaptureError as error:
                self.error = str(error)
            finally:
                if not delivered:
                    self._lost(job)

    def finish(self, timeout: float) -> bool:
        """Encode what is queued, then stop the workers; False if they did not end in time."""
        for _ in self._threads:
            self.jobs.put_always(END)
        return self._join(timeout)

    def abort(self, timeout: float) -> bool:
        """Stop at once, dropping queued jobs; False if the workers did not end in time."""
        self._abort.set()
        for _ in self._threads:
            self.jobs.put_always(END)
        return self._join(timeout)

    def _join(self, timeout: float) -> bool:
        for thread in self._threads:
            thread.join(timeout)
        return not any(t.is_alive() for t in self._threads)
