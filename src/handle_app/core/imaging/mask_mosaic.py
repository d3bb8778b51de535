"""The colours' masks of one region of interest laid side by side, measured in one pass (speed).

Each colour's regions are measured the same way, and most of the cost of measuring them
is per call, not per pixel. So the part of every colour's mask that holds foreground
(its bounding box grown by a one-pixel ring) is copied into one canvas, tiles side by
side with empty columns between them, together with the same windows of the unclosed
mask, of the V channel and of each colour's own coverage signal;
:func:`~handle_app.core.imaging.region_table.region_table` then measures every region of
every colour at once. The empty columns keep regions of different tiles apart: no
contour, closing ring or coverage ring crosses them.
"""

from __future__ import annotations

import bisect
import functools
from dataclasses import dataclass

import cv2
import numpy as np

from handle_app.core.imaging.coverage import CoverageCanvas, CoverageImage

RING_PX = 1
"""Pixels around a mask's foreground copied with it (the coverage-weighted centroid's ring)."""
GAP_PX = 4
"""Empty columns between two tiles."""


@dataclass(frozen=True)
class MaskWindow:
    """One colour's masks in part of a region of interest.

    Attributes:
        key: the caller's name for it (a colour index).
        closed: (h, w) uint8, the mask after closing.
        unclosed: (h, w) uint8, the mask before closing.
        x0, y0: where ``closed[0, 0]`` lies in the region of interest.
    """

    key: int
    closed: np.ndarray
    unclosed: np.ndarray
    x0: int = 0
    y0: int = 0


@dataclass(frozen=True)
class Tile:
    """Where one window's part ``[y0:y1, x0:x1]`` (region-of-interest coordinates) sits: at canvas
    column ``canvas_x``, row 0."""

    key: int
    x0: int
    y0: int
    x1: int
    y1: int
    canvas_x: int

    def to_mask(self, x: float, y: float) -> tuple[float, float]:
        """Canvas (x, y) to region-of-interest coordinates."""
        return x - self.canvas_x + self.x0, y + self.y0


@dataclass(frozen=True)
class MaskMosaic:
    """The canvas of every window with foreground.

    Attributes:
        closed, unclosed: (H, W) uint8 canvases.
        value: (H, W) uint8 canvas of the V channel, None where :func:`mask_mosaic` was
            given none.
        tiles: the windows in canvas order (left to right).
        coverage: the tiles' filtered BGR and colours, None where :func:`mask_mosaic` was
            given no coverage image.
    """

    closed: np.ndarray
    unclosed: np.ndarray
    value: np.ndarray | None
    tiles: tuple[Tile, ...]
    coverage: CoverageCanvas | None = None

    def tile_at(self, canvas_x: int) -> Tile:
        """The tile holding canvas column ``canvas_x``."""
        return self.tiles[bisect.bisect_right(self._starts, canvas_x) - 1]

    @functools.cached_property
    def _starts(self) -> list[int]:
        return [t.canvas_x for t in self.tiles]


def mask_mosaic(
    windows: list[MaskWindow], value: np.ndarray | None = None, coverage: CoverageImage | None = None
) -> MaskMosaic | None:
    """Lay out the windows' foreground parts (module doc); None when no window has any.

    Args:
        windows: the colours' masks, each inside the region of interest (``window.key``
            the colour's index in ``coverage.axes``).
        value: (H, W) uint8, the V channel of the region of interest (None: no value canvas).
        coverage: the region of interest's coverage image: each tile's filtered BGR and
            colour come along (None: no coverage canvas).
    """
    tiles: list[Tile] = []
    placed: list[MaskWindow] = []
    column = 0
    for window in windows:
        x, y, w, h = cv2.boundingRect(window.closed)
        if w == 0 or h == 0:
            continue
        height, width = window.closed.shape[:2]
        x0, y0 = window.x0 + max(0, x - RING_PX), window.y0 + max(0, y - RING_PX)
        x1, y1 = window.x0 + min(width, x + w + RING_PX), window.y0 + min(height, y + h + RING_PX)
        tiles.append(Tile(window.key, x0, y0, x1, y1, column))
        placed.append(window)
        column += (x1 - x0) + GAP_PX
    if not tiles:
        return None
    shape = (max(t.y1 - t.y0 for t in tiles), column - GAP_PX)
    closed = np.zeros(shape, dtype=np.uint8)
    unclosed = np.zeros(shape, dtype=np.uint8)
    canvas_value = np.zeros(shape, dtype=np.uint8) if value is not None else None
    bgr = np.zeros((*shape, 3), dtype=np.uint8) if coverage is not None else None
    column_key = np.zeros(shape[1], dtype=np.int64)
    for tile, window in zip(tiles, placed, strict=True):
        local = (
            slice(tile.y0 - window.y0, tile.y1 - window.y0),
            slice(tile.x0 - window.x0, tile.x1 - window.x0),
        )
        target = (slice(0, tile.y1 - tile.y0), slice(tile.canvas_x, tile.canvas_x + tile.x1 - tile.x0))
        closed[target] = window.closed[local]
        unclosed[target] = window.unclosed[local]
        if canvas_value is not None and value is not None:
            canvas_value[target] = value[tile.y0 : tile.y1, tile.x0 : tile.x1]
        if bgr is not None and coverage is not None:
            bgr[target] = coverage.window(tile.x0, tile.y0, tile.x1, tile.y1)
            column_key[target[1]] = tile.key
    canvas = None if bgr is None or coverage is None else CoverageCanvas(bgr, column_key, coverage.axes)
    return MaskMosaic(closed, unclosed, canvas_value, tuple(tiles), canvas)
