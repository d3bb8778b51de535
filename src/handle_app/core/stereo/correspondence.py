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
        pixels = view.pixels(positions[rows])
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
    empty = np.zeros((0, 2))
    all_left = geometry.rectify(
        Side.LEFT, np.concatenate([empty, *(_centroids(left_groups[k]) for k in keys)])
    )
    all_right = geometry.rectify(
        Side.RIGHT, np.concatenate([empty, *(_centroids(right_groups[k]) for k in keys)])
    )
    # The epipolar and disparity tests of all left against all right blobs at once,
    # limited to pairs of one group (a frame set's ~20 x 20 blobs: one small array
    # instead of a dozen numpy calls per group). ``np.nonzero`` walks the (L, R) array
    # row by row, and each group's rows and columns are contiguous in key order, so the
    # candidates come group by group, in each group by left then right blob, as a loop
    # over the groups would list them.
    left_sizes = [len(left_groups[k]) for k in keys]
    right_sizes = [len(right_groups[k]) for k in keys]
    left_group = np.repeat(np.arange(len(keys)), left_sizes)  # (L,) group of each left blob
    right_group = np.repeat(np.arange(len(keys)), right_sizes)
    left_start = np.cumsum([0, *left_sizes]).tolist()
    right_start = np.cumsum([0, *right_sizes]).tolist()
    for g, key in enumerate(keys):
        rect[key] = (
            all_left[left_start[g] : left_start[g + 1]],
            all_right[right_start[g] : right_start[g + 1]],
        )
    rows = np.abs(all_left[:, None, 1] - all_right[None, :, 1])  # (L, R)
    disparity = (all_left[:, None, 0] - geometry.P1[0, 2]) - (all_right[None, :, 0] - geometry.P2[0, 2])
    ok = (left_group[:, None] == right_group[None, :]) & (rows <= row_tolerance)
    ok &= (disparity >= d_min) & (disparity <= d_max)
    candidate_left, candidate_right = np.nonzero(ok)
    owners = [
        (keys[g], i - left_start[g], j - right_start[g])
        for g, i, j in zip(
            left_group[candidate_left].tolist(),
            candidate_left.tolist(),
            candidate_right.tolist(),
            strict=True,
        )
    ]
    result = PairMatches(pair=pair_id, candidates=len(owners))
    if not owners:
        return result

    # every candidate of every group triangulated and judged at once (numpy, not per candidate)
    pairs_left = all_left[candidate_left]
    pairs_right = all_right[candidate_right]
    triangulation = geometry.triangulate(pairs_left, pairs_right)
    third_costs = _third_view_costs(
        rig,
        pair_id,
        triangulation.points_ref,
        owners,
        third=third,
        third_groups=third_groups,
        parameters=parameters,
    )
    row = np.abs(pairs_left[:, 1] - pairs_right[:, 1]) / row_tolerance
    costs = (row * row + third_costs).tolist()
    index_of: dict[tuple[GroupKey, int, int], int] = {}
    for n, (key, i, j) in enumerate(owners):
        group_candidates.setdefault(key, []).append(Candidate(i, j, costs[n]))
        index_of[(key, i, j)] = n

    chosen: list[int] = []
    observations: list[dict[int, np.ndarray]] = []
    found: list[tuple[str, MarkerKind, int, int]] = []  # colour, kind, left and right blob index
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
            left_index, left_blob = left_groups[key][match.left]
            right_index, right_blob = right_groups[key][match.right]
            chosen.append(index_of[(key, match.left, match.right)])
            observations.append(
                {
                    geometry.left_camera: np.asarray(left_blob.centroid, dtype=np.float64).reshape(2),
                    geometry.right_camera: np.asarray(right_blob.centroid, dtype=np.float64).reshape(2),
                }
            )
            found.append((color, kind, left_index, right_index))
    errors = reprojection_rms(rig, triangulation.points_ref[chosen], observations, pair=pair_id)
    result.points = [
        MarkerPoint(
            position=triangulation.points_ref[n],
            color=color,
            kind=kind,
            pairs=frozenset({pair_id}),
            reprojection_error=error,
            blobs={geometry.left_camera: left_index, geometry.right_camera: right_index},
        )
        for n, (color, kind, left_index, right_index), error in zip(
            chosen, found, errors.tolist(), strict=True
        )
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
    judged = (in_view & view.inside_image(pixels, margin=parameters.third_view_margin_px)).tolist()
    tolerance = parameters.third_view_tolerance_px
    by_group: dict[GroupKey, list[int]] = {}
    for n, (key, _, _) in enumerate(owners):
        if judged[n]:
            by_group.setdefault(key, []).append(n)
    for key, rows in by_group.items():
        blobs = _centroids(third_groups.get(key, []))
        if not len(blobs):
            distances = [np.inf] * len(rows)
        else:  # (candidates, blobs) distances, nearest blob per candidate
            distances = np.min(
                np.linalg.norm(blobs[None, :, :] - pixels[rows][:, None, :], axis=2), axis=1
            ).tolist()
        for n, distance in zip(rows, distances, strict=True):
            costs[n] = (distance / tolerance) ** 2 if distance <= tolerance else MISS_COST
    return costs


def _crossings(
    candidates: list[Candidate], rect_left: np.ndarray, rect_right: np.ndarray, row_tolerance: float
) -> dict[tuple[Candidate, Candidate], bool]:
    """Pairs of candidates on one row whose left-to-right order differs between the images."""
    crossing: dict[tuple[Candidate, Candidate], bool] = {}
    left, right = rect_left.tolist(), rect_right.tolist()  # plain floats: a double loop of scalar reads
    for a in candidates:
        for b in candidates:
            if a.left == b.left or a.right == b.right:
                continue
            same_row = abs(left[a.left][1] - left[b.left][1]) <= 2.0 * row_tolerance
            du_left = left[a.left][0] - left[b.left][0]
            du_right = right[a.right][0] - right[b.right][0]
            if same_row and du_left * du_right < 0:
                crossing[(a, b)] = True
    return crossing
