"""Regions of interest: the parts of an image where markers can be (speed, not accuracy).

Full-image median, HSV conversion and thresholding per colour cost ~3 ms on a
640 x 480 image; the markers cover a few percent of it. A pixel can end up in a
colour's final mask only if, after the medians, its value V is at least the lowest
value bound ``v_min`` of all colours; the median of a set is at most its maximum, so
some raw pixel within the medians' reach then has a channel >= ``v_min`` (V is the
largest channel). The closing adds pixels only within its dilation's reach of that.
So every final foreground pixel lies within ``reach = median reach + closing
dilation reach`` of a raw "bright" pixel (max channel >= v_min), and its mask value
depends only on raw pixels within ``dependency = median reach + 2 * closing reach``.
Boxes that hold every bright pixel grown by ``reach + dependency``, merged until
disjoint, therefore give exactly the full-image result, each region whole in one box
(``test_roi`` checks this on synthetic images). Boxes come from 8 x 8 pixel blocks
that hold a bright pixel (:func:`bright_blocks`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

BLOCK_PX = 8
"""Side of the blocks in which bright pixels are gathered."""
MERGE_SLACK_PX = 6000
"""Two boxes are merged when their union is at most this many pixels larger than the
two boxes: per-box overhead (the OpenCV calls per colour) costs about as much as
processing that many more pixels."""


@dataclass(frozen=True)
class Box:
    """A pixel rectangle ``[x0, x1) x [y0, y1)``."""

    x0: int
    y0: int
    x1: int
    y1: int

    @property
    def area(self) -> int:
        """Pixels inside."""
        return (self.x1 - self.x0) * (self.y1 - self.y0)

    def union(self, other: Box) -> Box:
        """The smallest box holding both."""
        return Box(
            min(self.x0, other.x0), min(self.y0, other.y0), max(self.x1, other.x1), max(self.y1, other.y1)
        )

    def overlaps(self, other: Box) -> bool:
        """True where the two share a pixel."""
        return self.x0 < other.x1 and other.x0 < self.x1 and self.y0 < other.y1 and other.y0 < self.y1

    def slices(self) -> tuple[slice, slice]:
        """(rows, columns) of the box."""
        return slice(self.y0, self.y1), slice(self.x0, self.x1)


def bright_mask(image: np.ndarray, v_min: int) -> np.ndarray:
    """(H, W) uint8, 255 where the (H, W, 3) uint8 image's largest channel is >= ``v_min``."""
    if v_min <= 0:
        return np.full(image.shape[:2], 255, dtype=np.uint8)
    if v_min > 255:
        return np.zeros(image.shape[:2], dtype=np.uint8)
    dark = cv2.inRange(image, (0, 0, 0), (v_min - 1, v_min - 1, v_min - 1))
    return cv2.bitwise_not(dark)


def bright_blocks(image: np.ndarray, v_min: int) -> np.ndarray:
    """(rows, cols) bool: which ``BLOCK_PX`` blocks of the (H, W, 3) uint8 image hold a
    bright pixel (a channel >= ``v_min``), blocks past the image's edge padded dark.

    The same as block means of :func:`bright_mask` being nonzero, at a fraction of the
    cost: a pixel is bright when any of its three bytes is, so a block is bright when the
    largest of its ``BLOCK_PX`` rows' bytes (a maximum over rows, vectorised) at some
    byte position of the block's ``3 * BLOCK_PX`` is; those row maxima (an eighth of the
    image) are thresholded as one channel and read as 64-bit words, OR-ed per block.
    """
    height, width = image.shape[:2]
    rows, cols = math.ceil(height / BLOCK_PX), math.ceil(width / BLOCK_PX)
    if v_min <= 0 or v_min > 255:
        return np.full((rows, cols), v_min <= 0)
    padded = image
    if (rows * BLOCK_PX, cols * BLOCK_PX) != (height, width) or not image.flags.c_contiguous:
        padded = cv2.copyMakeBorder(
            np.ascontiguousarray(image),
            0,
            rows * BLOCK_PX - height,
            0,
            cols * BLOCK_PX - width,
            cv2.BORDER_CONSTANT,
            value=0,
        )
    if (3 * BLOCK_PX) % 8:  # a block row is not whole 64-bit words: block means of the mask
        means = cv2.resize(bright_mask(padded, v_min), (cols, rows), interpolation=cv2.INTER_AREA)
        return means > 0
    row_max = np.maximum.reduce(padded.reshape(rows, BLOCK_PX, cols * 3 * BLOCK_PX), axis=1)
    _, flags = cv2.threshold(row_max, v_min - 1, 255, cv2.THRESH_BINARY)
    per_block = flags.view(np.uint64).reshape(rows, cols, 3 * BLOCK_PX // 8)
    any_word = per_block[..., 0].copy()
    for k in range(1, per_block.shape[2]):  # OR over the words of a block row (a reduce
        np.bitwise_or(any_word, per_block[..., k], out=any_word)  # along 2 is 5x slower)
    return any_word != 0


def merge_boxes(boxes: list[Box], *, slack: int = MERGE_SLACK_PX) -> list[Box]:
    """Merge overlapping boxes, and boxes whose union costs at most ``slack`` more pixels, until none
    is left."""
    merged = list(boxes)
    changed = True
    while changed:
        changed = False
        for i in range(len(merged)):
            for j in range(i + 1, len(merged)):
                a, b = merged[i], merged[j]
                union = a.union(b)
                if a.overlaps(b) or union.area <= a.area + b.area + slack:
                    merged[i] = union
                    del merged[j]
                    changed = True
                    break
            if changed:
                break
    return merged


def regions_of_interest(
    image: np.ndarray, *, v_min: int, padding: int, slack: int = MERGE_SLACK_PX
) -> list[Box]:
    """Disjoint boxes holding every pixel within ``padding`` of a bright pixel (module doc).

    Args:
        image: (H, W, 3) uint8 BGR.
        v_min: lowest value (V) bound of all colours.
        padding: pixels by which the bright pixels are grown (reach + dependency).
    """
    height, width = image.shape[:2]
    blocks = bright_blocks(image, v_min)
    if not blocks.any():
        return []
    grow = math.ceil(padding / BLOCK_PX)
    blocks = blocks.astype(np.uint8)
    blocks = cv2.dilate(blocks, np.ones((2 * grow + 1, 2 * grow + 1), np.uint8))
    count, _, stats, _ = cv2.connectedComponentsWithStats(blocks, connectivity=8)
    boxes = []
    for x, y, w, h, _area in stats[1:count]:
        boxes.append(
            Box(
                int(x) * BLOCK_PX,
                int(y) * BLOCK_PX,
                min(width, int(x + w) * BLOCK_PX),
                min(height, int(y + h) * BLOCK_PX),
            )
        )
    return merge_boxes(boxes, slack=slack)
