"""Correspondences of one stereo pair's blobs, colour by colour (thesis 3.4, 3.6, 5.2.6).

For every colour, each left blob is a candidate partner of each right blob of that
colour and a compatible kind (equal, or one of them undecided) that

- lies on the same rectified row within the row tolerance (the epipolar constraint
  of the rectified pair), and
- has a disparity of the right sign that puts the point inside the pair's depth
  range (the rig's working volume, :mod:`~handle_app.core.stereo.working_volume`).

Where the marker diameters are known, each candidate's blobs are measured at its
triangulated depth (:func:`~handle_app.core.imaging.marker_sizes.kind_scores`): an
undecided kind becomes the one whose size the two blobs fit better (finger or wrist:
they differ by the diameters' ratio at equal depth), and two blobs whose sizes
disagree at that depth cost ``SIZE_COST * (score difference)^2``.

Every candidate is triangulated and projected into the third camera (full lens
model): where the projection falls inside that camera's image, a blob of the same
colour and kind near it confirms the candidate, none contradicts it (or the marker
is hidden from that camera). Each candidate costs

    (row difference / row tolerance)^2 + size cost + third-view cost

with third-view cost ``(distance / tolerance)^2`` when confirmed, ``MISS_COST`` when
contradicted and ``UNKNOWN_COST`` when the third camera cannot tell (missing, or the
point outside its view). The matching of least total cost is found exactly
(:mod:`handle_app.core.stereo.assignment`), with a penalty for every two matches on
one row that break the ordering constraint. Fingers stand upright, so one finger's
markers share columns rather than rows; where markers of one colour do share a row,
the third view decides, and the ordering constraint where the third camera cannot
tell. Matches that stay ambiguous are left out, not guessed.

Another pair's certain matches can be given as *anchors* (:func:`anchors_for`): a blob
that pair matched, unambiguously and not contradicted by its own third camera, fixes
where this pair's third camera sees that marker, and a candidate using the blob whose
point projects elsewhere there is refused.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from handle_app.core.imaging.blobs import CameraDetections, MarkerKind
from handle_app.core.imaging.marker_sizes import kind_scores
from handle_app.core.stereo.assignment import Candidate, single_outcome, solve_assignment
from handle_app.core.stereo.blob_table import CODE_KINDS, KIND_CODES, BlobTable, GroupKey
from handle_app.core.stereo.parameters import StereoParameters
from handle_app.core.stereo.points import MarkerPoint, marker_point
from handle_app.core.stereo.rectification import Side
from handle_app.core.stereo.rig import CAMERAS, RIG_PAIRS, StereoRig

MISS_COST = 1.0
"""Third-view cost of a candidate the third camera should see but sees no blob near."""
UNKNOWN_COST = 0.5
"""Third-view cost of a candidate the third camera cannot judge."""
SIZE_COST = 0.5
"""Cost of two blobs a marker kind apart in size at the candidate's depth."""
_UNDECIDED = KIND_CODES[MarkerKind.UNDECIDED]
_WRIST = KIND_CODES[MarkerKind.WRIST]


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
    seen: list[tuple[int, list[int], np.ndarray]] = []
    for camera in CAMERAS:
        rows = [n for n, observed in enumerate(observations) if camera in observed]
        if rows:
            centroids = np.array([observations[n][camera] for n in rows], dtype=np.float64).reshape(-1, 2)
            seen.append((camera, rows, centroids))
    return reprojection_rms_of(rig, positions, seen, pair=pair)


def reprojection_rms_of(
    rig: StereoRig,
    positions: np.ndarray,
    seen: Sequence[tuple[int, Sequence[int] | slice, np.ndarray]],
    *,
    pair: int | None = None,
) -> np.ndarray:
    """:func:`reprojection_rms` with the observations given camera by camera.

    Args:
        rig: the rig.
        positions: (N, 3) mm, reference frame.
        seen: per camera in increasing camera order, ``(camera, rows, centroids)``:
            the rows of ``positions`` it saw and their (len(rows), 2) centroids.
        pair: as in :func:`reprojection_rms`.

    Returns:
        (N,) px.
    """
    if seen and all(isinstance(rows, slice) and rows == slice(None) for _, rows, _ in seen):
        # every camera saw every point (a pair's points, merged points): no bookkeeping
        total: np.ndarray | float = 0.0
        for camera, _, centroids in seen:
            view = rig.pair_view(pair, camera) if pair is not None else rig.view(camera)
            total = total + np.sum((view.pixels(positions) - centroids) ** 2, axis=1)
        return np.sqrt(total / float(len(seen)))
    squares = np.zeros(len(positions))
    counts = np.zeros(len(positions))
    for camera, rows, centroids in seen:
        view = rig.pair_view(pair, camera) if pair is not None else rig.view(camera)
        pixels = view.pixels(positions[rows])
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
    depth_range: tuple[float, float],
    marker_radii_mm: tuple[float, float] | None = None,
) -> PairMatches:
    """Match and triangulate one pair's blobs (module docstring).

    Args:
        rig: the rig.
        pair_id: 1, 2 or 3.
        left, right: the detections of the pair's left and right camera.
        third: the detections of the other camera, None where it is missing.
        parameters: tolerances and costs.
        depth_range: (near, far) mm rectified depth of the pair's working volume.
        marker_radii_mm: (finger, wrist) sphere radii; None: blobs' kinds are the
            image stage's (an undecided blob then cannot be matched).

    Returns:
        The pair's marker points and how the matching went.
    """
    return match_tables(
        rig,
        pair_id,
        BlobTable.from_detections(left),
        BlobTable.from_detections(right),
        BlobTable.from_detections(third) if third is not None else None,
        parameters=parameters,
        depth_range=depth_range,
        marker_radii_mm=marker_radii_mm,
    )


def match_tables(
    rig: StereoRig,
    pair_id: int,
    left: BlobTable,
    right: BlobTable,
    third: BlobTable | None,
    *,
    parameters: StereoParameters,
    depth_range: tuple[float, float],
    marker_radii_mm: tuple[float, float] | None = None,
) -> PairMatches:
    """:func:`match_pair` of the cameras' :class:`BlobTable` (built once per frame set)."""
    choice = choose_pair(
        rig,
        pair_id,
        left,
        right,
        third,
        parameters=parameters,
        depth_range=depth_range,
        marker_radii_mm=marker_radii_mm,
    )
    geometry = rig.pair(pair_id)
    errors = reprojection_rms_of(
        rig,
        choice.positions,
        [
            (geometry.left_camera, slice(None), choice.left_centroids),
            (geometry.right_camera, slice(None), choice.right_centroids),
        ],
        pair=pair_id,
    )
    return PairMatches(
        pair=pair_id,
        points=choice.points(geometry.left_camera, geometry.right_camera, errors.tolist()),
        candidates=choice.candidates,
        ambiguous=choice.ambiguous,
        exact=choice.exact,
    )


@dataclass(eq=False)
class PairChoice:
    """One pair's matches before their reprojection errors (:func:`choose_pair`).

    Attributes:
        pair: 1 or 2.
        positions: (K, 3) mm, reference frame, of the K matches.
        found: per match, its colour, kind and left and right blob index.
        left_centroids, right_centroids: (K, 2) the matched blobs' distorted centroids.
        costs: (K,) each match's own cost (row, size and third-view residuals).
        third_costs: (K,) the third-view part of ``costs``.
        doubtful: (colour, left blob, right blob) of the candidates that competed in an
            ambiguous outcome, and of the matches the third camera contradicts: where
            another pair's anchors (:func:`anchors_for`) touch one, matching again with
            them may decide more.
        rematch: the matching again with another pair's anchors (:func:`choose_pair`),
            None where it cannot change (no candidates; a matching made so already);
            it returns None where no candidate contradicts the anchors.
        candidates, ambiguous, exact: as in :class:`PairMatches`.
    """

    pair: int
    positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    found: list[tuple[str, MarkerKind, int, int]] = field(default_factory=list)
    left_centroids: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    right_centroids: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    costs: np.ndarray = field(default_factory=lambda: np.zeros(0))
    third_costs: np.ndarray = field(default_factory=lambda: np.zeros(0))
    doubtful: set[tuple[str, int, int]] = field(default_factory=set)
    rematch: Callable[[Anchors], PairChoice | None] | None = field(default=None, repr=False)
    candidates: int = 0
    ambiguous: int = 0
    exact: bool = True

    def subset(self, matches: Sequence[int]) -> PairChoice:
        """The matches ``matches`` (indices into ``found``) alone, in that order; no rematch."""
        return PairChoice(
            pair=self.pair,
            positions=self.positions.take(matches, axis=0),
            found=[self.found[k] for k in matches],
            left_centroids=self.left_centroids.take(matches, axis=0),
            right_centroids=self.right_centroids.take(matches, axis=0),
            costs=self.costs.take(matches),
            third_costs=self.third_costs.take(matches),
            candidates=self.candidates,
            ambiguous=self.ambiguous,
            exact=self.exact,
        )

    def points(self, left_camera: int, right_camera: int, errors: Sequence[float]) -> list[MarkerPoint]:
        """The matches as marker points, with their (K,) reprojection errors."""
        pair_set = frozenset({self.pair})
        return [
            marker_point(
                position, color, kind, pair_set, error, {left_camera: left_index, right_camera: right_index}
            )
            for position, (color, kind, left_index, right_index), error in zip(
                self.positions, self.found, errors, strict=True
            )
        ]


def choose_pair(
    rig: StereoRig,
    pair_id: int,
    left: BlobTable,
    right: BlobTable,
    third: BlobTable | None,
    *,
    parameters: StereoParameters,
    depth_range: tuple[float, float],
    marker_radii_mm: tuple[float, float] | None = None,
) -> PairChoice:
    """The matching of :func:`match_pair`, its points' reprojection errors left to the
    caller (who can project all pairs' and merged points camera by camera at once).

    Its ``rematch`` matches again with another pair's anchors (:func:`anchors_for`):
    blobs of this pair's cameras that pair matched with certainty, with their partner's
    centroid in this pair's third camera; a candidate using such a blob whose point does
    not project within the third-view tolerance of that centroid is refused (it
    contradicts the other pair). The candidates and their costs are not computed again."""
    geometry = rig.pair(pair_id)
    row_tolerance = parameters.row_tolerance(geometry.calibration.rms)
    d_min, d_max = geometry.disparity_bounds(depth_range)

    # Every candidate of every group, rectified and filtered by row, disparity and kind.
    keys: list[GroupKey] = [k for k in left.keys if k in right.indices]
    result = PairChoice(pair=pair_id)
    if not keys:
        return result
    left_rows = _group_rows(left, keys)
    right_rows = _group_rows(right, keys)
    raw_left = left.centroids[left_rows]
    raw_right = right.centroids[right_rows]
    kinds_left = left.kinds[left_rows]
    kinds_right = right.kinds[right_rows]
    all_left = geometry.rectify(Side.LEFT, raw_left)
    all_right = geometry.rectify(Side.RIGHT, raw_right)
    # The epipolar and disparity tests of all left against all right blobs at once,
    # limited to pairs of one group (a frame set's ~20 x 20 blobs: one small array
    # instead of a dozen numpy calls per group). ``np.nonzero`` walks the (L, R) array
    # row by row, and each group's rows and columns are contiguous in key order, so the
    # candidates come group by group, in each group by left then right blob, as a loop
    # over the groups would list them.
    left_sizes = [left.size(k) for k in keys]
    right_sizes = [right.size(k) for k in keys]
    left_group = np.repeat(np.arange(len(keys)), left_sizes)  # (L,) group of each left blob
    right_group = np.repeat(np.arange(len(keys)), right_sizes)
    left_start = np.cumsum([0, *left_sizes])
    right_start = np.cumsum([0, *right_sizes])
    rows = np.abs(all_left[:, None, 1] - all_right[None, :, 1])  # (L, R)
    disparity = (all_left[:, None, 0] - geometry.P1[0, 2]) - (all_right[None, :, 0] - geometry.P2[0, 2])
    ok = (left_group[:, None] == right_group[None, :]) & (rows <= row_tolerance)
    ok &= (disparity >= d_min) & (disparity <= d_max)
    kl, kr = kinds_left[:, None], kinds_right[None, :]
    ok &= (kl == kr) | (kl == _UNDECIDED) | (kr == _UNDECIDED)
    candidate_left, candidate_right = np.nonzero(ok)
    result.candidates = len(candidate_left)
    if not result.candidates:
        return result

    # every candidate of every group triangulated and judged at once (numpy, not per candidate)
    candidate_group = left_group[candidate_left]
    pairs_left = all_left[candidate_left]
    pairs_right = all_right[candidate_right]
    triangulation = geometry.triangulate(pairs_left, pairs_right)
    row = np.abs(pairs_left[:, 1] - pairs_right[:, 1]) / row_tolerance
    kinds, size_costs = _kinds_at_depth(
        rig,
        pair_id,
        triangulation.points_ref,
        kinds=(kinds_left[candidate_left], kinds_right[candidate_right]),
        radii=(left.radii[left_rows][candidate_left], right.radii[right_rows][candidate_right]),
        marker_radii_mm=marker_radii_mm,
    )
    third_costs = _third_view_costs(
        rig,
        pair_id,
        triangulation.points_ref,
        candidate_group,
        candidate_kind=kinds,
        keys=keys,
        third=third,
        parameters=parameters,
    )
    # an undecided kind (no marker sizes known) is never matched: it could be either
    undecided = kinds == _UNDECIDED
    own_costs = row * row + size_costs + third_costs
    groups = candidate_group.tolist()
    lefts = (candidate_left - left_start[candidate_group]).tolist()
    rights = (candidate_right - right_start[candidate_group]).tolist()
    candidate_count = result.candidates
    options = parameters.assignment
    left_list, right_list = candidate_left.tolist(), candidate_right.tolist()
    left_uses = Counter(left_list)
    right_uses = Counter(right_list)
    kind_list = kinds.tolist()
    third_list = third_costs.tolist()
    # A candidate whose two blobs have no other candidate is a component of its own,
    # solved in closed form (the usual case); the others, group by group, by the search.
    singles: list[int] = []
    shared: dict[int, list[int]] = {}  # group -> its candidates that share a blob
    for n, (i, j) in enumerate(zip(left_list, right_list, strict=True)):
        if left_uses[i] == 1 and right_uses[j] == 1:
            singles.append(n)
        else:
            shared.setdefault(groups[n], []).append(n)

    def solve(refused: np.ndarray) -> PairChoice:
        """The matching with the ``refused`` candidates left out."""
        result = PairChoice(pair=pair_id, candidates=candidate_count)
        cost_array = np.where(refused, np.inf, own_costs)
        costs = cost_array.tolist()
        picked: list[tuple[int, int, int]] = []  # (group, left blob in group, candidate)
        doubtful: list[int] = []  # candidates of an ambiguous outcome
        for n in singles:
            _, matched, ambiguous = single_outcome(costs[n], options)
            if matched:
                picked.append((groups[n], lefts[n], n))
            if ambiguous:
                result.ambiguous += 1
                doubtful.append(n)
        for g, members in shared.items():
            candidates = [Candidate(lefts[n], rights[n], costs[n]) for n in members]
            index_of = {(c.left, c.right): n for n, c in zip(members, candidates, strict=True)}
            crossing = _crossings(
                candidates,
                all_left[left_start[g] : left_start[g + 1]],
                all_right[right_start[g] : right_start[g + 1]],
                row_tolerance,
            )
            assignment = solve_assignment(candidates, crossing=crossing, options=options)
            result.ambiguous += len(assignment.ambiguous)
            if assignment.ambiguous:
                doubtful.extend(members)
            result.exact = result.exact and assignment.exact
            picked.extend(
                (g, match.left, index_of[(match.left, match.right)]) for match in assignment.matches
            )
        picked.sort()  # group by group, in each by left blob (one match per left blob)
        chosen = [n for _, _, n in picked]
        found: list[tuple[str, MarkerKind, int, int]] = []  # colour, kind, left and right blob index
        doubtful.extend(n for _, _, n in picked if third_list[n] >= MISS_COST)
        result.doubtful = {
            (
                keys[groups[n]],
                left.indices[keys[groups[n]]][lefts[n]],
                right.indices[keys[groups[n]]][rights[n]],
            )
            for n in doubtful
        }
        for g, _, n in picked:
            key = keys[g]
            found.append(
                (key, CODE_KINDS[kind_list[n]], left.indices[key][lefts[n]], right.indices[key][rights[n]])
            )
        if not chosen:
            return result
        result.positions = triangulation.points_ref.take(chosen, axis=0)
        result.found = found
        result.left_centroids = raw_left.take(candidate_left.take(chosen), axis=0)
        result.right_centroids = raw_right.take(candidate_right.take(chosen), axis=0)
        result.costs = cost_array.take(chosen)
        result.third_costs = third_costs.take(chosen)
        return result

    def rematch(anchors: Anchors) -> PairChoice | None:
        """The matching with the candidates that contradict ``anchors`` refused too; None
        where none does (the matching would not change)."""
        contradicted = _contradicts_anchors(
            rig,
            pair_id,
            triangulation.points_ref,
            [keys[g] for g in groups],
            (
                np.array([i for k in keys for i in left.indices[k]], dtype=np.int64)[candidate_left],
                np.array([i for k in keys for i in right.indices[k]], dtype=np.int64)[candidate_right],
            ),
            anchors=anchors,
            tolerance=parameters.third_view_tolerance_px,
        )
        if not np.any(contradicted & ~undecided):
            return None
        again = solve(undecided | contradicted)
        again.rematch = None
        return again

    chosen_pair = solve(undecided)
    chosen_pair.rematch = rematch
    return chosen_pair


Anchors = dict[tuple[int, str, int], tuple[float, float]]
"""(camera, colour, blob index) -> (x, y) distorted centroid of the blob another pair
matched it with, in the camera that pair and the anchored pair do not share."""


def touches_anchors(pair_id: int, choice: PairChoice, anchors: Anchors) -> bool:
    """Whether a doubtful candidate of ``choice`` (pair ``pair_id``) uses an anchored blob."""
    left_camera, right_camera = RIG_PAIRS[pair_id]
    return any(
        (left_camera, color, left_blob) in anchors or (right_camera, color, right_blob) in anchors
        for color, left_blob, right_blob in choice.doubtful
    )


def anchors_for(rig: StereoRig, pair_id: int, choices: Mapping[int, PairChoice]) -> Anchors:
    """The certain matches of the other pairs in ``choices`` as anchors of pair ``pair_id``.

    A match is certain where its pair left it unambiguous and its third camera did not
    contradict it (:data:`MISS_COST`). A match of pair Q between blob ``b`` of a camera
    it shares with pair ``pair_id`` and blob ``b'`` of ``pair_id``'s third camera anchors
    ``b`` at ``b'``'s centroid: a candidate of ``pair_id`` that uses ``b`` must be seen
    there by its third camera.

    Args:
        rig: the rig.
        pair_id: the pair to anchor.
        choices: the other pairs' matchings (``pair_id``'s own is ignored).
    """
    third = rig.third_camera(pair_id)
    own = set(RIG_PAIRS[pair_id])
    anchors: Anchors = {}
    for other, choice in choices.items():
        if other == pair_id:
            continue
        left_camera, right_camera = RIG_PAIRS[other]
        if third not in (left_camera, right_camera):
            continue
        shared = right_camera if left_camera == third else left_camera
        if shared not in own:
            continue
        certain = (choice.third_costs < MISS_COST).tolist()
        third_centroids = (choice.left_centroids if left_camera == third else choice.right_centroids).tolist()
        for k, (color, _, left_blob, right_blob) in enumerate(choice.found):
            if certain[k]:
                blob = right_blob if left_camera == third else left_blob
                x, y = third_centroids[k]
                anchors[(shared, color, blob)] = (x, y)
    return anchors


def _contradicts_anchors(
    rig: StereoRig,
    pair_id: int,
    points_ref: np.ndarray,
    colors: list[str],
    blobs: tuple[np.ndarray, np.ndarray],
    *,
    anchors: Anchors,
    tolerance: float,
) -> np.ndarray:
    """(N,) whether each candidate uses an anchored blob (:func:`anchors_for`) and its
    (N, 3) point projects farther than ``tolerance`` px from the anchor's centroid.

    Args:
        colors: (N,) each candidate's colour.
        blobs: (N,) its left and right blob indices (in ``blobs[color]``).
    """
    left_camera, right_camera = RIG_PAIRS[pair_id]
    # candidate -> the centroid its blobs are anchored at (plain floats: a loop of dict reads)
    targets: dict[int, tuple[float, float]] = {}
    for camera, indices in zip((left_camera, right_camera), blobs, strict=True):
        for n, (color, blob) in enumerate(zip(colors, indices.tolist(), strict=True)):
            anchor = anchors.get((camera, color, blob))
            if anchor is not None:
                target = targets.get(n)
                if target is not None and np.hypot(*(np.array(target) - anchor)) > tolerance:
                    targets[n] = (np.inf, np.inf)  # its two blobs are anchored at different places
                else:
                    targets[n] = anchor
    out = np.zeros(len(points_ref), dtype=bool)
    if not targets:
        return out
    rows = sorted(targets)
    pixels = rig.view(rig.third_camera(pair_id)).pixels(points_ref[rows])
    with np.errstate(invalid="ignore"):
        distance = np.hypot(*(pixels - np.array([targets[n] for n in rows], dtype=np.float64)).T)
    out[rows] = ~(distance <= tolerance)
    return out


def _group_rows(table: BlobTable, keys: list[GroupKey]) -> slice | np.ndarray:
    """The rows of ``table`` of the groups ``keys``, group after group: a slice where they
    are its first groups in order (the usual case: views, no copies)."""
    if list(table.keys[: len(keys)]) == keys:
        return slice(0, sum(table.size(k) for k in keys))
    parts = [np.arange(table.starts[k], table.starts[k] + table.size(k)) for k in keys]
    return np.concatenate([np.zeros(0, dtype=np.int64), *parts])


def _kinds_at_depth(
    rig: StereoRig,
    pair_id: int,
    points_ref: np.ndarray,
    *,
    kinds: tuple[np.ndarray, np.ndarray],
    radii: tuple[np.ndarray, np.ndarray],
    marker_radii_mm: tuple[float, float] | None,
) -> tuple[np.ndarray, np.ndarray]:
    """(N,) kind codes and (N,) size costs of the candidates (module doc).

    Args:
        points_ref: (N, 3) triangulated candidates, reference frame.
        kinds: (N,) kind codes of their left and right blobs (compatible).
        radii: (N,) equivalent radii of their left and right blobs, pixels.
        marker_radii_mm: (finger, wrist) sphere radii, or None (no sizes known: the
            image stage's kinds, undecided ones left undecided, no size cost).
    """
    kind_left, kind_right = kinds
    decided = np.where(kind_left != _UNDECIDED, kind_left, kind_right)
    if marker_radii_mm is None:
        return decided, np.zeros(len(points_ref))
    geometry = rig.pair(pair_id)
    scores = []
    for camera, blob_radii in zip((geometry.left_camera, geometry.right_camera), radii, strict=True):
        view = rig.pair_view(pair_id, camera)
        depth = points_ref @ view.depth_row + view.depth_offset  # (N,) z in that camera
        scores.append(kind_scores(blob_radii, depth, np.full(len(depth), view.focal), marker_radii_mm))
    mean = 0.5 * (scores[0] + scores[1])
    by_size = np.where(mean > 0.5, _WRIST, KIND_CODES[MarkerKind.FINGER])
    difference = scores[0] - scores[1]
    return np.where(decided != _UNDECIDED, decided, by_size), SIZE_COST * difference * difference


def _third_view_costs(
    rig: StereoRig,
    pair_id: int,
    points_ref: np.ndarray,
    candidate_group: np.ndarray,
    *,
    candidate_kind: np.ndarray,
    keys: list[GroupKey],
    third: BlobTable | None,
    parameters: StereoParameters,
) -> np.ndarray:
    """(N,) third-view cost of every candidate (module docstring).

    ``candidate_group`` is each candidate's index into ``keys``, ``candidate_kind`` its
    kind code; the distance to the nearest third-camera blob of its group and a
    compatible kind is taken for all candidates and blobs at once (a (candidates,
    blobs) array, other blobs masked out).
    """
    costs = np.full(len(points_ref), UNKNOWN_COST)
    if third is None:
        return costs
    view = rig.view(rig.third_camera(pair_id))
    pixels, in_view = view.project(points_ref)
    judged = in_view & view.inside_image(pixels, margin=parameters.third_view_margin_px)
    if not np.any(judged):
        return costs
    tolerance = parameters.third_view_tolerance_px
    group_of_key = {key: g for g, key in enumerate(keys)}
    third_group = np.repeat(
        np.array([group_of_key.get(key, -1) for key in third.keys], dtype=np.int64),
        [third.size(key) for key in third.keys],
    )  # (B,) group of each third-camera blob, -1 for groups this pair does not match
    rows = np.nonzero(judged)[0]
    difference = third.centroids[None, :, :] - pixels[rows][:, None, :]  # (C, B, 2)
    distances = np.sqrt(np.sum(difference * difference, axis=2))
    third_kind = third.kinds[None, :]
    compatible = (third_kind == candidate_kind[rows][:, None]) | (third_kind == _UNDECIDED)
    distances[(third_group[None, :] != candidate_group[rows][:, None]) | ~compatible] = np.inf
    nearest = distances.min(axis=1) if distances.shape[1] else np.full(len(rows), np.inf)
    costs[rows] = np.where(nearest <= tolerance, (nearest / tolerance) ** 2, MISS_COST)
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
