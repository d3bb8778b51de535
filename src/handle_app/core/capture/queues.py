"""A bounded queue that remembers how full it has been."""

from __future__ import annotations

import queue
import threading
from typing import Generic, TypeVar

from handle_app.core.capture.stats import QueueStats

T = TypeVar("T")


class EndMarker:
    """The item that tells one consumer of a queue to end."""

    def __repr__(self) -> str:
        return "END"


END = EndMarker()


class BoundedQueue(Generic[T]):
    """A FIFO of at most ``capacity`` items, with its high-water mark (thread-safe)."""

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f"a queue needs room for at least one item, not {capacity}")
        self.capacity = capacity
        self._queue: queue.Queue[T] = queue.Queue(maxsize=capacity)
        self._lock = threading.Lock()
        self._high_water = 0

    def _mark(self) -> None:
        with self._lock:
            self._high_water = max(self._high_water, self._queue.qsize())

    def offer(self, item: T) -> bool:
        """Put ``item`` if there is room; False (nothing put) if the queue is full."""
        try:
            self._queue.put_nowait(item)
        except queue.Full:
            return False
        self._mark()
        return True

    def put(self, item: T, timeout: float) -> bool:
        """Put ``item``, waiting at most ``timeout`` s for room; False if there was none."""
        try:
            self._queue.put(item, timeout=timeout)
        except queue.Full:
            return False
        self._mark()
        return True

    def put_always(self, item: T) -> None:
        """Put ``item`` even beyond the capacity (for an end-of-stream marker)."""
        with self._queue.mutex:
            self._queue.queue.append(item)
            self._queue.unfinished_tasks += 1
            self._queue.not_empty.notify()

    def get(self, timeout: float) -> T | None:
        """The next item, or None after ``timeout`` s without one."""
        try:
            return self._queue.get(timeout=timeout)
        except queue.Empty:
            return None

    def stats(self) -> QueueStats:
        """Depth, high-water mark and capacity now."""
        return QueueStats(self._queue.qsize(), self._high_water, self.capacity)
