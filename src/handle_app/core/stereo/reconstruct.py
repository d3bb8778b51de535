"""The stereo stage: blobs of the three cameras to marker points in the reference frame.

:func:`reconstruct` runs, for every pair whose two cameras have detections, the
correspondence search and triangulation of :mod:`handle_app.core.stereo.correspondence`
(rectified centroids, the optimal Hartley-Sturm correction and triangulation of a
rectified pair, thesis 3.4-3.6), the third camera as referee. Then, by
``StereoParameters.scheme``:

- ``ALL_CAMERAS`` (the default): pairs (1, 2), (2, 3) and the composed outer pair
  (1, 3), the last on the blobs of cameras 1 and 3 the first two pairs left
  unmatched (markers camera 2 does not see; the others have all three cameras
  already, and this keeps the stage's cost). Pair (1, 2) or (2, 3), where it left a
  match ambiguous or took one its third camera contradicts, is matched again with the
  other's certain matches as anchors (``anchors_for`` in
  :mod:`~handle_app.core.stereo.correspondence`): the wrist fixture's three markers often
  lie on one image row, and where a side camera sees two of them as one region the
  pair through the other side camera cannot tell them apart by rows and third view;
  the other pair's match of a blob says where that side camera sees its marker. The
  pairs' matches are joined into one track per marker by the blobs they share
  (:mod:`handle_app.core.stereo.tracks`). A marker all three cameras see is placed by
  the three-view least-squares refinement (:mod:`handle_app.core.stereo.multiview`)
  (by the other two where one camera's blob is too large for one marker at its depth
  and beside the others': two markers seen as one region, ``MERGED_RADIUS_RATIO``)
  where its reprojection RMS
  stays within ``three_view_tolerance_px`` (else its best pair's point is kept); a
  marker two cameras see is that pair's point. Any two cameras suffice: camera 2 is
  not needed. Last, a point whose blob in a camera is larger than one marker at its
  depth, with another point of its colour projecting inside it (two markers seen as one
  region, e.g. the outer pair's view of the fist's wrist fixture), is placed again from
  the centre of its own disc in that region
  (:mod:`handle_app.core.stereo.overlapping_discs`).
- ``THESIS_PAIRS``: pairs (1, 2) and (2, 3) only, merged by the per-axis thresholds
  (:mod:`handle_app.core.stereo.merge`, thesis 3.6): without camera 2 a frame set
  yields no points.

Each camera's blobs are read once (:class:`~handle_app.core.stereo.blob_table.BlobTable`),
and the reprojection errors of both pairs' points and of the merged points are taken
with one projection per camera view, after the matching and merging, so a frame set
costs a few dozen numpy calls rather than some per marker.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping

import numpy as np

from handle_app.core.errors import ProcessingError
from handle_app.core.imaging.blobs import CameraDetections, MarkerKind
from handle_app.core.imaging.marker_sizes import kind_scores
from handle_app.core.session.calibration_index import PAIR_CAMERAS
from handle_app.core.stereo.blob_table import KIND_CODES, BlobTable
from handle_app.core.stereo.correspondence import (
    PairChoice,
    anchors_for,
    choose_pair,
    reprojection_rms_of,
    touches_anchors,
)
from handle_app.core.stereo.merge import MergeSide, merge_options, partners_of
from handle_app.core.stereo.multiview import refine_points, undistorted
from handle_app.core.stereo.overlapping_discs import target_centre
from handle_app.core.stereo.parameters import PairScheme, StereoParameters
from handle_app.core.stereo.partial_views import without_partial_views
from handle_app.core.stereo.points import MarkerPoint, StereoResult, marker_point, sphere_radius
from handle_app.core.stereo.rig import CAMERAS, OUTER_PAIR, RIG_PAIRS, StereoRig
from handle_app.core.stereo.tracks import Track, build_tracks
from handle_app.core.stereo.working_volume import WorkingVolume, rig_volume

MERGED_RADIUS_RATIO = 1.2
"""A three-camera marker's blob more than this many times as large in radius (1.44 times
in area) as one marker at its depth and as the smaller of its other two cameras' blobs
(each measured so) is taken for two markers seen as one region (two touching discs: twice the area)."""

SHARED_RADIUS_RATIO = 1.1
"""A point's blob more than this many times as large in radius (1.21 times in area) as
one marker at the point's depth, with another point of its colour projecting inside it,
is taken for a region the two share (``_separated``): two discs overlapping by up to
about half a radius make a region so much larger than one."""

SHARED_MIN_RADIUS_PX = 4.0
"""No marker imaged smaller than this radius (px) is taken for sharing a region
(``_separated``): the segmentation's edge, uncertain by about half a pixel, changes a
disc's area by about one over its radius, as much as a second marker's part would at a
few pixels, and the two-disc model no longer says where the marker's centre is."""


def check_detections(detections: Mapping[int, CameraDetections], rig: StereoRig) -> None:
    """Refuse detections the rig cannot use, naming the camera and blob.

    Raises:
        ProcessingError: an unknown camera, a camera number that disagrees with its
            key, a blob filed under another colour, a centroid that is not two
            finite numbers, or one outside the image size the calibration belongs
            to (the calibration does not fit the images).
    """
    for camera, found in detections.items():
        if camera not in CAMERAS:
            raise ProcessingError(f"detections for camera {camera}: there are cameras 1, 2 and 3 only")
        if found.camera != camera:
            raise ProcessingError(f"detections filed as camera {camera} say they are camera {found.camera}")
        width, height = rig.view(camera).image_size
        if _plausible_centroids(found, width, height) is not None:
            continue
        # something is wrong: find the first offending blob to name it
        for color, blobs in found.blobs.items():
            for index, blob in enumerate(blobs):
                where = f"camera {camera}, {color} blob {index}"
                if blob.color != color:
                    raise ProcessingError(f"{where} says it is {blob.color}; it is filed under {color}")
                if not isinstance(blob.kind, MarkerKind):
                    raise ProcessingError(f"{where}: kind {blob.kind!r} is not a marker kind")
                centroid = np.asarray(blob.centroid, dtype=np.float64)
                if centroid.shape != (2,) or not np.all(np.isfinite(centroid)):
                    raise ProcessingError(
                        f"{where}: centroid {blob.centroid!r} is not two finite pixel coordinates"
                    )
                u, v = centroid
                if not (-0.5 <= u <= width - 0.5 and -0.5 <= v <= height - 0.5):
                    raise ProcessingError(
                        f"{where}: centroid ({u:.1f}, {v:.1f}) lies outside the {width}x{height} images the "
                        "stereo calibration belongs to; the calibration does not fit these images"
                    )


def _plausible_centroids(found: CameraDetections, width: int, height: int) -> np.ndarray | None:
    """The (N, 2) centroids of all blobs (colour by colour) if every blob passes
    :func:`check_detections`'s checks, else None (:func:`_plausible_columns`)."""
    columns = _plausible_columns(found, width, height)
    return None if columns is None else columns[0]


def _plausible_columns(
    found: CameraDetections, width: int, height: int
) -> tuple[np.ndarray, list[float], list[int]] | None:
    """The (N, 2) centroids, the areas and the kind codes (``KIND_CODES``) of all blobs
    (colour by colour) if every blob passes :func:`check_detections`'s checks, else None;
    tested for all blobs at once (one array of centroids instead of numpy calls per blob),
    each blob read once."""
    centroids: list[object] = []
    areas: list[float] = []
    kinds: list[int] = []
    for color, listed in found.blobs.items():
        for blob in listed:
            kind = blob.kind
            if blob.color != color or not isinstance(kind, MarkerKind):
                return None
            centroids.append(blob.centroid)
            areas.append(blob.area)
            kinds.append(KIND_CODES[kind])
    if not centroids:
        return np.zeros((0, 2)), areas, kinds
    try:
        array = np.array(centroids, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    if array.shape != (len(centroids), 2):
        return None
    # inside the image (a NaN fails every comparison, an infinity the bounds)
    if not np.all((array >= -0.5) & (array <= np.array([width - 0.5, height - 0.5]))):
        return None
    return array, areas, kinds


def _tables(detections: Mapping[int, CameraDetections], rig: StereoRig) -> dict[int, BlobTable]:
    """Every camera's :class:`BlobTable`, the detections checked on the way.

    Raises:
        ProcessingError: as :func:`check_detections`.
    """
    tables: dict[int, BlobTable] = {}
    for camera, found in detections.items():
        columns = None
        if camera in CAMERAS and found.camera == camera:
            width, height = rig.view(camera).image_size
            columns = _plausible_columns(found, width, height)
        if columns is None:
            check_detections({camera: found}, rig)  # raises, naming the blob
            raise ProcessingError(f"detections for camera {camera} are unusable")  # pragma: no cover
        tables[camera] = BlobTable.from_columns(found, *columns)
    return tables


def reconstruct(
    detections: Mapping[int, CameraDetections],
    rig: StereoRig,
    *,
    parameters: StereoParameters | None = None,
    volume: WorkingVolume | None = None,
    marker_radii_mm: tuple[float, float] | None = None,
    pair_points: bool = True,
) -> StereoResult:
    """Reconstruct one frame set's markers (module docstring).

    Args:
        detections: camera (1, 2, 3) -> what the image stage found; a missing
            camera (an incomplete frame set) leaves out the pairs it belongs to.
        rig: the rectified rig (:meth:`StereoRig.from_calibration`).
        parameters: tolerances, costs, merge thresholds and the pair scheme.
        volume: the rig's working volume (the pairs' depth windows); None: the
            stated ``parameters.depth_range_mm``, else derived from the rig.
        marker_radii_mm: (finger, wrist) marker sphere radii (hand_dimensions.xml):
            undecided blobs get their kind from their size at their depth; None: only
            blobs whose kind the image stage decided are matched.
        pair_points: fill ``per_pair`` (for evaluation); False leaves it empty under
            ``ALL_CAMERAS`` and makes only the pair points the result keeps (the
            pipeline's hand stage reads ``points`` alone). The points are the same.

    Returns:
        The points (thesis scheme: merged, then pair 1's and pair 2's unmerged ones;
        all cameras: one per track) and each pair's own points in ``per_pair``
        (every pair that could run, possibly empty); no blobs give an empty result.

    Raises:
        ProcessingError: the detections are unusable (:func:`check_detections`).
    """
    parameters = parameters or StereoParameters()
    tables = _tables(detections, rig)
    if volume is None:
        if parameters.depth_range_mm is not None:
            volume = WorkingVolume.stated(rig, parameters.depth_range_mm)
        else:
            volume = rig_volume(rig, marker_radii_mm[0] if marker_radii_mm else None)
    thesis = parameters.scheme is PairScheme.THESIS_PAIRS
    choices: dict[int, PairChoice] = {}

    def choose(pair_id: int) -> PairChoice:
        left, right = RIG_PAIRS[pair_id]
        left_table, right_table = tables[left], tables[right]
        if pair_id == OUTER_PAIR:  # only what pairs 1 and 2 left unexplained
            left_table = left_table.without(_used(choices.get(1), left=True))
            right_table = right_table.without(_used(choices.get(2), left=False))
        return choose_pair(
            rig,
            pair_id,
            left_table,
            right_table,
            tables.get(rig.third_camera(pair_id)),
            parameters=parameters,
            depth_range=volume.pair_depths[pair_id],
            marker_radii_mm=marker_radii_mm,
        )

    def usable(pair_id: int) -> bool:
        left, right = RIG_PAIRS[pair_id]
        return left in tables and right in tables and pair_id in rig.pairs

    for pair_id in PAIR_CAMERAS:
        if usable(pair_id):
            choices[pair_id] = choose(pair_id)
    if thesis:
        return _thesis_result(rig, choices, parameters)
    # a pair that left matches ambiguous, or took one its third camera contradicts, tries
    # again with the other pair's certain matches as anchors (a blob the other pair
    # matched fixes where the third camera sees it)
    first_pass = dict(choices)
    for pair_id, choice in first_pass.items():
        if choice.doubtful and choice.rematch is not None:
            anchors = anchors_for(rig, pair_id, first_pass)
            if touches_anchors(pair_id, choice, anchors):
                again = choice.rematch(anchors)
                if again is not None:
                    choices[pair_id] = again
    if usable(OUTER_PAIR):
        choices[OUTER_PAIR] = choose(OUTER_PAIR)
    return _all_camera_result(
        rig, tables, choices, parameters, marker_radii_mm, volume=volume, pair_points=pair_points
    )


def _thesis_result(
    rig: StereoRig, choices: dict[int, PairChoice], parameters: StereoParameters
) -> StereoResult:
    """The ``THESIS_PAIRS`` points: pairs 1 and 2 merged by the per-axis thresholds."""
    thresholds = parameters.merge_thresholds_mm or rig.merge_thresholds
    first, second = choices.get(1), choices.get(2)
    partner: dict[int, int] = {}
    if first is not None and second is not None:
        partner = partners_of(
            merge_options(
                MergeSide(
                    first.positions,
                    [(color, kind) for color, kind, _, _ in first.found],
                    [right for _, _, _, right in first.found],  # camera 2 is pair 1's right camera
                ),
                MergeSide(
                    second.positions,
                    [(color, kind) for color, kind, _, _ in second.found],
                    [left for _, _, left, _ in second.found],  # and pair 2's left
                ),
                thresholds=thresholds,
            )
        )
    return _result(rig, choices, partner)


def _result(rig: StereoRig, choices: dict[int, PairChoice], partner: dict[int, int]) -> StereoResult:
    """The pairs' points and the merged ones (``partner``: pair 1's match ``i`` is pair
    2's ``j``), with their reprojection errors: each camera's points of both pairs and
    the merged points projected at once.

    A pair's point is projected with its pair's calibration of its two cameras, a
    merged one with the rig's views (camera 2 is pair 2's left camera), which are pair
    1's camera 1 and pair 2's cameras 2 and 3: one projection per camera and pair.
    """
    first, second = choices.get(1), choices.get(2)
    merged_first, merged_second = list(partner), list(partner.values())
    # per (pair, camera) view: the positions to project and their blobs' centroids,
    # the pair's points first, then the merged ones
    batches: dict[tuple[int, int], tuple[list[np.ndarray], list[np.ndarray]]] = {}
    for pair_id, choice in choices.items():
        left, right = PAIR_CAMERAS[pair_id]
        batches[(pair_id, left)] = ([choice.positions], [choice.left_centroids])
        batches[(pair_id, right)] = ([choice.positions], [choice.right_centroids])
    merged_positions = np.zeros((0, 3))
    if first is not None and second is not None and partner:
        merged_positions = (
            first.positions.take(merged_first, axis=0) + second.positions.take(merged_second, axis=0)
        ) / 2.0
        for view, centroids in (
            ((1, 1), first.left_centroids.take(merged_first, axis=0)),  # rig.view(1)
            ((2, 2), first.right_centroids.take(merged_first, axis=0)),  # rig.view(2): camera 2's blob
            ((2, 3), second.right_centroids.take(merged_second, axis=0)),  # rig.view(3)
        ):
            batches[view][0].append(merged_positions)
            batches[view][1].append(centroids)
    squares = {
        view: np.sum(
            (rig.pair_view(*view).pixels(np.concatenate(positions)) - np.concatenate(centroids)) ** 2, axis=1
        )
        for view, (positions, centroids) in batches.items()
    }
    errors: dict[int, list[float]] = {}
    for pair_id, choice in choices.items():
        left, right = PAIR_CAMERAS[pair_id]
        k = len(choice.found)
        errors[pair_id] = np.sqrt(
            (squares[(pair_id, left)][:k] + squares[(pair_id, right)][:k]) / 2.0
        ).tolist()
    merged_errors: list[float] = []
    if len(merged_positions) and first is not None and second is not None:
        k1, k2 = len(first.found), len(second.found)
        # cameras 1, 2 and 3 in turn, as reprojection_rms sums them
        merged_errors = np.sqrt(
            ((squares[(1, 1)][k1:] + squares[(2, 2)][k2:]) + squares[(2, 3)][k2:]) / 3.0
        ).tolist()
    result = StereoResult()
    for pair_id, choice in choices.items():
        left, right = PAIR_CAMERAS[pair_id]
        result.per_pair[pair_id] = choice.points(left, right, errors[pair_id])
        result.ambiguous[pair_id] = choice.ambiguous
    one, two = result.per_pair.get(1, []), result.per_pair.get(2, [])
    merged = [
        marker_point(
            position,
            one[i].color,
            one[i].kind,
            one[i].pairs | two[j].pairs,
            error,
            {**two[j].blobs, **one[i].blobs},
        )
        for position, (i, j), error in zip(merged_positions, partner.items(), merged_errors, strict=True)
    ]
    taken = set(merged_second)
    merged.extend(a for i, a in enumerate(one) if i not in partner)
    merged.extend(b for j, b in enumerate(two) if j not in taken)
    result.points = merged
    return result


def _used(choice: PairChoice | None, *, left: bool) -> set[tuple[str, int]]:
    """(colour, blob index) of the blobs ``choice`` matched in its left (or right) camera."""
    if choice is None:
        return set()
    return {(color, left_blob if left else right_blob) for color, _, left_blob, right_blob in choice.found}


def _all_camera_result(
    rig: StereoRig,
    tables: Mapping[int, BlobTable],
    choices: Mapping[int, PairChoice],
    parameters: StereoParameters,
    marker_radii_mm: tuple[float, float] | None,
    *,
    volume: WorkingVolume,
    pair_points: bool = True,
) -> StereoResult:
    """The ``ALL_CAMERAS`` points (module doc): one per track of the pairs' matches;
    ``per_pair`` only with ``pair_points`` (else only the pair points kept are made,
    :func:`_pair_points`)."""
    result = StereoResult()
    for pair_id, choice in choices.items():
        if pair_points:
            result.per_pair[pair_id] = _pair_points(rig, pair_id, choice)
        result.ambiguous[pair_id] = choice.ambiguous
    tracks = build_tracks(choices)
    seen_by_all = [t for t in tracks if len(t.blobs) == len(CAMERAS)]
    refined: dict[int, tuple[np.ndarray, float]] = {}  # id(track) -> (position, reprojection RMS)
    maybe_merged: set[int] = set()  # id(track) of those whose blobs' sizes differ (_merged_view)
    if seen_by_all:
        # started from a pair's point of each (the refinement converges from there)
        rows_of = {pair: choice.positions.tolist() for pair, choice in choices.items()}
        start = np.array([rows_of[t.members[0][0]][t.members[0][1]] for t in seen_by_all], dtype=np.float64)
        views = [rig.view(c) for c in CAMERAS]
        observed = [
            np.array([tables[c].by_color[t.color][t.blobs[c]] for t in seen_by_all], dtype=np.float64)
            for c in CAMERAS
        ]
        positions = refine_points(
            start, views, [undistorted(v, o) for v, o in zip(views, observed, strict=True)]
        )
        squares = sum(
            np.sum((v.pixels(positions) - o) ** 2, axis=1) for v, o in zip(views, observed, strict=True)
        )
        rms = np.sqrt(np.asarray(squares) / len(CAMERAS)).tolist()
        refined = {id(t): (positions[n], rms[n]) for n, t in enumerate(seen_by_all)}
        if marker_radii_mm is not None:
            # blob radius times depth over focal length, per camera: one marker's the same in
            # each; only tracks whose largest exceeds the smallest by the ratio may be merged
            sizes = np.column_stack(
                [
                    np.array([tables[c].radius(t.color, t.blobs[c]) for t in seen_by_all])
                    * (positions @ v.depth_row + v.depth_offset)
                    / v.focal
                    for c, v in zip(CAMERAS, views, strict=True)
                ]
            )  # (N, 3)
            spread = sizes.max(axis=1) > MERGED_RADIUS_RATIO * sizes.min(axis=1)
            maybe_merged = {id(seen_by_all[n]) for n in np.nonzero(spread)[0].tolist()}
    # a track without an accepted three-view point is its cheapest member's pair point
    tolerance = parameters.three_view_tolerance_px
    costs = {pair: choice.costs.tolist() for pair, choice in choices.items()}
    cheapest: dict[int, tuple[int, int]] = {}  # id(track) -> (pair, match) of those
    for track in tracks:
        three = refined.get(id(track))
        if three is None or three[1] > tolerance:
            cheapest[id(track)] = min(track.members, key=lambda member: costs[member[0]][member[1]])
    kept = _kept_pair_points(rig, choices, result, list(cheapest.values()))
    points: list[MarkerPoint] = []
    for track in tracks:
        if id(track) in cheapest:
            points.append(kept[cheapest[id(track)]])
            continue
        position, error = refined[id(track)]
        kind = _track_kind(rig, tables, track, position, marker_radii_mm)
        pairs = frozenset(pair for pair, _ in track.members)
        blobs = dict(sorted(track.blobs.items()))
        merged = None
        if id(track) in maybe_merged:
            merged = _merged_view(rig, tables, track, position, kind=kind, marker_radii_mm=marker_radii_mm)
        if merged is not None:  # placed by the other two cameras
            del blobs[merged]
            position, error = _point_of_blobs(rig, tables, track.color, blobs, position)
            pairs = frozenset(p for p, cameras in RIG_PAIRS.items() if merged not in cameras)
        points.append(marker_point(position, track.color, kind, pairs, error, blobs))
    result.points = _separated(rig, tables, points, marker_radii_mm)
    if marker_radii_mm is not None:
        result.points = without_partial_views(
            result.points,
            rig=rig,
            tables=tables,
            parameters=parameters,
            volume=volume,
            marker_radii_mm=marker_radii_mm,
            place=functools.partial(_point_of_blobs, rig, tables),
        )
    return result


def _kept_pair_points(
    rig: StereoRig, choices: Mapping[int, PairChoice], result: StereoResult, wanted: list[tuple[int, int]]
) -> dict[tuple[int, int], MarkerPoint]:
    """(pair, match) -> that pair point for each of ``wanted``: from ``result.per_pair``
    where it holds the pairs' points, else made for these matches alone."""
    if result.per_pair:
        return {(pair, k): result.per_pair[pair][k] for pair, k in wanted}
    by_pair: dict[int, list[int]] = {}
    for pair, k in wanted:
        by_pair.setdefault(pair, []).append(k)
    return {
        (pair, k): point
        for pair, matches in by_pair.items()
        for k, point in zip(matches, _pair_points(rig, pair, choices[pair], matches), strict=True)
    }


def _pair_points(
    rig: StereoRig, pair_id: int, choice: PairChoice, matches: list[int] | None = None
) -> list[MarkerPoint]:
    """The marker points of pair ``pair_id``'s matches (all, or those ``matches`` indices),
    with their reprojection errors (the same numbers for a match either way: each
    point is projected on its own)."""
    left, right = RIG_PAIRS[pair_id]
    if matches is not None:
        choice = choice.subset(matches)
    errors = reprojection_rms_of(
        rig,
        choice.positions,
        [(left, slice(None), choice.left_centroids), (right, slice(None), choice.right_centroids)],
        pair=pair_id,
    )
    return choice.points(left, right, errors.tolist())


def _separated(
    rig: StereoRig,
    tables: Mapping[int, BlobTable],
    points: list[MarkerPoint],
    marker_radii_mm: tuple[float, float] | None,
) -> list[MarkerPoint]:
    """``points``, each whose blob in a camera holds another marker as well placed again
    from where its own disc lies in that region (:func:`target_centre`).

    A point's blob is taken for a region it shares with another point of its colour
    where the blob's radius exceeds :data:`SHARED_RADIUS_RATIO` times one marker's at
    the point's depth (one at least :data:`SHARED_MIN_RADIUS_PX`) and the other point
    (seen by other cameras, or matched to the same blob) projects inside the blob's
    equivalent disc: its centroid lies between the two markers, and that camera's
    observation of the point becomes the centre of its own disc in the union of both
    (their radii from the calibration and the marker sizes). A point so placed takes a
    blob of its colour no point took in a camera it lacks, where one lies within half a
    marker's radius of its projection (:func:`_unused_blob_at`).
    """
    if marker_radii_mm is None or len(points) < 2:
        return points
    out = list(points)
    views = {camera: rig.view(camera) for camera in tables}
    for n, point in enumerate(points):
        if len(point.blobs) < 2:
            continue
        corrected: dict[int, np.ndarray] = {}
        sphere = sphere_radius(point.kind, marker_radii_mm)
        for camera, blob in point.blobs.items():
            table, view = tables[camera], views[camera]
            radius = table.radius(point.color, blob)
            own = view.image_radius(point.position, sphere)
            if own < SHARED_MIN_RADIUS_PX or radius <= SHARED_RADIUS_RATIO * own:
                continue
            centroid = np.asarray(table.by_color[point.color][blob], dtype=np.float64)
            others = [
                q
                for m, q in enumerate(points)
                if m != n and q.color == point.color and q.blobs.get(camera, blob) == blob
            ]
            if not others:
                continue
            projected = view.pixels(np.array([q.position for q in others]))
            gaps = np.hypot(*(projected - centroid).T)
            nearest = int(np.argmin(gaps))
            if gaps[nearest] >= radius:
                continue
            other = others[nearest]
            other_radius = view.image_radius(other.position, sphere_radius(other.kind, marker_radii_mm))
            corrected[camera] = target_centre(centroid, own, projected[nearest], other_radius)
        if corrected:
            placed = _placed_again(rig, tables, point, corrected, point.blobs)
            # a camera the point lacks may hold its own blob, which no pair took while the
            # shared regions pulled the point off it
            third = _unused_blob_at(rig, tables, out, placed, marker_radii_mm)
            if third is not None:
                blobs = dict(sorted({**point.blobs, third[0]: third[1]}.items()))
                placed = _placed_again(rig, tables, placed, corrected, blobs)
            out[n] = placed
    return out


def _unused_blob_at(
    rig: StereoRig,
    tables: Mapping[int, BlobTable],
    points: list[MarkerPoint],
    point: MarkerPoint,
    marker_radii_mm: tuple[float, float],
) -> tuple[int, int] | None:
    """(camera, blob index) of a blob of ``point``'s colour that no point took, in a camera
    ``point`` lacks, within half a marker's radius of its projection there; None if none."""
    for camera in CAMERAS:
        if camera in point.blobs or camera not in tables or not tables[camera].by_color.get(point.color):
            continue
        view = rig.view(camera)
        taken = {q.blobs[camera] for q in points if q.color == point.color and camera in q.blobs}
        centroids = np.asarray(tables[camera].by_color[point.color], dtype=np.float64)
        gaps = np.hypot(*(centroids - view.pixels(point.position.reshape(1, 3))[0]).T)
        gaps[list(taken)] = np.inf
        nearest = int(np.argmin(gaps))
        own = view.image_radius(point.position, sphere_radius(point.kind, marker_radii_mm))
        if gaps[nearest] <= 0.5 * own:
            return camera, nearest
    return None


def _placed_again(
    rig: StereoRig,
    tables: Mapping[int, BlobTable],
    point: MarkerPoint,
    corrected: Mapping[int, np.ndarray],
    blobs: Mapping[int, int],
) -> MarkerPoint:
    """``point`` refined from its position over the cameras of ``blobs`` (camera -> blob
    index of its colour), with ``corrected`` (camera -> (2,) px) in place of those
    cameras' blob centroids (:func:`_point_of_blobs`)."""
    position, error = _point_of_blobs(rig, tables, point.color, blobs, point.position, corrected=corrected)
    return marker_point(position, point.color, point.kind, point.pairs, error, dict(blobs))


def _merged_view(
    rig: StereoRig,
    tables: Mapping[int, BlobTable],
    track: Track,
    position: np.ndarray,
    *,
    kind: MarkerKind,
    marker_radii_mm: tuple[float, float] | None,
) -> int | None:
    """The camera of a three-camera track whose blob is too large for one marker, or None
    (none is; sizes unknown): more than :data:`MERGED_RADIUS_RATIO` times one marker's
    radius of ``kind`` at its depth in that camera, and more than that times the smaller
    of the other two cameras' blobs so measured (two markers of the colour seen as one
    region, whose centroid lies between them). Comparing the cameras with each other as
    well keeps a segmentation that finds every blob a little larger from looking merged."""
    if marker_radii_mm is None:
        return None
    marker_radius = sphere_radius(kind, marker_radii_mm)
    relative: dict[int, float] = {}
    for camera, blob in track.blobs.items():
        table, view = tables[camera], rig.view(camera)
        expected = view.image_radius(position, marker_radius)
        relative[camera] = table.radius(track.color, blob) / expected
    largest = max(relative, key=lambda camera: relative[camera])
    others = min(r for camera, r in relative.items() if camera != largest)
    ratio = relative[largest]
    return largest if ratio > MERGED_RADIUS_RATIO and ratio > MERGED_RADIUS_RATIO * others else None


def _point_of_blobs(
    rig: StereoRig,
    tables: Mapping[int, BlobTable],
    color: str,
    blobs: Mapping[int, int],
    start: np.ndarray,
    *,
    corrected: Mapping[int, np.ndarray] | None = None,
) -> tuple[np.ndarray, float]:
    """The (3,) least-squares point of the cameras' ``blobs`` (camera -> blob index of
    ``color``; two, or more), refined from ``start``, and its reprojection RMS (px) over
    them; ``corrected`` (camera -> (2,) px) replaces those cameras' blob centroids."""
    corrected = corrected or {}
    views = [rig.view(camera) for camera in blobs]
    observed = [
        np.asarray(corrected.get(camera, tables[camera].by_color[color][blob]), dtype=np.float64).reshape(
            1, 2
        )
        for camera, blob in blobs.items()
    ]
    position = refine_points(
        start.reshape(1, 3), views, [undistorted(v, o) for v, o in zip(views, observed, strict=True)]
    )
    squares = sum(float(np.sum((v.pixels(position) - o) ** 2)) for v, o in zip(views, observed, strict=True))
    return position[0], math.sqrt(squares / len(views))


def _track_kind(
    rig: StereoRig,
    tables: Mapping[int, BlobTable],
    track: Track,
    position: np.ndarray,
    marker_radii_mm: tuple[float, float] | None,
) -> MarkerKind:
    """The kind of a three-camera track: its members' where they agree, else by the size
    of all its blobs at ``position`` (the first member's where sizes are not known)."""
    if len(set(track.kinds)) == 1 or marker_radii_mm is None:
        return track.kinds[0]
    radii, depths, focals = [], [], []
    for camera, blob in track.blobs.items():
        table, view = tables[camera], rig.view(camera)
        radii.append(table.radius(track.color, blob))
        depths.append(view.depth(position))
        focals.append(view.focal)
    scores = kind_scores(np.array(radii), np.array(depths), np.array(focals), marker_radii_mm)
    return MarkerKind.WRIST if float(np.mean(scores)) > 0.5 else MarkerKind.FINGER
