"""All regions of one colour's mask measured together (speed; the same numbers as region by region).

The image stage used to measure each outer contour on its own: draw it filled, take
its moments, its coverage-weighted centroid and its solidity, about ten small OpenCV
calls per region, some 23 regions per image. Here a colour's mask is filled once
(every outer contour drawn filled), labelled once (``cv2.connectedComponentsWithStats``,
8-connected, as ``cv2.findContours`` traces) and every per-region sum is one
``np.bincount`` over the labels: area, first and second moments, the weighted centroid
and the share of unclosed mask pixels.

The coverage-weighted centroid (:mod:`~handle_app.core.imaging.coverage`) of a region
sums over the region and the one-pixel ring around it, each pixel's reference signal
being the largest of a region pixel in its 3 x 3 neighbourhood. Measured together,
a pixel whose neighbourhood touches two regions would mix them; regions whose
bounding boxes grown by one pixel overlap are flagged (:attr:`RegionTable.shared`)
and the caller measures them alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from handle_app.core.imaging.coverage import coverage_ratio, coverage_reference
from handle_app.core.imaging.moments import PIXEL_SPREAD

_RING = np.ones((3, 3), dtype=np.uint8)
_LABEL_CEILING = 65535  # labels are dilated as uint16


@dataclass(frozen=True)
class RegionTable:
    """The filled regions of one mask, one row per region (``n`` regions).

    Coordinates are the mask's pixels (x right, y down, pixel centres at integers).

    Attributes:
        labels: (h', w') uint16 over a window of the mask starting at ``origin``: 0
            outside, ``k + 1`` inside region ``k``.
        origin: (x, y) of ``labels[0, 0]`` in the mask.
        area: (n,) float64 pixel counts of the filled regions.
        centroid: (n, 2) float64 (x, y) centroids of the binary filled regions, or of
            the weights where :func:`region_table` was given weights, relative to the
            region's bounding-box corner ``bbox[:, :2]`` (so they do not depend on where
            the mask lies).
        mu20, mu02, mu11: (n,) float64 central second moments of the binary regions
            with the pixel spread added (as :func:`~handle_app.core.imaging.moments.region_moments`).
        inside: (n,) float64 pixels of ``unclosed`` inside each filled region.
        bbox: (n, 4) int (x, y, w, h) of each region.
        shared: (n,) bool, the region's bounding box grown by one pixel overlaps
            another's: its coverage-weighted centroid may mix the two (measure it alone).
    """

    labels: np.ndarray
    origin: tuple[int, int]
    area: np.ndarray
    centroid: np.ndarray
    mu20: np.ndarray
    mu02: np.ndarray
    mu11: np.ndarray
    inside: np.ndarray
    bbox: np.ndarray
    shared: np.ndarray

    def __len__(self) -> int:
        return int(self.area.shape[0])


def _points(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(xs, ys) int64 of the nonzero pixels of the (h, w) ``image`` (``cv2.findNonZero``:
    a tenth of ``np.nonzero``'s cost)."""
    found = cv2.findNonZero(image)
    if found is None:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    xy = found.reshape(-1, 2).astype(np.int64)
    return xy[:, 0], xy[:, 1]


def _sums(index: np.ndarray, count: int, weights: np.ndarray | None = None) -> np.ndarray:
    """(count,) float64 sums of ``weights`` (or counts) per index; every index is below ``count``."""
    sums = np.bincount(index, weights=weights, minlength=count)
    return sums if weights is not None else sums.astype(np.float64)


def _windows_overlap(rects: Sequence[Sequence[int]]) -> np.ndarray:
    """(n,) bool: the region's bounding box (x, y, w, h) grown by one pixel overlaps another's.

    A sweep over the boxes sorted by left edge (a few dozen boxes: plain Python beats
    an (n, n) numpy comparison).
    """
    shared = np.zeros(len(rects), dtype=bool)
    order = sorted(range(len(rects)), key=lambda k: rects[k][0])
    for position, a in enumerate(order):
        ax, ay, aw, ah = rects[a]
        for b in order[position + 1 :]:
            bx, by, _bw, bh = rects[b]
            if bx - 1 >= ax + aw + 1:  # this and every later box start right of a's window
                break
            if by - 1 < ay + ah + 1 and ay - 1 < by + bh + 1:
                shared[a] = shared[b] = True
    return shared


def region_table(
    mask: np.ndarray,
    *,
    unclosed: np.ndarray,
    value_weights: np.ndarray | None = None,
    coverage: np.ndarray | None = None,
) -> RegionTable:
    """Measure every filled outer-contour region of ``mask`` at once.

    Args:
        mask: (h, w) uint8, nonzero foreground (a colour's closed mask).
        unclosed: (h, w) uint8, the mask before closing (for the solidity).
        value_weights: optional (h, w) uint8: centroids become these weights' centroids
            over each region (the value-weighted centroid).
        coverage: optional (h, w) float32 coverage signal of the regions' colour
            (:func:`~handle_app.core.imaging.coverage.coverage_signal`): centroids become
            the coverage-weighted ones over each region and its one-pixel ring (module
            doc). Takes precedence over ``value_weights``.
    """
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    n = len(contours)
    if n >= _LABEL_CEILING:  # pragma: no cover - far beyond any marker image
        raise ValueError(f"region_table: {n} regions, at most {_LABEL_CEILING - 1} can be labelled")
    if n == 0:
        none = np.zeros(0, dtype=np.float64)
        return RegionTable(
            labels=np.zeros((0, 0), dtype=np.uint16),
            origin=(0, 0),
            area=none,
            centroid=np.zeros((0, 2)),
            mu20=none,
            mu02=none,
            mu11=none,
            inside=none,
            bbox=np.zeros((0, 4), dtype=np.int64),
            shared=np.zeros(0, dtype=bool),
        )
    height, width = mask.shape[:2]
    boxes = [cv2.boundingRect(c) for c in contours]
    rects = np.array(boxes, dtype=np.int64).reshape(n, 4)
    # the window holding every region and its one-pixel ring
    x0 = max(0, min(b[0] for b in boxes) - 1)
    y0 = max(0, min(b[1] for b in boxes) - 1)
    x1 = min(width, max(b[0] + b[2] for b in boxes) + 1)
    y1 = min(height, max(b[1] + b[3] for b in boxes) + 1)
    labels = np.zeros((y1 - y0, x1 - x0), dtype=np.uint16)
    # fillPoly per contour: drawContours(..., k, ...) converts the whole list on every call
    for k, contour in enumerate(contours):
        cv2.fillPoly(labels, [contour], k + 1, offset=(-x0, -y0))
    filled = np.greater(labels, 0).view(np.uint8)  # 0 or 1
    xs, ys = _points(filled)
    index = labels[ys, xs].astype(np.int64) - 1
    xs, ys = xs + x0, ys + y0  # mask coordinates
    # moments about each region's bounding-box corner: small numbers, no cancellation
    lx = (xs - rects[index, 0]).astype(np.float64)
    ly = (ys - rects[index, 1]).astype(np.float64)
    area = _sums(index, n)
    safe_area = np.where(area > 0, area, 1.0)
    mx = _sums(index, n, lx) / safe_area
    my = _sums(index, n, ly) / safe_area
    mu20 = _sums(index, n, lx * lx) - area * mx * mx + PIXEL_SPREAD * area
    mu02 = _sums(index, n, ly * ly) - area * my * my + PIXEL_SPREAD * area
    mu11 = _sums(index, n, lx * ly) - area * mx * my
    centroid = np.stack([mx, my], axis=1)
    inside = _sums(index, n, unclosed[ys, xs] > 0)
    window = (slice(y0, y1), slice(x0, x1))
    shared = _windows_overlap(boxes)
    if coverage is not None:
        signal = coverage[window]
        reference = coverage_reference(signal, filled)
        owner = cv2.dilate(labels, _RING)
        # where the reference is positive (it is never negative): findNonZero on a float32
        # array costs six times its cost on uint8
        rx, ry = _points(np.greater(reference, 0.0).view(np.uint8))
        w = coverage_ratio(signal[ry, rx], reference[ry, rx]).astype(np.float64)
        owners = owner[ry, rx].astype(np.int64) - 1
        centroid = _weighted(
            owners, n, w, xs=rx + x0 - rects[owners, 0], ys=ry + y0 - rects[owners, 1], fallback=centroid
        )
    elif value_weights is not None:
        w = value_weights[ys, xs].astype(np.float64)
        centroid = _weighted(index, n, w, xs=lx, ys=ly, fallback=centroid)
    return RegionTable(
        labels=labels,
        origin=(x0, y0),
        area=area,
        centroid=centroid,
        mu20=mu20,
        mu02=mu02,
        mu11=mu11,
        inside=inside,
        bbox=rects,
        shared=shared,
    )


def _weighted(
    index: np.ndarray, n: int, w: np.ndarray, *, xs: np.ndarray, ys: np.ndarray, fallback: np.ndarray
) -> np.ndarray:
    """(n, 2) centroids of the weights ``w`` at (``xs``, ``ys``) (relative to each region's corner)
    per region ``index``; ``fallback`` where a region's weights vanish."""
    total = _sums(index, n, w)
    ok = total > 0
    safe = np.where(ok, total, 1.0)
    weighted = np.stack([_sums(index, n, w * xs) / safe, _sums(index, n, w * ys) / safe], axis=1)
    return np.where(ok[:, None], weighted, fallback)
