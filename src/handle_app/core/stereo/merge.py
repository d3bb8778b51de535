"""Merging the two pairs' points of one marker (thesis 3.6, 6.2.2).

Two points, one from each pair, of the same colour and marker kind are the same
marker when every coordinate differs by no more than that axis's threshold
(calibration.xml's ``merge_thresholds``; the thesis chose 6, 3 and 7 mm for x, y and
z from table 6.10/6.11's pair differences). Merging is one-to-one: the closest such
pair first, each point used once, so no three points are ever averaged. A merged
point is the average of the two; it records both pairs and the blobs of all its
cameras. Two points that used different blobs of camera 2, the camera both pairs
share, are different markers whatever their distance and are not merged. A point
that finds no partner is kept as its pair made it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from handle_app.core.stereo.points import MarkerPoint

SHARED_CAMERA = 2
"""The camera of both pairs (pair 1's right, pair 2's left)."""


def mergeable(a: MarkerPoint, b: MarkerPoint, thresholds: tuple[float, float, float]) -> bool:
    """Whether ``a`` and ``b`` are one marker: same colour and kind, per-axis within thresholds."""
    if a.color != b.color or a.kind != b.kind:
        return False
    shared_a, shared_b = a.blobs.get(SHARED_CAMERA), b.blobs.get(SHARED_CAMERA)
    if shared_a is not None and shared_b is not None and shared_a != shared_b:
        return False
    difference = np.abs(np.asarray(a.position, dtype=np.float64) - np.asarray(b.position, dtype=np.float64))
    return bool(np.all(difference <= np.asarray(thresholds, dtype=np.float64)))


def _merge_options(
    first: Sequence[MarkerPoint], second: Sequence[MarkerPoint], thresholds: tuple[float, float, float]
) -> list[tuple[float, int, int]]:
    """``(distance, i, j)`` of every :func:`mergeable` pair ``first[i]``, ``second[j]``.

    The same test as :func:`mergeable`, on all (len(first), len(second)) pairs at once:
    a frame set's 20-odd points per pair make some 500 pairs, too many for numpy calls
    on each.
    """
    if not first or not second:
        return []

    def positions(points: Sequence[MarkerPoint]) -> np.ndarray:
        return np.array([np.asarray(p.position, dtype=np.float64).reshape(3) for p in points])

    def shared_blob(points: Sequence[MarkerPoint]) -> np.ndarray:
        return np.array([p.blobs.get(SHARED_CAMERA, -1) for p in points])

    a_positions, b_positions = positions(first), positions(second)
    a_groups = [(p.color, p.kind) for p in first]
    b_groups = [(p.color, p.kind) for p in second]
    same_group = np.array([[ga == gb for gb in b_groups] for ga in a_groups], dtype=bool)  # (A, B)
    a_shared, b_shared = shared_blob(first), shared_blob(second)
    same_shared_blob = (
        (a_shared[:, None] < 0) | (b_shared[None, :] < 0) | (a_shared[:, None] == b_shared[None, :])
    )
    difference = np.abs(a_positions[:, None, :] - b_positions[None, :, :])  # (A, B, 3)
    close = np.all(difference <= np.asarray(thresholds, dtype=np.float64), axis=2)
    pairs = np.argwhere(same_group & same_shared_blob & close)
    return [
        (float(np.linalg.norm(a_positions[i] - b_positions[j])), int(i), int(j)) for i, j in pairs.tolist()
    ]


def merge_points(
    first: Sequence[MarkerPoint],
    second: Sequence[MarkerPoint],
    *,
    thresholds: tuple[float, float, float],
) -> list[MarkerPoint]:
    """Merge pair 1's and pair 2's points (module docstring).

    Args:
        first, second: the two pairs' points (reference frame).
        thresholds: (x, y, z) mm.

    Returns:
        The merged points (``pairs == {1, 2}``) in ``first``'s order, then the
        unmerged points of ``first`` and of ``second``. A merged point's
        ``reprojection_error`` is the RMS of the two; recompute it over all its
        cameras where the blobs are at hand.
    """
    options = _merge_options(first, second, thresholds)
    partner: dict[int, int] = {}
    taken: set[int] = set()
    for _, i, j in sorted(options):
        if i not in partner and j not in taken:
            partner[i] = j
            taken.add(j)
    merged = []
    for i, a in enumerate(first):
        if i not in partner:
            continue
        b = second[partner[i]]
        merged.append(
            MarkerPoint(
                position=(np.asarray(a.position, dtype=np.float64) + np.asarray(b.position, dtype=np.float64))
                / 2.0,
                color=a.color,
                kind=a.kind,
                pairs=a.pairs | b.pairs,
                reprojection_error=float(np.sqrt((a.reprojection_error**2 + b.reprojection_error**2) / 2.0)),
                blobs={**b.blobs, **a.blobs},
            )
        )
    alone_first = [a for i, a in enumerate(first) if i not in partner]
    alone_second = [b for j, b in enumerate(second) if j not in taken]
    return merged + alone_first + alone_second
