"""One writer per session: ``SESSION/.handle-app.lock``, held with ``flock``.

The lock is the kernel's (``fcntl.flock`` on the lock file), so a run that is killed
(``kill -9``, a crash, a power cut) leaves no live lock: the kernel releases it with
the process. The file holds the holder's pid and host, for the message another run
shows. A lock file without a live holder is simply taken over.
"""

from __future__ import annotations

import fcntl
import os
import socket
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

from handle_app.core.errors import SessionBusyError, SessionError

LOCK_FILE = ".handle-app.lock"


def _holder(fd: int) -> str:
    try:
        text = os.pread(fd, 200, 0).decode("utf-8", "replace").split()
    except OSError:
        text = []
    return f"process {text[0]} on {text[1]}" if len(text) >= 2 else "another process"


def _open_lock(path: Path) -> int:
    try:
        return os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0), 0o644)
    except OSError as exc:
        raise SessionError(f"{path}: cannot lock the session for writing: {exc.strerror or exc}") from None


@contextmanager
def session_lock(session: Path, *, what: str = "write") -> Iterator[None]:
    """Hold the session's writer lock for the ``with`` block.

    Raises:
        SessionBusyError: another process holds it; nothing was changed.
        SessionError: the lock file cannot be made (a read-only session, say).
    """
    path = Path(session) / LOCK_FILE
    while True:
        fd = _open_lock(path)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise SessionBusyError(
                f"{Path(session).name}: {holder} is writing this session; wait until it ends, "
                f"then {what} again (nothing was changed)"
            ) from None
        # The holder before us may have removed the file after we opened it: then the
        # lock is on a file nobody else can see; open the current one again.
        try:
            same = os.stat(path, follow_symlinks=False).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()} {socket.gethostname()}\n".encode(), 0)
        yield
    finally:
        with suppress(OSError):
            path.unlink(missing_ok=True)
        os.close(fd)
