"""Correspondences of one stereo pair's blobs, colour by colour (thesis 3.4, 3.6, 5.2.6).

For every colour and marker kind, each left blob is a candidate partner of each right
blob of that colour and kind that

- lies on the same rectified row within the row tolerance (the epipolar constraint
  of the rectified pair), and
- has a disparity of the right sign that puts the point inside the working
  volume's depth range.

Every candidate is triangulated and projected into the third camera (full lens
model): where the projection falls inside that camera's image, a blob of the same
colour and kind near it confirms the candidate, none contradicts it (or the marker
is hidden from that camera). Each candidate costs

    (row difference / row tolerance)^2 + third-view cost

with third-view cost ``(distance / tolerance)^2`` when confirmed, ``MISS_COST`` when
contradicted and ``UNKNOWN_COST`` when the third camera cannot tell (missing, or the
point outside its view). The matching of least total cost is found exactly
(:mod:`handle_app.core.stereo.assignment`), with a penalty for every two matches on
one row that break the ordering constraint. Fingers stand upright, so one finger's
markers share columns rather than rows; where markers of one colour do share a row,
the third view decides, and the ordering constraint where the third camera cannot
tell. Matches that stay ambiguous are left out, not guessed.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from handle_app.core.imaging.blobs import Blob, CameraDetections, MarkerKind
from handle_app.core.stereo.assignment import Candidate, solve_assignment
from handle_app.core.stereo.parameters import StereoParameters
from handle_app.core.stereo.points import MarkerPoint
from handle_app.core.stereo.rectification import Side
from handle_app.core.stereo.rig import CAMERAS, StereoRig

MISS_COST = 1.0
"""Third-view cost of a candidate the third camera should see but sees no blob near."""
UNKNOWN_COST = 0.5
"""Third-view cost of a candidate the third camera cannot judge."""

GroupKey = tuple[str, MarkerKind]


@dataclass(frozen=True)
class BlobRef:
    """A blob of one camera: its colour list and index in ``CameraDetections.blobs[color]``."""

    color: str
    index: int
    kind: MarkerKind


@dataclass(eq=False)
class PairMatches:
    """One pair's reconstruction of one frame set.

    Attributes:
        pair: 1 or 2.
        points: the pair's marker points (reference frame), ``pairs == {pair}``.
        candidates: how many candidate correspondences passed the epipolar and
            depth checks.
        ambiguous: matches left out as ambiguous.
        exact: False where the assignment was solved greedily.
    """

    pair: int
    points: list[MarkerPoint] = field(default_factory=list)
    candidates: int = 0
    ambiguous: int = 0
    exact: bool = True


def _group_blobs(detections: CameraDetections) -> dict[GroupKey, list[tuple[int, Blob]]]:
    groups: dict[GroupKey, list[tuple[int, Blob]]] = {}
    for color, blobs in detections.blobs.items():
        for index, blob in enumerate(blobs):
            groups.setdefault((color, blob.kind), []).append((index, blob))
    return groups


def _centroids(blobs: Sequence[tuple[int, Blob]]) -> np.ndarray:
    """(N, 2) centroids."""
    if not blobs:
        return np.zeros((0, 2))
    return np.array([np.asarray(b.centroid, dtype=np.float64).reshape(2) for _, b in blobs])


def reprojection_rms(
    rig: StereoRig,
    positions: np.ndarray,
    observations: Sequence[dict[int, np.ndarray]],
    *,
    pair: int | None = None,
) -> np.ndarray:
    """RMS distance (px) between each point's projections and its blob centroids.

    Args:
        rig: the rig.
        positions: (N, 3) mm, reference frame.
        observations: per point, camera -> (2,) distorted centroid.
        pair: project with this pair's calibration of its cameras (None: the rig's
            views, camera 2 being pair 2's left camera).

    Returns:
        (N,) px, over the cameras of each point's observations (0 where none).
    """
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    squares = np.zeros(len(positions))
    counts = np.zeros(len(positions))
    for camera in CAMERAS:
        rows = [n for n, seen in enumerate(observations) if camera in seen]
        if not rows:
            continue
        view = rig.pair_view(pair, camera) if pair is not None else rig.view(camera)
        pixels, _ = view.project(positions[rows])
        centroids = np.array([observations[n][camera] for n in rows])
        squares[rows] += np.sum((pixels - centroids) ** 2, axis=1)
        counts[rows] += 1
    return np.sqrt(squares / np.maximum(counts, 1))


def match_pair(
    rig: StereoRig,
    pair_id: int,
    left: CameraDetections,
    right: CameraDetections,
    third: CameraDetections | None,
    *,
    parameters: StereoParameters,
) -> PairMatches:
    """Match and triangulate one pair's blobs (module docstring).

    Args:
        rig: the rig.
        pair_id: 1 or 2.
        left, right: the detections of the pair's left and right camera.
        third: the detections of the other camera, None where it is missing.
        parameters: tolerances and costs.

    Returns:
        The pair's marker points and how the matching went.
    """
    geometry = rig.pair(pair_id)
    row_tolerance = parameters.row_tolerance(geometry.calibration.rms)
    d_min, d_max = geometry.disparity_bounds(parameters.depth_range_mm)
    left_groups, right_groups = _group_blobs(left), _group_blobs(right)
    third_groups = _group_blobs(third) if third is not None else {}

    # Every candidate of every group, rectified and filtered by row and disparity.
    keys: list[GroupKey] = [k for k in left_groups if k in right_groups]
    group_candidates: dict[GroupKey, list[Candidate]] = {}
    rect: dict[GroupKey, tuple[np.ndarray, np.ndarray]] = {}
    pairs_left: list[np.ndarray] = []
    pairs_right: list[np.ndarray] = []
    owners: list[tuple[GroupKey, int, int]] = []  # (group, left position, right position)
    empty = np.zeros((0, 2))
    all_left = geometry.rectify(
        Side.LEFT, np.concatenate([empty, *(_centroids(left_groups[k]) for k in keys)])
    )
    all_right = geometry.rectify(
        Side.RIGHT, np.concatenate([empty, *(_centroids(right_groups[k]) for k in keys)])
    )
    start_left = start_right = 0
    for key in keys:
        n_left, n_right = len(left_groups[key]), len(right_groups[key])
        rect_left = all_left[start_left : start_left + n_left]
        rect_right = all_right[start_right : start_right + n_right]
        start_left, start_right = start_left + n_left, start_right + n_right
        rect[key] = (rect_left, rect_right)
        rows = np.abs(rect_left[:, None, 1] - rect_right[None, :, 1])  # (L, R)
        disparity = (rect_left[:, None, 0] - geometry.P1[0, 2]) - (rect_right[None, :, 0] - geometry.P2[0, 2])
        ok = (rows <= row_tolerance) & (disparity >= d_min) & (disparity <= d_max)
        for i, j in zip(*np.nonzero(ok), strict=True):
            owners.append((key, int(i), int(j)))
            pairs_left.append(rect_left[i])
            pairs_right.append(rect_right[j])
    result = PairMatches(pair=pair_id, candidates=len(owners))
    if not owners:
        return result

    triangulation = geometry.triangulate(np.array(pairs_left), np.array(pairs_right))
    third_costs = _third_view_costs(
        rig,
        pair_id,
        triangulation.points_ref,
        owners,
        third=third,
        third_groups=third_groups,
        parameters=parameters,
    )
    index_of: dict[tuple[GroupKey, int, int], int] = {}
    for n, (key, i, j) in enumerate(owners):
        row = abs(pairs_left[n][1] - pairs_right[n][1]) / row_tolerance
        group_candidates.setdefault(key, []).append(Candidate(i, j, float(row * row + third_costs[n])))
        index_of[(key, i, j)] = n

    chosen: list[int] = []
    observations: list[dict[int, np.ndarray]] = []
    for key in keys:
        candidates = group_candidates.get(key, [])
        if not candidates:
            continue
        rect_left, rect_right = rect[key]
        crossing = _crossings(candidates, rect_left, rect_right, row_tolerance)
        assignment = solve_assignment(candidates, crossing=crossing, options=parameters.assignment)
        result.ambiguous += len(assignment.ambiguous)
        result.exact = result.exact and assignment.exact
        color, kind = key
        for match in sorted(assignment.matches, key=lambda c: c.left):
            n = index_of[(key, match.left, match.right)]
            left_index, left_blob = left_groups[key][match.left]
            right_index, right_blob = right_groups[key][match.right]
            chosen.append(n)
            observations.append(
                {
                    geometry.left_camera: np.asarray(left_blob.centroid, dtype=np.float64).reshape(2),
                    geometry.right_camera: np.asarray(right_blob.centroid, dtype=np.float64).reshape(2),
                }
            )
            result.points.append(
                MarkerPoint(
                    position=triangulation.points_ref[n],
                    color=color,
                    kind=kind,
                    pairs=frozenset({pair_id}),
                    blobs={geometry.left_camera: left_index, geometry.right_camera: right_index},
                )
            )
    errors = reprojection_rms(rig, triangulation.points_ref[chosen], observations, pair=pair_id)
    result.points = [
        dataclasses.replace(point, reprojection_error=float(error))
        for point, error in zip(result.points, errors, strict=True)
    ]
    return result


def _third_view_costs(
    rig: StereoRig,
    pair_id: int,
    points_ref: np.ndarray,
    owners: list[tuple[GroupKey, int, int]],
    *,
    third: CameraDetections | None,
    third_groups: dict[GroupKey, list[tuple[int, Blob]]],
    parameters: StereoParameters,
) -> np.ndarray:
    """(N,) third-view cost of every candidate (module docstring)."""
    costs = np.full(len(owners), UNKNOWN_COST)
    if third is None:
        return costs
    view = rig.view(rig.third_camera(pair_id))
    pixels, in_view = view.project(points_ref)
    judged = in_view & view.inside_image(pixels, margin=parameters.third_view_margin_px)
    tolerance = parameters.third_view_tolerance_px
    for n, (key, _, _) in enumerate(owners):
        if not judged[n]:
            continue
        blobs = _centroids(third_groups.get(key, []))
        distance = float(np.min(np.linalg.norm(blobs - pixels[n], axis=1))) if len(blobs) else np.inf
        costs[n] = (distance / tolerance) ** 2 if distance <= tolerance else MISS_COST
    return costs


def _crossings(
    candidates: list[Candidate], rect_left: np.ndarray, rect_right: np.ndarray, row_tolerance: float
) -> dict[tuple[Candidate, Candidate], bool]:
    """Pairs of candidates on one row whose left-to-right order differs between the images."""
    crossing: dict[tuple[Candidate, Candidate], bool] = {}
    for a in candidates:
        for b in candidates:
            if a.left == b.left or a.right == b.right:
                continue
            same_row = abs(rect_left[a.left, 1] - rect_left[b.left, 1]) <= 2.0 * row_tolerance
            du_left = rect_left[a.left, 0] - rect_left[b.left, 0]
            du_right = rect_right[a.right, 0] - rect_right[b.right, 0]
            if same_row and du_left * du_right < 0:
                crossing[(a, b)] = True
    return crossing
