"""Worker processes for the core's parallel stages.

Pools use the ``forkserver`` start method: ``fork`` (Linux's default before Python
3.14) copies a process that may hold other threads' locks (the recorder's threads,
Qt's, a test runner's) and can deadlock the child; ``forkserver`` starts workers from
a clean single-threaded server and is still quick after the first start.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import forkserver
from multiprocessing.context import BaseContext
from typing import Any

START_METHOD = "forkserver"
PR_SET_PDEATHSIG = 1
PARENT_POLL_SECONDS = 1.0


FORKSERVER_PRELOAD: tuple[str, ...] = ("handle_app.core.pipeline.image_stage",)
"""Modules the forkserver imports once, before it forks the first worker: every worker
starts with them imported (numpy, OpenCV, the image and stereo stages) instead of
importing them itself, about 0.4 s of CPU per worker on the project's machines, paid
by each pool's start (a run's first results wait for it)."""


def process_context() -> BaseContext:
    """The multiprocessing context every core pool uses (its forkserver preloads
    :data:`FORKSERVER_PRELOAD`)."""
    context = multiprocessing.get_context(START_METHOD)
    context.set_forkserver_preload(list(FORKSERVER_PRELOAD))  # used when the server starts
    return context


def start_worker_server() -> None:
    """Start the forkserver now, if it is not running: it imports
    :data:`FORKSERVER_PRELOAD` in the background while this process does other work
    (a command opening and checking its session), so the first pool's workers start
    without waiting for those imports. Returns at once."""
    process_context()
    forkserver.ensure_running()


def process_pool(
    max_workers: int,
    *,
    initializer: Callable[..., object] | None = None,
    initargs: tuple[Any, ...] = (),
    **kwargs: Any,
) -> ProcessPoolExecutor:
    """A ProcessPoolExecutor of ``max_workers`` on :func:`process_context` whose workers end
    when this process ends, however it ends (:func:`die_with_parent`), then run
    ``initializer(*initargs)``."""
    return ProcessPoolExecutor(
        max_workers=max_workers,
        mp_context=process_context(),
        initializer=_start_worker,
        initargs=(os.getpid(), initializer, initargs),
        **kwargs,
    )


def _start_worker(parent: int, initializer: Callable[..., object] | None, initargs: tuple[Any, ...]) -> None:
    die_with_parent(parent)
    if initializer is not None:
        initializer(*initargs)


def die_with_parent(parent: int) -> None:
    """End this worker process when process ``parent`` (the one that made the pool) ends.

    A pool's workers are children of the forkserver; Linux's ``PR_SET_PDEATHSIG`` sends
    each worker SIGTERM when the forkserver ends. The forkserver ends only when every
    holder of its "alive" pipe has (the main process and the workers, which inherit it),
    so after a ``kill -9`` of the main process a daemon thread polling ``parent`` ends
    the worker, and with the last worker the forkserver. Where ``prctl`` is not
    available the thread alone does it.
    """
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        armed = libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) == 0
    except (OSError, AttributeError):
        armed = False
    if armed and not _alive(parent):  # it ended before the signal was armed
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), name="parent-watch", daemon=True).start()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _watch_parent(parent: int) -> None:
    while _alive(parent):
        time.sleep(PARENT_POLL_SECONDS)
    os._exit(1)
