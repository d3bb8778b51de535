"""What a session's image files are, found cheaply: the JPEG frame header and the end marker.

``Session.check`` looks at every image of a session without decoding it: two small
reads per file (its head up to the frame header, its last bytes), so a 10,000-frame-set
session is checked in seconds. It tells an empty, truncated, PNG, greyscale or
wrong-size image from a usable one; the processing's decoder finds what only a full
decode can (corrupt entropy-coded data).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from handle_app.core import files
from handle_app.core.errors import ImageError

MAX_IMAGE_BYTES = files.MAX_IMAGE_BYTES
HEAD_BYTES = 256 << 10
"""Bytes read for the frame header: past any EXIF block (at most 64 kB) and the tables."""
TAIL_BYTES = 64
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

    @property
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
    if not head:
        raise ImageError(f"{label}: image file is empty; the recording of this frame was lost")
    if not head.startswith(b"\xff\xd8"):
        kind = next((k for sig, k in _SIGNATURES.items() if head.startswith(sig)), "not a JPEG image")
        raise ImageError(f"{label}: is {kind}, not a JPEG (it does not start with the JPEG marker FFD8)")
    if not tail.rstrip(b"\x00").endswith(b"\xff\xd9"):
        raise ImageError(f"{label}: truncated JPEG (no end-of-image marker); the file was cut short")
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
            segment = head[position + 4 : position + 2 + length]
            if len(segment) < 6:
                break
            height = int.from_bytes(segment[1:3], "big")
            width = int.from_bytes(segment[3:5], "big")
            return ImageHeader(width=width, height=height, components=segment[5])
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


def inspect_image(path: Path, *, label: str, width: int, height: int) -> ImageHeader:
    """Check the image file at ``path`` cheaply: a regular file, a complete colour JPEG of
    ``width`` x ``height`` pixels.

    Raises:
        ImageError: it is missing, unreadable or not such an image; the message names ``label``.
    """
    header = read_image_header(path, label=label)
    check_image(header, label=label, width=width, height=height)
    return header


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
