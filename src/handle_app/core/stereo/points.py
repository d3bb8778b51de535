"""What the stereo stage reconstructs: marker points in the reference camera frame.

These types are the stereo stage's output and the hand stage's input. A
:class:`StereoResult` crosses the process boundary from the pipeline's workers once
per frame set; it pickles as one table of its points (all positions in one array, the
other fields as plain lists) instead of some seventy objects with an array each, a
tenth of the time to dump and load.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from handle_app.core.imaging.blobs import MarkerKind


@dataclass(frozen=True, eq=False)
class MarkerPoint:
    """One reconstructed marker.

    Attributes:
        position: (3,) mm in the reference (camera 2) frame.
        color: the marker colour's name.
        kind: finger or wrist marker.
        pairs: the stereo pairs (1, 2) that reconstructed it; two when merged.
        reprojection_error: RMS pixel distance of its projections to the matched
            blob centroids, over the cameras that saw it.
        blobs: camera -> index of the matched blob in that camera's
            ``CameraDetections.blobs[color]`` list.
    """

    position: np.ndarray
    color: str
    kind: MarkerKind
    pairs: frozenset[int]
    reprojection_error: float = 0.0
    blobs: dict[int, int] = field(default_factory=dict)


def marker_point(  # noqa: PLR0917 (MarkerPoint's fields, in its order)
    position: np.ndarray,
    color: str,
    kind: MarkerKind,
    pairs: frozenset[int],
    reprojection_error: float,
    blobs: dict[int, int],
) -> MarkerPoint:
    """``MarkerPoint(position, color, kind, pairs, reprojection_error, blobs)``, built
    without the frozen dataclass's ``__init__`` (one ``object.__setattr__`` per field):
    the stereo stage makes some 70 points per frame set, and this is half the cost."""
    point = object.__new__(MarkerPoint)
    point.__dict__.update(
        position=position,
        color=color,
        kind=kind,
        pairs=pairs,
        reprojection_error=reprojection_error,
        blobs=blobs,
    )
    return point


@dataclass(eq=False)
class StereoResult:
    """The stereo stage's result for one frame set.

    Attributes:
        points: merged marker points (a point seen by one pair only is kept).
        per_pair: pair id -> that pair's points before merging (for evaluation,
            thesis tables 6.9-6.11).
        ambiguous: pair id -> correspondences left out because two explanations
            of the images fitted equally well (the markers concerned are missing
            from that pair rather than possibly wrong).
    """

    points: list[MarkerPoint] = field(default_factory=list)
    per_pair: dict[int, list[MarkerPoint]] = field(default_factory=dict)
    ambiguous: dict[int, int] = field(default_factory=dict)

    def __reduce__(self) -> tuple[object, tuple[object, ...]]:
        """Pickle as a table of the distinct points (module doc); a point that is in
        ``points`` and in a pair's list is one point again after loading, and every
        position is a row of one (N, 3) array."""
        table = list({id(p): p for points in (self.points, *self.per_pair.values()) for p in points}.values())
        row_of = {id(p): row for row, p in enumerate(table)}
        point_rows = [row_of[id(p)] for p in self.points]
        pair_rows = {pair: [row_of[id(p)] for p in points] for pair, points in self.per_pair.items()}
        positions = np.array([p.position for p in table], dtype=np.float64).reshape(len(table), 3)
        columns = (
            positions.tobytes(),
            [p.color for p in table],
            "".join(_KIND_CODES[p.kind] for p in table),
            bytes(_PAIR_MASKS.get(p.pairs) or sum(1 << pair for pair in p.pairs) for p in table),
            np.array([p.reprojection_error for p in table], dtype=np.float64).tobytes(),
            [tuple(p.blobs.items()) for p in table],
        )
        return (_stereo_result_from_table, (columns, point_rows, pair_rows, dict(self.ambiguous)))


def sphere_radius(kind: MarkerKind, marker_radii_mm: tuple[float, float]) -> float:
    """The sphere radius (mm) of a marker of ``kind``: ``marker_radii_mm`` is (finger, wrist)."""
    return marker_radii_mm[1] if kind is MarkerKind.WRIST else marker_radii_mm[0]


_KIND_CODES = {MarkerKind.FINGER: "f", MarkerKind.WRIST: "w", MarkerKind.UNDECIDED: "u"}
_PAIR_MASKS = {frozenset({1}): 2, frozenset({2}): 4, frozenset({1, 2}): 6}
_KINDS = {code: kind for kind, code in _KIND_CODES.items()}


def _stereo_result_from_table(
    columns: tuple[bytes, list[str], str, bytes, bytes, list[tuple[tuple[int, int], ...]]],
    point_rows: list[int],
    pair_rows: dict[int, list[int]],
    ambiguous: dict[int, int],
) -> StereoResult:
    """The :class:`StereoResult` that :meth:`StereoResult.__reduce__` packed."""
    positions, colors, kinds, pair_masks, errors, blobs = columns
    array = np.frombuffer(positions, dtype=np.float64).reshape(len(colors), 3).copy()
    pair_sets = {mask: frozenset(pair for pair in range(8) if mask & (1 << pair)) for mask in set(pair_masks)}
    new = object.__new__
    table = []
    for position, color, kind, mask, error, blob_items in zip(
        list(array),
        colors,
        kinds,
        pair_masks,
        np.frombuffer(errors, dtype=np.float64).tolist(),
        blobs,
        strict=True,
    ):
        point = new(MarkerPoint)  # as marker_point() builds it
        point.__dict__.update(
            {
                "position": position,
                "color": color,
                "kind": _KINDS[kind],
                "pairs": pair_sets[mask],
                "reprojection_error": error,
                "blobs": dict(blob_items),
            }
        )
        table.append(point)
    return StereoResult(
        points=[table[row] for row in point_rows],
        per_pair={pair: [table[row] for row in rows] for pair, rows in pair_rows.items()},
        ambiguous=ambiguous,
    )
