"""Warping tables that rectify a pair's recorded images for display, at full or reduced size.

The pipeline rectifies centroids, not images (:mod:`~handle_app.core.stereo.rectification`);
the viewer shows the rectified images, warped with ``cv2.remap`` through tables made
once per camera and size with ``cv2.initUndistortRectifyMap``.

Reduced images: a JPEG decoded at ``1 / s`` of its size (libjpeg's DCT scaling,
``cv2.IMREAD_REDUCED_COLOR_2`` for ``s = 2``) has pixel ``j`` covering the full-size
pixels ``s j ... s j + s - 1``, so a full-size pixel coordinate ``u`` (OpenCV: pixel
centres at integers) is ``s u_r + (s - 1) / 2``. The camera matrices of the reduced
images are ``A K`` and ``A P`` with ``A = [[1/s, 0, -(s-1)/(2s)], [0, 1/s, -(s-1)/(2s)],
[0, 0, 1]]``; the lens distortion acts on normalised coordinates and stays as it is.
A reduced rectified image covers the same extent as the full-size one, so points
projected into the full-size rectified image land on it through the same ``u`` mapping.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from handle_app.core.errors import ImageError
from handle_app.core.stereo.rectification import PairGeometry, Side

REDUCTIONS = (1, 2, 4, 8)
"""Sizes OpenCV's JPEG decoder can reduce to: 1 / s of the recorded size."""


def reduction_matrix(reduction: int) -> np.ndarray:
    """(3, 3) ``A`` taking full-size pixel coordinates to those of a ``1 / reduction`` image.

    Raises:
        ValueError: ``reduction`` is not one of :data:`REDUCTIONS`.
    """
    if reduction not in REDUCTIONS:
        raise ValueError(f"reduction {reduction}: images can be reduced by {', '.join(map(str, REDUCTIONS))}")
    s = float(reduction)
    offset = -(s - 1.0) / (2.0 * s)
    return np.array([[1.0 / s, 0.0, offset], [0.0, 1.0 / s, offset], [0.0, 0.0, 1.0]])


def reduced_size(size: tuple[int, int], reduction: int) -> tuple[int, int]:
    """(width, height) of a ``(width, height)`` image decoded at ``1 / reduction`` (rounded up)."""
    width, height = size
    return math.ceil(width / reduction), math.ceil(height / reduction)


@dataclass(frozen=True, eq=False)
class RectificationMaps:
    """``cv2.remap`` tables from one camera's recorded image to its rectified image.

    Attributes:
        pair: 1 or 2. side: which camera of the pair.
        reduction: the images (recorded and rectified) are ``1 / reduction`` of the
            calibrated size.
        size: (width, height) of those images.
        map1, map2: ``CV_16SC2`` (H, W, 2) int16 and its (H, W) uint16 fraction table.
    """

    pair: int
    side: Side
    reduction: int
    size: tuple[int, int]
    map1: np.ndarray
    map2: np.ndarray

    @classmethod
    def from_geometry(cls, geometry: PairGeometry, side: Side, *, reduction: int = 1) -> RectificationMaps:
        """The tables of ``side``'s camera of the rectified pair ``geometry``.

        Raises:
            ValueError: ``reduction`` is not one of :data:`REDUCTIONS`.
        """
        A = reduction_matrix(reduction)
        c = geometry.calibration
        K, D, R, P = (
            (c.K_left, c.D_left, geometry.R1, geometry.P1)
            if side is Side.LEFT
            else (c.K_right, c.D_right, geometry.R2, geometry.P2)
        )
        size = reduced_size(geometry.image_size, reduction)
        map1, map2 = cv2.initUndistortRectifyMap(A @ K, D, R, A @ P[:, :3], size, cv2.CV_16SC2)
        return cls(geometry.pair, side, reduction, size, map1, map2)

    def apply(self, image: np.ndarray, *, label: str = "image") -> np.ndarray:
        """(H, W[, C]) recorded image to its rectified image (same shape), bilinear.

        Raises:
            ImageError: the image is not of :attr:`size` (``label`` names it).
        """
        width, height = self.size
        if image.shape[:2] != (height, width):
            raise ImageError(
                f"{label}: the image is {image.shape[1]}x{image.shape[0]} pixels but pair {self.pair}'s "
                f"rectification at 1/{self.reduction} size expects {width}x{height}; "
                "was the session recorded at the calibrated resolution?"
            )
        return cv2.remap(image, self.map1, self.map2, cv2.INTER_LINEAR)
