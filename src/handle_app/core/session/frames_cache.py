"""A camera's ``data.xml`` frame list, remembered in the user's cache for the next open.

Parsing a 108,000-frame ``data.xml`` takes most of a second (each camera, every open:
the viewer, ``check`` and every export); its columns read back from a ``.npz`` take a
few hundredths. The cache (``$XDG_CACHE_HOME/handle-app/frame-lists``, one file per
``data.xml``, never in the session) holds a file's frames only as read from it, keyed
by the file's identity as the file system gives it (device, inode, size, modification
and status-change time: ``ctime``, which no tool sets back; a copied, replaced or
edited file is read again). Only files the recorder's plain form reads are kept
(:func:`~handle_app.core.session.frames.read_camera_frames`); a missing, unreadable or
foreign cache file is ignored and a cache that cannot be written keeps none.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import stat
import tempfile
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from handle_app.core.session.user_cache import user_cache_dir

VERSION = 1
NO_SEQUENCE = -1
"""The stored sequence of a frame without one."""
SETTLED_NS = 2_000_000_000
"""A file modified this recently is not remembered (:func:`store`)."""


def cache_dir() -> Path:
    """``$XDG_CACHE_HOME/handle-app/frame-lists`` (beside the image headers' cache)."""
    return user_cache_dir("frame-lists")


def identity(path: Path) -> np.ndarray | None:
    """(5,) int64: the device, inode, size, mtime_ns and ctime_ns of the regular file
    ``path`` (links followed, as the reader opens it); None for anything else."""
    try:
        info = os.stat(path)
    except OSError:
        return None
    if not stat.S_ISREG(info.st_mode):
        return None
    return np.array(
        [info.st_dev, info.st_ino, info.st_size, info.st_mtime_ns, info.st_ctime_ns], dtype=np.int64
    )


def _cache_file(path: Path) -> Path:
    return cache_dir() / f"{hashlib.sha256(os.path.realpath(path).encode()).hexdigest()[:24]}.npz"


@dataclass(frozen=True, eq=False)
class FrameColumns:
    """One ``data.xml``'s frames as columns.

    Attributes:
        camera: its ``<data camera>``. indices: (F,) int64, ascending. files: each frame's
            file, or None where each is the contract's ``NNNNNN.jpg`` of its index.
        timestamps: (F,) float64. sequences: (F,) int64, :data:`NO_SEQUENCE` for none.
    """

    camera: int
    indices: np.ndarray
    files: list[str] | None
    timestamps: np.ndarray
    sequences: np.ndarray


def load(path: Path, key: np.ndarray) -> FrameColumns | None:
    """What :func:`store` kept of ``path`` while its identity was ``key``; None where nothing is."""
    try:
        with _cache_file(path).open("rb") as file, np.load(file, allow_pickle=False) as data:
            if int(data["version"]) != VERSION or not np.array_equal(data["identity"], key):
                return None
            columns = FrameColumns(
                int(data["camera"]),
                data["indices"],
                data["files"].tolist() if "files" in data.files else None,
                data["timestamps"],
                data["sequences"],
            )
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile):
        return None
    indices, times, sequences = columns.indices, columns.timestamps, columns.sequences
    rows = len(indices)
    if (
        indices.dtype != np.int64
        or times.dtype != np.float64
        or sequences.dtype != np.int64
        or len(times) != rows
        or len(sequences) != rows
        or (columns.files is not None and len(columns.files) != rows)
        or np.any(np.diff(indices) <= 0)
        or np.any(np.diff(times) < 0)
        or (rows and times[0] < 0)
    ):
        return None
    return columns


def store(path: Path, key: np.ndarray, columns: FrameColumns) -> None:
    """Keep the frames read from ``path`` (of identity ``key``) for the next open; nothing
    where the cache cannot be written, or where the file was modified less than
    :data:`SETTLED_NS` ago (a change within the file system's timestamp granularity, a
    few milliseconds, would keep its identity: such a file is read again until it settles)."""
    if time.time_ns() - int(key[3]) < SETTLED_NS:
        return
    folder = cache_dir()
    arrays: dict[str, Any] = {
        "version": np.array(VERSION),
        "identity": key,
        "camera": np.array(columns.camera),
        "indices": columns.indices,
        "timestamps": columns.timestamps,
        "sequences": columns.sequences,
    }
    if columns.files is not None:
        arrays["files"] = np.array(columns.files, dtype=str)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(prefix=".frames-", suffix=".tmp", dir=folder)
        try:
            with os.fdopen(handle, "wb") as file:
                np.savez(file, **arrays)
            os.replace(temporary, _cache_file(path))
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(temporary)
            raise
    except OSError:
        return
