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

The regions cover a few percent of the mask, so they are measured in a canvas of
their own (:attr:`RegionTable.labels`): each region's bounding box grown by its ring,
side by side with an empty column between two, where every per-pixel step (the
labels, the coverage reference, the ring's owners) runs on a tenth of the pixels. A
region's pixels keep their raster order there, so every per-region sum adds the same
numbers in the same order as over the whole mask.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from handle_app.core.imaging.coverage import (
    CoverageCanvas,
    coverage_ratio,
    coverage_reference,
    coverage_signal,
    linear_light,
)
from handle_app.core.imaging.moments import PIXEL_SPREAD

_RING = np.ones((3, 3), dtype=np.uint8)
_LABEL_CEILING = 65535  # labels are dilated as uint16


@dataclass(frozen=True)
class RegionTable:
    """The filled regions of one mask, one row per region (``n`` regions).

    Coordinates are the mask's pixels (x right, y down, pixel centres at integers).

    Attributes:
        labels: (h', w') uint16 canvas of the regions (module doc): 0 outside, ``k + 1``
            inside region ``k``, whose bounding box starts at ``corner[k]`` there.
        corner: (n, 2) int (x, y) of each region's bounding-box corner in ``labels``.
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
    corner: np.ndarray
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

    def region(self, k: int) -> np.ndarray:
        """(h, w) bool, region ``k`` (holes filled) over its bounding box ``bbox[k]``."""
        x, y = (int(v) for v in self.corner[k])
        w, h = (int(v) for v in self.bbox[k, 2:])
        return self.labels[y : y + h, x : x + w] == k + 1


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


def _placement(widths: np.ndarray, keys: np.ndarray | None) -> tuple[np.ndarray, list[tuple[int, int, int]]]:
    """Where each region's grown box (``widths``: (n,) int, n >= 1) starts in the canvas: side by
    side, one empty column after each, grouped by ``keys`` ((n,) int colour indices, in the order
    of their first region; None: one group, in region order).

    Returns:
        (n,) int64 canvas columns, and per group (key, first column, end column); the last
        group's end is the canvas's width.
    """
    order = np.argsort(keys, kind="stable") if keys is not None else np.arange(len(widths))
    sorted_widths = widths[order]
    ends = np.cumsum(sorted_widths + 1) - 1  # one past each box
    starts = ends - sorted_widths
    canvas_x = np.empty_like(starts)
    canvas_x[order] = starts
    if keys is None:
        return canvas_x, [(0, 0, int(ends[-1]))]
    sorted_keys = keys[order].tolist()
    starts_list, ends_list = starts.tolist(), ends.tolist()
    groups: list[tuple[int, int, int]] = []
    first = 0
    for i in range(1, len(sorted_keys) + 1):
        if i == len(sorted_keys) or sorted_keys[i] != sorted_keys[first]:
            groups.append((sorted_keys[first], starts_list[first], ends_list[i - 1]))
            first = i
    return canvas_x, groups


def region_table(
    mask: np.ndarray,
    *,
    unclosed: np.ndarray,
    value_weights: np.ndarray | None = None,
    coverage: np.ndarray | CoverageCanvas | None = None,
) -> RegionTable:
    """Measure every filled outer-contour region of ``mask`` at once.

    Args:
        mask: (h, w) uint8, nonzero foreground (a colour's closed mask).
        unclosed: (h, w) uint8, the mask before closing (for the solidity).
        value_weights: optional (h, w) uint8: centroids become these weights' centroids
            over each region (the value-weighted centroid).
        coverage: optional (h, w) float32 coverage signal of the regions' colour
            (:func:`~handle_app.core.imaging.coverage.coverage_signal`), or the canvas it is
            computed from for each region's colour (then only over the regions' boxes):
            centroids become the coverage-weighted ones over each region and its one-pixel
            ring (module doc). Takes precedence over ``value_weights``.
    """
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    n = len(contours)
    if n >= _LABEL_CEILING:  # pragma: no cover - far beyond any marker image
        raise ValueError(f"region_table: {n} regions, at most {_LABEL_CEILING - 1} can be labelled")
    if n == 0:
        none = np.zeros(0, dtype=np.float64)
        return RegionTable(
            labels=np.zeros((0, 0), dtype=np.uint16),
            corner=np.zeros((0, 2), dtype=np.int64),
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
    # each region's box grown by its ring, clipped to the mask: the canvas's boxes side by
    # side, one empty column after each (no ring and no 3 x 3 neighbourhood of one reaches
    # another), ``mask = canvas + shift``
    grown_x0 = np.maximum(rects[:, 0] - 1, 0)
    grown_y0 = np.maximum(rects[:, 1] - 1, 0)
    grown_w = np.minimum(rects[:, 0] + rects[:, 2] + 1, width) - grown_x0
    grown_h = np.minimum(rects[:, 1] + rects[:, 3] + 1, height) - grown_y0
    keys = coverage.column_key[rects[:, 0]] if isinstance(coverage, CoverageCanvas) else None
    canvas_x, groups = _placement(grown_w, keys)
    shift_x, shift_y = grown_x0 - canvas_x, grown_y0
    labels = np.zeros((int(grown_h.max()), groups[-1][2]), dtype=np.uint16)
    signal = np.zeros(labels.shape, dtype=np.float32) if coverage is not None else None
    bgr = np.zeros((*labels.shape, 3), dtype=np.uint8) if isinstance(coverage, CoverageCanvas) else None
    placed = zip(
        shift_x.tolist(), shift_y.tolist(), canvas_x.tolist(), grown_w.tolist(), grown_h.tolist(), strict=True
    )
    for k, (contour, (sx, sy, cx, gw, gh)) in enumerate(zip(contours, placed, strict=True)):
        # fillPoly per contour: drawContours(..., k, ...) converts the whole list on every call
        cv2.fillPoly(labels, [contour], k + 1, offset=(-sx, -sy))
        if bgr is not None and isinstance(coverage, CoverageCanvas):
            bgr[:gh, cx : cx + gw] = coverage.bgr[sy : sy + gh, cx + sx : cx + sx + gw]
        elif signal is not None and isinstance(coverage, np.ndarray):
            signal[:gh, cx : cx + gw] = coverage[sy : sy + gh, cx + sx : cx + sx + gw]
    if bgr is not None and signal is not None and isinstance(coverage, CoverageCanvas):
        # the signal of the pixels measured only, one colour's regions (side by side) at a time
        linear = linear_light(bgr)
        for key, start, end in groups:
            signal[:, start:end] = coverage_signal(linear[:, start:end], coverage.axes[key])
    filled = np.greater(labels, 0).view(np.uint8)  # 0 or 1
    xs, ys = _points(filled)  # canvas coordinates, each region's pixels in raster order
    index = labels[ys, xs].astype(np.int64) - 1
    # moments about each region's bounding-box corner: small numbers, no cancellation
    to_corner_x, to_corner_y = shift_x - rects[:, 0], shift_y - rects[:, 1]
    lx = (xs + to_corner_x[index]).astype(np.float64)
    ly = (ys + to_corner_y[index]).astype(np.float64)
    area = _sums(index, n)
    safe_area = np.where(area > 0, area, 1.0)
    mx = _sums(index, n, lx) / safe_area
    my = _sums(index, n, ly) / safe_area
    mu20 = _sums(index, n, lx * lx) - area * mx * mx + PIXEL_SPREAD * area
    mu02 = _sums(index, n, ly * ly) - area * my * my + PIXEL_SPREAD * area
    mu11 = _sums(index, n, lx * ly) - area * mx * my
    centroid = np.stack([mx, my], axis=1)
    in_mask_x, in_mask_y = xs + shift_x[index], ys + shift_y[index]
    inside = _sums(index, n, unclosed[in_mask_y, in_mask_x] > 0)
    shared = _windows_overlap(boxes)
    if signal is not None:
        reference = coverage_reference(signal, filled)
        owner = cv2.dilate(labels, _RING)
        # where the reference is positive (it is never negative): findNonZero on a float32
        # array costs six times its cost on uint8
        rx, ry = _points(np.greater(reference, 0.0).view(np.uint8))
        w = coverage_ratio(signal[ry, rx], reference[ry, rx]).astype(np.float64)
        owners = owner[ry, rx].astype(np.int64) - 1
        centroid = _weighted(
            owners, n, w, xs=rx + to_corner_x[owners], ys=ry + to_corner_y[owners], fallback=centroid
        )
    elif value_weights is not None:
        w = value_weights[in_mask_y, in_mask_x].astype(np.float64)
        centroid = _weighted(index, n, w, xs=lx, ys=ly, fallback=centroid)
    return RegionTable(
        labels=labels,
        corner=np.stack([canvas_x + rects[:, 0] - grown_x0, rects[:, 1] - grown_y0], axis=1),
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
