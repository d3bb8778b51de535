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
from dataclasses import dataclass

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
    """``(distance, i, j)`` of every :func:`mergeable` pair ``first[i]``, ``second[j]``
    (:func:`merge_options` of their fields)."""
    if not first or not second:
        return []

    def positions(points: Sequence[MarkerPoint]) -> np.ndarray:
        return np.array([p.position for p in points], dtype=np.float64).reshape(len(points), 3)

    return merge_options(
        MergeSide(
            positions(first),
            [(p.color, p.kind) for p in first],
            [p.blobs.get(SHARED_CAMERA, -1) for p in first],
        ),
        MergeSide(
            positions(second),
            [(p.color, p.kind) for p in second],
            [p.blobs.get(SHARED_CAMERA, -1) for p in second],
        ),
        thresholds=thresholds,
    )


@dataclass(frozen=True, eq=False)
class MergeSide:
    """One pair's points as :func:`merge_options` compares them.

    Attributes:
        positions: (A, 3) mm, reference frame.
        groups: per point, its (colour, kind).
        shared: per point, the index of its blob in the shared camera 2 (-1: none).
    """

    positions: np.ndarray
    groups: Sequence[tuple[str, str]]
    shared: Sequence[int]


def merge_options(
    first: MergeSide, second: MergeSide, *, thresholds: tuple[float, float, float]
) -> list[tuple[float, int, int]]:
    """``(distance, i, j)`` of every mergeable pair ``first``'s point ``i``, ``second``'s
    point ``j``.

    The test of :func:`mergeable` on all (A, B) pairs at once: a frame set's 20-odd
    points per pair make some 500 pairs, too many for numpy calls on each.
    """
    if not len(first.groups) or not len(second.groups):
        return []
    group_ids: dict[tuple[str, str], int] = {}
    a_groups = np.array([group_ids.setdefault(g, len(group_ids)) for g in first.groups])
    b_groups = np.array([group_ids.get(g, -1) for g in second.groups])
    same_group = a_groups[:, None] == b_groups[None, :]  # (A, B)
    a_shared, b_shared = np.array(first.shared), np.array(second.shared)
    same_shared_blob = (
        (a_shared[:, None] < 0) | (b_shared[None, :] < 0) | (a_shared[:, None] == b_shared[None, :])
    )
    difference = first.positions[:, None, :] - second.positions[None, :, :]  # (A, B, 3)
    close = np.all(np.abs(difference) <= np.asarray(thresholds, dtype=np.float64), axis=2)
    i, j = np.nonzero(same_group & same_shared_blob & close)
    chosen = difference[i, j]  # (K, 3)
    distances = np.sqrt(np.sum(chosen * chosen, axis=1))
    return list(zip(distances.tolist(), i.tolist(), j.tolist(), strict=True))


def merge_partners(
    first: Sequence[MarkerPoint],
    second: Sequence[MarkerPoint],
    *,
    thresholds: tuple[float, float, float],
) -> dict[int, int]:
    """Which points merge (module docstring): ``i -> j`` for ``first[i]`` and ``second[j]``,
    in increasing ``i``."""
    return partners_of(_merge_options(first, second, thresholds))


def partners_of(options: list[tuple[float, int, int]]) -> dict[int, int]:
    """The one-to-one merging of :func:`merge_options`: the closest pair first, each
    point used once; ``i -> j`` in increasing ``i``."""
    partner: dict[int, int] = {}
    taken: set[int] = set()
    for _, i, j in sorted(options):
        if i not in partner and j not in taken:
            partner[i] = j
            taken.add(j)
    return dict(sorted(partner.items()))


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
    partner = merge_partners(first, second, thresholds=thresholds)
    taken = set(partner.values())
    merged = []
    for i, j in partner.items():
        a, b = first[i], second[j]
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
