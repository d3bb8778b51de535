"""Worker processes for the core's parallel stages.

Pools use the ``forkserver`` start method: ``fork`` (Linux's default before Python
3.14) copies a process that may hold other threads' locks (the recorder's threads,
Qt's, a test runner's) and can deadlock the child; ``forkserver`` starts workers from
a clean single-threaded server and is still quick after the first start.
"""

from __future__ import annotations

import ctypes
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from multiprocessing.context import BaseContext
from typing import Any

START_METHOD = "forkserver"


def process_context() -> BaseContext:
    """The multiprocessing context every core pool uses."""
    return multiprocessing.get_context(START_METHOD)


def process_pool(max_workers: int, **kwargs: Any) -> ProcessPoolExecutor:
    """A ProcessPoolExecutor of ``max_workers`` on :func:`process_context`."""
    return ProcessPoolExecutor(max_workers=max_workers, mp_context=process_context(), **kwargs)


M_TRIM_THRESHOLD = -1
M_MMAP_THRESHOLD = -3
HEAP_BLOCK_LIMIT = 64 << 20
"""Allocations up to this size come from the heap and are reused (:func:`reuse_freed_memory`)."""
HEAP_TRIM_LIMIT = 256 << 20
"""Free memory at the heap's top returned to the system only beyond this."""


def reuse_freed_memory() -> bool:
    """Make glibc reuse freed image-sized blocks instead of mapping fresh pages each time.

    A worker allocates and frees the same few arrays of about 1 MB for every image (the
    decoded frame, a thresholded copy). By default glibc serves each from a fresh
    ``mmap``, whose ~250 pages then fault in one by one on first touch: measured on the
    project's machines, decoding a 640 x 480 JPEG took 1.46 ms and thresholding the
    fresh image 0.30 ms, against 1.16 ms and 0.04 ms with the blocks reused. Call it
    once in a worker process; returns False where ``mallopt`` is not available (not
    glibc), which changes nothing but speed.
    """
    try:
        libc = ctypes.CDLL("libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mapped = bool(mallopt(M_MMAP_THRESHOLD, HEAP_BLOCK_LIMIT))
    return mapped and bool(mallopt(M_TRIM_THRESHOLD, HEAP_TRIM_LIMIT))
