"""Images in: JPEG files of a recorded session and YUYV frames of a live camera.

Every function returns OpenCV's BGR channel order, (H, W, 3) uint8. ``label`` names the
image in error messages (for example ``"cam_2/000002.jpg"``).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import simplejpeg

from handle_app.core import files
from handle_app.core.errors import ImageError

_SOI = b"\xff\xd8"
_EOI = b"\xff\xd9"


REDUCTIONS = (1, 2, 4, 8)
"""Sizes a JPEG decodes to directly (libjpeg's DCT scaling): 1 / reduction of the image."""


def decode_jpeg(data: bytes, *, label: str, reduction: int = 1) -> np.ndarray:
    """Decode JPEG ``data`` to a (H, W, 3) uint8 BGR image.

    ``reduction`` 2, 4 or 8 decodes at that fraction of the size, sides rounded up (for
    display: several times faster than decoding in full and resizing).

    simplejpeg (libjpeg-turbo, the accurate integer IDCT and fancy upsampling: the
    same pixels as ``cv2.imdecode``) decodes a 640 x 480 frame in about 60 % of
    ``cv2.imdecode``'s time on this project's machines.

    Raises:
        ImageError: ``data`` is empty, not a JPEG image, truncated (no end-of-image
            marker FFD9 at its end) or cannot be decoded.
    """
    if not data:
        raise ImageError(f"{label}: image file is empty; the recording of this frame was lost")
    if not data.startswith(_SOI):
        raise ImageError(f"{label}: not a JPEG image (it does not start with the JPEG marker FFD8)")
    if not data.rstrip(b"\x00").endswith(_EOI):
        raise ImageError(f"{label}: truncated JPEG (no end-of-image marker); the file was cut short")
    if reduction not in REDUCTIONS:
        raise ValueError(f"decode_jpeg: reduction must be one of {REDUCTIONS}, is {reduction}")
    try:
        if reduction == 1:
            image = simplejpeg.decode_jpeg(data, colorspace="BGR")
        else:  # the smallest DCT scale that keeps 1 / reduction of each side
            height, width, _colorspace, _subsampling = simplejpeg.decode_jpeg_header(data)
            image = simplejpeg.decode_jpeg(
                data,
                colorspace="BGR",
                min_height=-(-height // reduction),
                min_width=-(-width // reduction),
            )
    except ValueError:
        raise ImageError(f"{label}: corrupt JPEG, it cannot be decoded") from None
    if image.ndim != 3 or image.shape[2] != 3:
        raise ImageError(f"{label}: corrupt JPEG, it cannot be decoded")
    return image


def read_image(path: Path, *, label: str, reduction: int = 1) -> np.ndarray:
    """Read and decode the JPEG file at ``path`` (see :func:`decode_jpeg`).

    Raises:
        ImageError: :func:`read_image_bytes` or :func:`decode_jpeg` fails.
    """
    return decode_jpeg(read_image_bytes(path, label=label), label=label, reduction=reduction)


def read_image_bytes(path: Path, *, label: str, within: Path | None = None) -> bytes:
    """The bytes of the image file at ``path``: a regular file of at most
    :data:`~handle_app.core.files.MAX_IMAGE_BYTES` (a FIFO never hangs, a device never fills
    the memory); with ``within`` (the session folder), never through a link out of it.

    Raises:
        ImageError: the file is missing, not a regular file, too large or unreadable.
    """
    try:
        return files.read_regular_file(Path(path), limit=files.MAX_IMAGE_BYTES, within=within)
    except files.FileReadError as problem:
        raise ImageError(f"{label}: image file {problem.problem}") from None


def yuyv_to_bgr(frame: np.ndarray, *, label: str = "YUYV frame") -> np.ndarray:
    """Packed YUYV (H, 2 W) uint8 (``Y0 U Y1 V`` per pixel pair) to (H, W, 3) uint8 BGR.

    OpenCV's BT.601 conversion (``COLOR_YUV2BGR_YUY2``), the studio-range equations of
    thesis eq. 2.5 up to rounding (within 2 levels).

    Raises:
        ImageError: ``frame`` is not (H, 2 W) uint8 with an even W.
    """
    packed = np.asarray(frame)
    if packed.ndim != 2 or packed.dtype != np.uint8 or packed.shape[1] % 4 or packed.size == 0:
        raise ImageError(
            f"{label}: expected an (H, 2 W) uint8 YUYV frame with even W, got {packed.dtype} {packed.shape}"
        )
    height, width2 = packed.shape
    pairs = np.ascontiguousarray(packed).reshape(height, width2 // 2, 2)
    return cv2.cvtColor(pairs, cv2.COLOR_YUV2BGR_YUY2)
