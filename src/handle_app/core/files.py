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
    """Why a file could not be read; ``missing`` where it does not exist, ``link`` where it
    is a symbolic link that was not to be followed.

    Not a :class:`~handle_app.core.errors.HandleError`: the caller names the file
    (``cam_2/000002.jpg``) and raises its own error with :attr:`problem`.
    """

    def __init__(self, problem: str, *, missing: bool = False, link: bool = False) -> None:
        super().__init__(problem)
        self.problem = problem
        self.missing = missing
        self.link = link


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


def open_regular_file(
    path: Path | str,
    *,
    limit: int,
    within: Path | None = None,
    dir_fd: int | None = None,
    follow_links: bool = True,
) -> tuple[int, int]:
    """Open the regular file ``path`` for reading without blocking: ``(fd, size)``.

    With ``within``, a ``path`` that is a symbolic link is opened only if it leads to
    a file inside the folder ``within`` (its folders are the caller's to check).
    Without ``follow_links`` a ``path`` that is a symbolic link is not opened at all
    (:attr:`FileReadError.link`), for the caller to look where it leads. With
    ``dir_fd``, ``path`` is relative to that open folder (one name looked up, not a
    whole path: cheaper for many files of one folder).

    Raises:
        FileReadError: missing, not a regular file, larger than ``limit`` bytes, a link
            out of ``within`` (or any link, without ``follow_links``), or unreadable (the
            descriptor is closed then).
    """
    if within is not None and dir_fd is not None:
        raise ValueError("open_regular_file: within= resolves path from the working folder, not dir_fd")
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    no_follow = within is not None or not follow_links
    try:
        try:
            fd = os.open(path, flags | (os.O_NOFOLLOW if no_follow else 0), dir_fd=dir_fd)
        except OSError as exc:
            if not no_follow or exc.errno != errno.ELOOP:
                raise
            if within is None:
                raise FileReadError("is a symbolic link", link=True) from None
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


def read_head_and_tail(
    path: Path | str,
    *,
    limit: int,
    head: int,
    tail: int,
    dir_fd: int | None = None,
    follow_links: bool = True,
) -> tuple[bytes, bytes, int]:
    """The first ``head`` and last ``tail`` bytes of a regular file, and its size (cheap: two
    reads, whatever the file's size; one where the head is the whole file).

    Raises:
        FileReadError: as :func:`open_regular_file` (``dir_fd``, ``follow_links`` as
            there), or it cannot be read.
    """
    fd, size = open_regular_file(path, limit=limit, dir_fd=dir_fd, follow_links=follow_links)
    try:
        first = os.pread(fd, head, 0)
        last = (
            first[max(size - tail, 0) : size]
            if len(first) >= size
            else os.pread(fd, tail, max(size - tail, 0))
        )
    except OSError as exc:
        raise FileReadError(f"cannot be read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    return first, last, size
