"""One writer per session: ``SESSION/.handle-app.lock``, held with ``flock``.

The lock is the kernel's (``fcntl.flock`` on the lock file), so a run that is killed
(``kill -9``, a crash, a power cut) leaves no live lock: the kernel releases it with
the process. The file holds the holder's pid, host and what it does (``12 lab-pc
processed``), for the message another writer shows. A lock file without a live holder
is simply taken over.

Every writer of files processing reads or writes takes it: ``process`` and ``batch``
(output/), the GUI's calibration and threshold saves, ``measure-fixture`` (hand
dimensions) and ``record --repair`` (the cameras' data.xml).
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


def _busy(session: Path, fd: int) -> SessionBusyError:
    """The error naming the lock's holder (from the lock file's ``pid host doing…``)."""
    try:
        words = os.pread(fd, 200, 0).decode("utf-8", "replace").split()
    except OSError:
        words = []
    pid = int(words[0]) if words and words[0].isdigit() else None
    host = words[1] if len(words) >= 2 else None
    doing = " ".join(words[2:]) or "written"
    holder = f"pid {pid} on host {host}" if pid is not None and host else "another process"
    return SessionBusyError(
        f"{session.name}: being {doing} by {holder}; try again when it ends (nothing was changed)",
        pid=pid,
        host=host,
        doing=doing,
    )


def _open_lock(path: Path) -> int:
    try:
        return os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0), 0o644)
    except OSError as exc:
        raise SessionError(f"{path}: cannot lock the session for writing: {exc.strerror or exc}") from None


@contextmanager
def session_lock(session: Path, *, doing: str = "written") -> Iterator[None]:
    """Hold the session's writer lock for the ``with`` block; ``doing`` says what to another
    writer ("processed": "being processed by pid 12 on host lab-pc").

    Raises:
        SessionBusyError: another process holds it; nothing was changed.
        SessionError: the lock file cannot be made (a read-only session, say).
    """
    session = Path(session)
    path = session / LOCK_FILE
    while True:
        fd = _open_lock(path)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            error = _busy(session, fd)
            os.close(fd)
            raise error from None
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
        os.pwrite(fd, f"{os.getpid()} {socket.gethostname()} {' '.join(doing.split())}\n".encode(), 0)
        yield
    finally:
        with suppress(OSError):
            path.unlink(missing_ok=True)
        os.close(fd)
