"""Worker processes for the core's parallel stages.

Pools use the ``forkserver`` start method: ``fork`` (Linux's default before Python
3.14) copies a process that may hold other threads' locks (the recorder's threads,
Qt's, a test runner's) and can deadlock the child; ``forkserver`` starts workers from
a clean single-threaded server and is still quick after the first start.
"""

from __future__ import annotations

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
