"""Reading files a session names, safely: regular files only, with a size limit.

A session folder comes from elsewhere (a colleague, a download, a careless copy). A
name in it may be a FIFO (``open`` would wait forever for a writer), a device
(``/dev/zero`` reads until memory runs out) or a folder. :func:`read_regular_file`
opens without blocking, refuses anything but a regular file and never reads more than
its limit; callers turn :class:`FileReadError` into their own typed error.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

MAX_IMAGE_BYTES = 64 << 20
"""Largest image file read (a 640 x 480 frame is about 50 kB)."""


class FileReadError(Exception):
    """Why a file could not be read; ``missing`` where it does not exist.

    Not a :class:`~handle_app.core.errors.HandleError`: the caller names the file
    (``cam_2/000002.jpg``) and raises its own error with :attr:`problem`.
    """

    def __init__(self, problem: str, *, missing: bool = False) -> None:
        super().__init__(problem)
        self.problem = problem
        self.missing = missing


def file_kind(mode: int) -> str:
    """``a folder``, ``a FIFO (named pipe)``, ``a device``, ... for the type bits of ``mode``."""
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def open_regular_file(path: Path, *, limit: int, within: Path | None = None) -> tuple[int, int]:
    """Open the regular file ``path`` for reading without blocking: ``(fd, size)``.

    With ``within``, a ``path`` that is a symbolic link is opened only if it leads to
    a file inside the folder ``within`` (its folders are the caller's to check).

    Raises:
        FileReadError: missing, not a regular file, larger than ``limit`` bytes, a link
            out of ``within``, or unreadable (the descriptor is closed then).
    """
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    try:
        try:
            fd = os.open(path, flags | (os.O_NOFOLLOW if within is not None else 0))
        except OSError as exc:
            if within is None or exc.errno != errno.ELOOP:
                raise
            real, folder = os.path.realpath(path), os.path.realpath(within)
            if not real.startswith(folder.rstrip(os.sep) + os.sep):
                raise FileReadError(f"is a link to {real}, out of the session; copy the file in") from None
            fd = os.open(path, flags)
    except FileNotFoundError:
        raise FileReadError("is missing", missing=True) from None
    except IsADirectoryError:
        raise FileReadError("is a folder, not a file") from None
    except OSError as exc:
        raise FileReadError(f"cannot be read ({exc.strerror or exc})") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise FileReadError(f"is {file_kind(info.st_mode)}, not a regular file")
        if info.st_size > limit:
            raise FileReadError(f"is {info.st_size} bytes, more than the {limit} such a file may have")
    except BaseException:
        os.close(fd)
        raise
    return fd, info.st_size


def read_regular_file(path: Path, *, limit: int, within: Path | None = None) -> bytes:
    """The bytes of the regular file ``path`` (at most ``limit``; see :func:`open_regular_file`).

    Raises:
        FileReadError: as :func:`open_regular_file`, or it cannot be read.
    """
    fd, _size = open_regular_file(path, limit=limit, within=within)
    try:
        chunks: list[bytes] = []
        size = 0
        while chunk := os.read(fd, min(1 << 20, limit + 1 - size)):
            chunks.append(chunk)
            size += len(chunk)
            if size > limit:
                raise FileReadError(f"grew past {limit} bytes while it was read")
        return b"".join(chunks)
    except OSError as exc:
        raise FileReadError(f"cannot be read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)


def read_head_and_tail(path: Path, *, limit: int, head: int, tail: int) -> tuple[bytes, bytes, int]:
    """The first ``head`` and last ``tail`` bytes of a regular file, and its size (cheap: two
    reads, whatever the file's size).

    Raises:
        FileReadError: as :func:`open_regular_file`, or it cannot be read.
    """
    fd, size = open_regular_file(path, limit=limit)
    try:
        first = os.pread(fd, head, 0)
        last = os.pread(fd, tail, max(size - tail, 0))
    except OSError as exc:
        raise FileReadError(f"cannot be read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    return first, last, size
