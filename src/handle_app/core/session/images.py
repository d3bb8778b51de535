"""What a session's image files are, found cheaply: the JPEG frame header and the end marker.

``Session.check`` looks at every image of a session without decoding it: two small
reads per file (its head up to the frame header, its last bytes), so a 10,000-frame-set
session is checked in seconds. It tells an empty, truncated, PNG, greyscale or
wrong-size image from a usable one; the processing's decoder finds what only a full
decode can (corrupt entropy-coded data).
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path

from handle_app.core import files
from handle_app.core.errors import ImageError

MAX_IMAGE_BYTES = files.MAX_IMAGE_BYTES
HEAD_BYTES = 256 << 10
"""Bytes read for the frame header: past any EXIF block (at most 64 kB) and the tables."""
TAIL_BYTES = 64
FIRST_HEAD_BYTES = 4096
"""Bytes first read of each image by :class:`FolderImageReader`: past the tables of a plain
JFIF (the frame header lies some 200 bytes in); a file with more before it is read again."""
_SOF_MARKERS = frozenset({0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF})
_STANDALONE = frozenset({0x01, *range(0xD0, 0xD8)})
_SIGNATURES = {
    b"\x89PNG": "a PNG image",
    b"GIF8": "a GIF image",
    b"BM": "a BMP image",
    b"II*\x00": "a TIFF image",
}


@dataclass(frozen=True)
class ImageHeader:
    """A JPEG's frame header: ``width`` x ``height`` pixels, ``components`` 3 colour, 1 grey."""

    width: int
    height: int
    components: int

    @functools.cached_property
    def kind(self) -> str:
        """``640x480 colour JPEG``, for a listing."""
        colours = {3: "colour", 1: "greyscale"}.get(self.components, f"{self.components}-component")
        return f"{self.width}x{self.height} {colours} JPEG"


def parse_jpeg_header(head: bytes, tail: bytes, *, label: str) -> ImageHeader:
    """The frame header (SOFn) of the JPEG whose first bytes are ``head`` and last ``tail``
    (both may be the whole file).

    Raises:
        ImageError: the file is empty, not a JPEG, truncated (no end-of-image marker at
            its end) or holds no frame header.
    """
    _check_ends(head, tail, label=label)
    return _frame_header(head, label=label)[0]


def _check_ends(head: bytes, tail: bytes, *, label: str) -> None:
    """Refuse an empty file, one that is no JPEG, one cut short."""
    if not head:
        raise ImageError(f"{label}: image file is empty; the recording of this frame was lost")
    if not head.startswith(b"\xff\xd8"):
        kind = next((k for sig, k in _SIGNATURES.items() if head.startswith(sig)), "not a JPEG image")
        raise ImageError(f"{label}: is {kind}, not a JPEG (it does not start with the JPEG marker FFD8)")
    _check_end_marker(tail, label=label)


def _check_end_marker(tail: bytes, *, label: str) -> None:
    if not tail.rstrip(b"\x00").endswith(b"\xff\xd9"):
        raise ImageError(f"{label}: truncated JPEG (no end-of-image marker); the file was cut short")


def _frame_header(head: bytes, *, label: str) -> tuple[ImageHeader, int]:
    """The frame header in ``head`` (a JPEG's first bytes, past its start marker) and where
    its segment ends: the header depends on ``head[:end]`` alone.

    Raises:
        ImageError: ``head`` holds no frame header.
    """
    position = 2
    while position + 4 <= len(head):
        if head[position] != 0xFF:
            break
        marker = head[position + 1]
        if marker == 0xFF:  # fill byte
            position += 1
            continue
        if marker in _STANDALONE:
            position += 2
            continue
        if marker in (0xD9, 0xDA):
            break
        length = int.from_bytes(head[position + 2 : position + 4], "big")
        if marker in _SOF_MARKERS:
            end = position + 2 + length
            segment = head[position + 4 : end]
            if len(segment) < 6:
                break
            height = int.from_bytes(segment[1:3], "big")
            width = int.from_bytes(segment[3:5], "big")
            return ImageHeader(width=width, height=height, components=segment[5]), end
        if length < 2:
            break
        position += 2 + length
    raise ImageError(f"{label}: corrupt JPEG, it has no frame header (SOF) where one must be")


def check_image(header: ImageHeader, *, label: str, width: int, height: int) -> None:
    """Refuse an image that is not a ``width`` x ``height`` colour image.

    Raises:
        ImageError: its size or its number of colour components is wrong.
    """
    if (header.width, header.height) != (width, height):
        raise ImageError(
            f"{label}: image is {header.width}x{header.height} but the session records {width}x{height} "
            "for this camera; this frame set cannot use it"
        )
    if header.components != 3:
        kind = "greyscale" if header.components == 1 else f"{header.components}-component"
        raise ImageError(f"{label}: {kind} JPEG; the cameras record colour (3 components)")


def read_image_header(path: Path, *, label: str) -> ImageHeader:
    """The frame header of the JPEG file at ``path``, read cheaply (two small reads).

    Raises:
        ImageError: it is missing, not a regular file, unreadable, not a JPEG, truncated
            or without a frame header; the message names ``label``.
    """
    try:
        head, tail, _size = files.read_head_and_tail(
            path, limit=MAX_IMAGE_BYTES, head=HEAD_BYTES, tail=TAIL_BYTES
        )
    except files.FileReadError as problem:
        raise ImageError(f"{label}: image file {problem.problem}") from None
    return parse_jpeg_header(head, tail, label=label)


class FolderImageReader:
    """The JPEG headers of many images of one folder, read as cheaply as can be.

    What :func:`read_image_header` reads of each file, with the same answers, for the
    tens of thousands of images of a camera folder (``Session.image_census``): each
    name looked up in the open folder (not its whole path), symbolic links not
    followed but handed back (:meth:`header` returns None: the caller decides where
    they may lead), a small first read (:data:`FIRST_HEAD_BYTES`, then
    :data:`HEAD_BYTES` only where the frame header lies further in), and the frame
    header parsed once for every file whose bytes up to the end of it are the last
    parsed file's (a camera writes the same tables into every frame).

    Use as a context manager; :class:`OSError` where the folder cannot be opened.
    """

    def __init__(self, folder: Path) -> None:
        flags = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_CLOEXEC", 0)
        self._fd: int | None = os.open(folder, flags)
        self._prefix = b""
        self._header: ImageHeader | None = None
        self.opened = 0
        """How many files :meth:`header` has opened."""

    def __enter__(self) -> FolderImageReader:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the folder."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def header(self, name: str, *, label: str) -> ImageHeader | None:
        """The frame header of the image ``name`` (a plain file name) in the folder; None
        where it is a symbolic link (not followed).

        Raises:
            ImageError: as :func:`read_image_header`.
        """
        self.opened += 1
        read = self._read(name, FIRST_HEAD_BYTES, label=label)
        if read is None:
            return None
        head, tail, size = read
        if self._header is not None and head.startswith(self._prefix):
            _check_end_marker(tail, label=label)  # the same bytes: not empty, a JPEG
            return self._header
        _check_ends(head, tail, label=label)
        try:
            header, end = _frame_header(head, label=label)
        except ImageError:
            if len(head) >= size:
                raise
            # the frame header lies further in: read as far as read_image_header does (the
            # file may have changed since: every check again)
            read = self._read(name, HEAD_BYTES, label=label)
            if read is None:
                return None
            return parse_jpeg_header(read[0], read[1], label=label)
        self._prefix, self._header = head[:end], header
        return header

    def _read(self, name: str, head: int, *, label: str) -> tuple[bytes, bytes, int] | None:
        """The first ``head`` and last :data:`TAIL_BYTES` bytes of ``name`` and its size;
        None where it is a symbolic link."""
        if self._fd is None:
            raise ValueError("FolderImageReader: the folder is closed")
        try:
            return files.read_head_and_tail(
                name, limit=MAX_IMAGE_BYTES, head=head, tail=TAIL_BYTES, dir_fd=self._fd, follow_links=False
            )
        except files.FileReadError as problem:
            if problem.link:
                return None
            raise ImageError(f"{label}: image file {problem.problem}") from None
