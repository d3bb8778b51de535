"""How the process's memory allocator is set: glibc's ``mallopt`` (no other import, so the GUI
calls it at start-up without loading :mod:`multiprocessing`)."""

from __future__ import annotations

import ctypes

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
