"""What a camera's images are (``Session.image_census``): every JPEG header, read once, remembered.

A 30-minute session has 324,000 images; reading each one's header (an open, two small
reads) costs seconds even from the page cache, and minutes from a cold disk. So what
the header of each usable image says (its size and colour components; a complete
JPEG) is kept in the user's cache (``$XDG_CACHE_HOME/handle-app/image-headers``, one
file per camera folder: :func:`headers_cache_file`), never in the session, keyed by
the file's identity as the file system gives it: inode, size, modification and
status-change time (``ctime``, which no tool sets back). A check reads again only the images that
changed, appeared or were never read; every other costs one ``stat`` from the
folder's listing. A copied or unpacked session has new inodes and change times, so its
images are all read again whatever file it brought; unusable images are never
remembered (each check reads them again). The file is a cache: missing, unreadable or
of another version, it is rebuilt; a cache that cannot be written keeps none. A check
thus never writes into a session, and a read-only session is checked the same way.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import stat
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from handle_app.core import files
from handle_app.core.errors import ImageError, OutputTargetError
from handle_app.core.session.frames import FrameRecord
from handle_app.core.session.images import FolderImageReader, ImageHeader, check_image, read_image_header
from handle_app.core.session.paths import is_inside
from handle_app.core.session.user_cache import user_cache_dir
from handle_app.core.session.xmlio import write_bytes_atomic

FORMAT_VERSION = 1
MAX_HEADERS_BYTES = 256 << 20
"""Largest headers file read (a 108,000-frame camera's is about 5 MB)."""


@dataclass
class ImageCensus:
    """What one camera's images are (:meth:`Session.image_census`).

    Attributes:
        kinds: ``640x480 colour JPEG`` and the like -> how many images are one.
        unusable: each image that cannot be used, with why.
        read: how many image files were opened (the others' headers were remembered).
    """

    camera: int
    images: int = 0
    kinds: dict[str, int] = field(default_factory=dict)
    unusable: list[tuple[FrameRecord, str]] = field(default_factory=list)
    read: int = 0

    def summary(self) -> str:
        """``camera 1: 60 images: 60 640x480 colour JPEG`` (and how many are not usable)."""
        kinds = [
            f"{n} {kind}" for kind, n in sorted(self.kinds.items(), key=lambda item: (-item[1], item[0]))
        ]
        found = ", ".join(kinds) or "none readable"
        usable = f"; {len(self.unusable)} not usable" if self.unusable else ""
        return f"camera {self.camera}: {self.images} images: {found}{usable}"


@dataclass(frozen=True)
class CameraImages:
    """One camera's images to take the census of.

    Attributes:
        session: the session folder (images may not lead out of it).
        folder: the camera's image folder; folder_label its name in messages (``cam_2``).
        width, height: the size the session records for the camera.
    """

    camera: int
    session: Path
    folder: Path
    folder_label: str
    frames: list[FrameRecord]
    width: int
    height: int


def take_census(images: CameraImages, *, remember: bool = True) -> ImageCensus:
    """What ``images`` are, each image's header read or remembered (module doc).

    Args:
        remember: keep what was read in the user's cache for the next census.
    """
    frames = images.frames
    names = [frame.file for frame in frames]
    census = ImageCensus(images.camera, images=len(frames))
    stamps = _stamps(images.folder, names)
    known = _Remembered.load(images.folder)
    shapes = known.shapes_of(names, stamps) if known is not None else np.full((len(names), 3), -1)
    problems: list[tuple[int, str]] = []
    try:
        reader: FolderImageReader | None = FolderImageReader(images.folder)
    except OSError:
        reader = None
    try:
        for row in np.flatnonzero(shapes[:, 0] < 0).tolist():
            label = f"{images.folder_label}/{names[row]}"
            try:
                header = _read_header(images, frames[row], label, reader)
            except ImageError as error:
                problems.append((row, str(error).removeprefix(f"{label}: ")))
            else:
                shapes[row] = header.width, header.height, header.components
    finally:
        if reader is not None:
            census.read = reader.opened
            reader.close()
    valid = shapes[:, 0] >= 0
    codes = shapes[valid] @ np.array([1 << 40, 1 << 20, 1], dtype=np.int64)  # 16, 16, 8 bits each
    for code, count in zip(*(a.tolist() for a in np.unique(codes, return_counts=True)), strict=True):
        census.kinds[ImageHeader(code >> 40, (code >> 20) & 0xFFFFF, code & 0xFFFFF).kind] = count
    wrong = valid & np.any(shapes != (images.width, images.height, 3), axis=1)
    for row in np.flatnonzero(wrong).tolist():
        label = f"{images.folder_label}/{names[row]}"
        try:
            check_image(
                ImageHeader(*shapes[row].tolist()), label=label, width=images.width, height=images.height
            )
        except ImageError as error:
            problems.append((row, str(error).removeprefix(f"{label}: ")))
    census.unusable = [(frames[row], problem) for row, problem in sorted(problems)]
    if remember:
        keep = valid & (stamps[:, 0] >= 0)
        rows = np.flatnonzero(keep)
        seen = _Remembered([names[r] for r in rows.tolist()], stamps[keep], shapes[keep])
        if known is None or not seen.same(known):
            seen.save(images.folder)
    return census


def cache_dir() -> Path:
    """``$XDG_CACHE_HOME/handle-app/image-headers`` (``~/.cache/...`` by default)."""
    return user_cache_dir("image-headers")


def headers_cache_file(folder: Path) -> Path:
    """The cache file of the camera folder ``folder``: named after its device, inode and real
    path, so a folder moved, copied or replaced by another of the same name starts afresh."""
    try:
        info = folder.stat()
        identity = f"{info.st_dev}:{info.st_ino}:{os.path.realpath(folder)}"
    except OSError:
        identity = f"?:{os.path.realpath(folder)}"
    return cache_dir() / f"{hashlib.sha256(identity.encode()).hexdigest()[:24]}.npz"


def _stamps(folder: Path, names: list[str]) -> np.ndarray:
    """(F, 4) int64: each plain regular file's (inode, size, mtime_ns, ctime_ns); -1 rows for
    a name with a folder in it, a link, anything else or nothing (those are read each time)."""
    unknown = (-1, -1, -1, -1)
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError:
        return np.full((len(names), 4), -1, dtype=np.int64)
    stamps: list[tuple[int, int, int, int]] = []
    try:
        for name in names:
            try:
                info = os.stat(name, dir_fd=fd, follow_symlinks=False)
            except (OSError, ValueError):
                stamps.append(unknown)
                continue
            plain = stat.S_ISREG(info.st_mode) and "/" not in name
            stamps.append(
                (info.st_ino, info.st_size, info.st_mtime_ns, info.st_ctime_ns) if plain else unknown
            )
    finally:
        os.close(fd)
    return np.array(stamps, dtype=np.int64).reshape(-1, 4)


def _read_header(
    images: CameraImages, frame: FrameRecord, label: str, reader: FolderImageReader | None
) -> ImageHeader:
    """The header of ``frame``'s image, read.

    Raises:
        ImageError: the image is missing, no regular file, a link out of the session or
            not a usable JPEG.
    """
    if reader is not None and "/" not in frame.file:
        header = reader.header(frame.file, label=label)
        if header is not None:
            return header
    return _header_inside(images, frame, label)


def _header_inside(images: CameraImages, frame: FrameRecord, label: str) -> ImageHeader:
    """The header of ``frame``'s image, once it is known to lie in the session.

    Raises:
        ImageError: it is a link out of the session, or as :func:`read_image_header`.
    """
    path = images.folder / frame.file
    if not is_inside(images.session, path):
        raise ImageError(f"{label}: is a link out of the session; copy the image in instead")
    return read_image_header(path, label=label)


@dataclass(eq=False)
class _Remembered:
    """The headers file's rows: (R,) names, (R, 4) stamps (inode, size, mtime_ns, ctime_ns), (R, 3) int64
    width, height, components."""

    names: list[str]
    stamps: np.ndarray
    shapes: np.ndarray

    def shapes_of(self, names: list[str], stamps: np.ndarray) -> np.ndarray:
        """(F, 3): the remembered shape of each of ``names`` whose (F, 4) ``stamps`` are the
        remembered ones, -1 rows for the others."""
        shapes = np.full((len(names), 3), -1, dtype=np.int64)
        if names == self.names:
            rows = np.arange(len(names))
            present = np.ones(len(names), dtype=bool)
        else:
            position = {name: row for row, name in enumerate(self.names)}
            rows = np.array([position.get(name, -1) for name in names], dtype=np.int64)
            present = rows >= 0
            rows = np.where(present, rows, 0)
        if not len(self.names):
            return shapes
        same = present & (stamps[:, 0] >= 0) & np.all(self.stamps[rows] == stamps, axis=1)
        shapes[same] = self.shapes[rows[same]]
        return shapes

    def same(self, other: _Remembered) -> bool:
        """The same rows as ``other``."""
        return (
            self.names == other.names
            and np.array_equal(self.stamps, other.stamps)
            and np.array_equal(self.shapes, other.shapes)
        )

    @classmethod
    def load(cls, folder: Path) -> _Remembered | None:
        """The headers remembered for the camera folder ``folder``; None where there are none
        or the cache file is unusable."""
        path = headers_cache_file(folder)
        try:
            data = files.read_regular_file(path, limit=MAX_HEADERS_BYTES, within=path.parent)
            with np.load(io.BytesIO(data), allow_pickle=False) as stored:
                if int(stored["version"]) != FORMAT_VERSION:
                    return None
                names = [str(name) for name in stored["names"].tolist()]
                stamps = np.asarray(stored["stamps"], dtype=np.int64)
                shapes = np.asarray(stored["shapes"], dtype=np.int64)
        except (files.FileReadError, OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile):
            return None
        if stamps.shape != (len(names), 4) or shapes.shape != (len(names), 3):
            return None
        return cls(names, stamps, shapes)

    def save(self, folder: Path) -> None:
        """Remember the rows for the camera folder ``folder`` (atomically; nothing where the
        cache cannot be written)."""
        buffer = io.BytesIO()
        np.savez(
            buffer,
            version=np.array(FORMAT_VERSION),
            names=np.array(self.names, dtype=np.str_),
            stamps=self.stamps,
            shapes=self.shapes,
        )
        path = headers_cache_file(folder)
        with contextlib.suppress(OutputTargetError, OSError):
            path.parent.mkdir(parents=True, exist_ok=True)
            write_bytes_atomic(path, buffer.getvalue())
