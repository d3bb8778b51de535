"""A camera's view of a marker it sees only in part, taken out of the marker's point.

A marker partly hidden from a camera (behind a finger, or behind a nearer marker) shows
there only part of its disc, and that part's centroid lies off the marker's centre by a
large share of its radius: a disc cut by a straight edge to half its area has its
centroid 0.42 radii off its centre, cut to a third 0.57, to a tenth 0.80. A point placed
with such a view is off by as much, and where the other cameras do not see the marker
whole, it is a point of a marker no two cameras saw. :func:`without_partial_views`
checks the stereo stage's points (:mod:`~handle_app.core.stereo.reconstruct`) for two
such views, with what the session says (each camera's K, hand_dimensions.xml's marker
diameters):

- **A fragment**: a blob that shows less than ``StereoParameters.min_visible_share``
  (a third, as the image stage's least share of a marker) of one marker's disc at the
  point's depth (radius ``f R / Z``: ``f`` from the camera's K, ``R`` the marker's
  sphere radius, ``Z`` the point's depth in that camera), its own radius taken
  :data:`EDGE_LOSS_PX` larger for the rim a whole marker loses to the segmentation's
  threshold, is not that marker's view (:func:`shows_enough`).
- **Behind a nearer marker of its colour**: where the blob in camera ``b`` of a point
  that two cameras see also matches, in the stereo pair of ``b`` and the point's other
  camera ``a``, a blob of camera ``a`` that no point explains (a correspondence of that
  pair: the epipolar row, the working volume, the sizes) at a depth nearer to camera
  ``b``, and the two are two markers (their spheres apart, their blobs in camera ``a``
  farther apart than their discs' radii: not a marker and a piece of its own region),
  the two lie on one line of sight of camera ``b``. The nearer hides the farther there:
  the blob is one disc, the nearer marker's (its centroid moved by the farther one's
  uncovered sliver at most), and becomes that pair's point of the two blobs. Two of one
  finger's markers line up so in the camera that looks along the finger. A point that
  three cameras see is left as it is: its third view says where it is.

A point that loses a view is placed again from the others where two or more remain,
joined by a whole blob of its colour that no point took in a camera it lacks within
half a marker's radius of its projection, where there is one; else it is dropped: no
two cameras see that marker whole.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from handle_app.core.imaging.blobs import MarkerKind
from handle_app.core.stereo.blob_table import BlobTable
from handle_app.core.stereo.correspondence import choose_pair, reprojection_rms_of
from handle_app.core.stereo.parameters import StereoParameters
from handle_app.core.stereo.points import MarkerPoint, marker_point, sphere_radius
from handle_app.core.stereo.rig import CAMERAS, RIG_PAIRS, StereoRig
from handle_app.core.stereo.working_volume import WorkingVolume

EDGE_LOSS_PX = 1.0
"""How much of a whole marker's image radius (px) the segmentation may lose: the disc's
shaded rim falls below the colour threshold by up to about a pixel, which at a few
pixels' radius is most of its area (a whole 2.5 px disc can keep a third of it)."""

Place = Callable[[str, Mapping[int, int], np.ndarray], tuple[np.ndarray, float]]
"""(colour, camera -> blob index, (3,) start) -> the (3,) least-squares point of those
blobs and its reprojection RMS (px)."""


def shows_enough(
    radius_px: np.ndarray | float, expected_px: np.ndarray | float, share: float
) -> np.ndarray | bool:
    """Whether blobs of equivalent radius ``radius_px`` show at least ``share`` of a
    marker's disc of radius ``expected_px`` (module doc), each blob's radius taken
    :data:`EDGE_LOSS_PX` larger (px; floats or arrays of one shape, bools alike)."""
    enough: np.ndarray | bool = (radius_px + EDGE_LOSS_PX) ** 2 >= share * expected_px**2
    return enough


def expected_radius_px(
    rig: StereoRig, camera: int, position: np.ndarray, kind: MarkerKind, marker_radii_mm: tuple[float, float]
) -> float:
    """The image radius (px) in ``camera`` of a ``kind`` marker at ``position`` (3,) mm,
    reference frame: ``f R / Z``; ``marker_radii_mm`` (finger, wrist) sphere radii."""
    return rig.view(camera).image_radius(position, sphere_radius(kind, marker_radii_mm))


def without_partial_views(
    points: list[MarkerPoint],
    *,
    rig: StereoRig,
    tables: Mapping[int, BlobTable],
    parameters: StereoParameters,
    volume: WorkingVolume,
    marker_radii_mm: tuple[float, float],
    place: Place,
) -> list[MarkerPoint]:
    """``points`` without the views of markers their cameras see only in part (module doc).

    Args:
        points: the stereo stage's points, each with its cameras' blobs.
        rig: the rig.
        tables: camera -> its blobs.
        parameters: the least share of a marker's disc a view must show
            (``min_visible_share``), and how the pairs match.
        volume: the pairs' depth windows.
        marker_radii_mm: (finger, wrist) sphere radii.
        place: places a point from its blobs (:data:`Place`).

    Returns:
        The points, those that lost a view placed again (or dropped), and the nearer
        markers whose blobs the farther ones had taken.
    """
    sizes = _Sizes(rig, tables, marker_radii_mm, parameters.min_visible_share)

    def pair_point(pair: int, color: str, left_blob: int, right_blob: int) -> MarkerPoint | None:
        """The pair's point of the two blobs where they are one of its correspondences."""
        left, right = RIG_PAIRS[pair]
        choice = choose_pair(
            rig,
            pair,
            _only(tables[left], color, left_blob),
            _only(tables[right], color, right_blob),
            tables.get(rig.third_camera(pair)),
            parameters=parameters,
            depth_range=volume.pair_depths[pair],
            marker_radii_mm=marker_radii_mm,
        )
        if not choice.found:
            return None
        errors = reprojection_rms_of(
            rig,
            choice.positions,
            [(left, slice(None), choice.left_centroids), (right, slice(None), choice.right_centroids)],
            pair=pair,
        )
        return choice.points(left, right, errors.tolist())[0]

    fragments = _fragments(points, sizes)
    whole: list[MarkerPoint] = []
    for n, point in enumerate(points):
        if n not in fragments:
            whole.append(point)
            continue
        kept = {c: b for c, b in point.blobs.items() if c not in fragments[n]}
        if len(kept) >= 2:
            whole.append(_placed(point, kept, place))
    if all(len(p.blobs) != 2 for p in whole):
        return whole
    taken = {(c, p.color, b) for p in whole for c, b in p.blobs.items()}
    out: list[MarkerPoint] = []
    for point in whole:
        nearer = (
            None
            if len(point.blobs) != 2
            else _nearer_on_a_line_of_sight(
                point, tables=tables, taken=taken, sizes=sizes, pair_point=pair_point, rig=rig
            )
        )
        if nearer is None:
            out.append(point)
            continue
        hidden_in, front = nearer
        out.append(front)
        taken.update((c, front.color, b) for c, b in front.blobs.items())
        kept = {c: b for c, b in point.blobs.items() if c != hidden_in}
        for camera in CAMERAS:
            blob = _whole_blob_near(
                point, camera, kept=kept, tables=tables, taken=taken, sizes=sizes, rig=rig
            )
            if blob is not None:
                kept[camera] = blob
                taken.add((camera, point.color, blob))
        if len(kept) >= 2:
            out.append(_placed(point, dict(sorted(kept.items())), place))
    return out


class _Sizes:
    """Whether a blob shows enough of a marker's disc at a position (:func:`shows_enough`)."""

    def __init__(
        self,
        rig: StereoRig,
        tables: Mapping[int, BlobTable],
        marker_radii_mm: tuple[float, float],
        share: float,
    ) -> None:
        self.rig, self.tables, self.marker_radii_mm, self.share = rig, tables, marker_radii_mm, share

    def whole(self, point: MarkerPoint, camera: int, blob: int, position: np.ndarray) -> bool:
        """Whether ``point``'s colour's ``blob`` in ``camera`` shows enough of a marker of
        ``point``'s kind at ``position`` (3,) mm."""
        table = self.tables[camera]
        radius = float(table.radii[table.starts[point.color] + blob])
        expected = expected_radius_px(self.rig, camera, position, point.kind, self.marker_radii_mm)
        return bool(shows_enough(radius, expected, self.share))

    def apart(self, point: MarkerPoint, other: MarkerPoint, camera: int) -> bool:
        """Whether two points are two markers (their spheres apart) that ``camera`` sees
        apart (their blobs there farther apart than their discs' radii together), not one
        marker and a piece of its own region."""
        radii = [
            self.marker_radii_mm[1] if p.kind is MarkerKind.WRIST else self.marker_radii_mm[0]
            for p in (point, other)
        ]
        if float(np.linalg.norm(point.position - other.position)) < sum(radii):
            return False
        centroids = self.tables[camera].by_color[point.color]
        gap = float(np.hypot(*np.subtract(centroids[point.blobs[camera]], centroids[other.blobs[camera]])))
        return gap > sum(
            expected_radius_px(self.rig, camera, p.position, p.kind, self.marker_radii_mm)
            for p in (point, other)
        )


def _fragments(points: list[MarkerPoint], sizes: _Sizes) -> dict[int, set[int]]:
    """Point index -> the cameras whose views of it do not show enough of its marker at
    its position (:func:`shows_enough`), for the points that have such views; a camera's
    views of all points judged at once."""
    fragments: dict[int, set[int]] = {}
    if not points:
        return fragments
    positions = np.array([p.position for p in points], dtype=np.float64)  # (N, 3)
    finger, wrist = sizes.marker_radii_mm
    spheres = np.array([wrist if p.kind is MarkerKind.WRIST else finger for p in points])  # (N,)
    for camera, table in sizes.tables.items():
        rows = [n for n, p in enumerate(points) if camera in p.blobs]
        if not rows:
            continue
        view = sizes.rig.view(camera)
        radii = table.radii[[table.starts[points[n].color] + points[n].blobs[camera] for n in rows]]
        depths = positions[rows] @ view.ref2cam[2, :3] + view.ref2cam[2, 3]
        expected = view.focal * spheres[rows] / np.maximum(depths, 1e-6)
        for k in np.nonzero(~np.asarray(shows_enough(radii, expected, sizes.share)))[0].tolist():
            fragments.setdefault(rows[k], set()).add(camera)
    return fragments


def _placed(point: MarkerPoint, blobs: dict[int, int], place: Place) -> MarkerPoint:
    """``point`` placed from ``blobs`` (two or more cameras) alone."""
    position, error = place(point.color, blobs, point.position)
    pairs = frozenset(p for p, cameras in RIG_PAIRS.items() if set(cameras) <= blobs.keys())
    return marker_point(position, point.color, point.kind, pairs, error, blobs)


def _nearer_on_a_line_of_sight(
    point: MarkerPoint,
    *,
    tables: Mapping[int, BlobTable],
    taken: set[tuple[int, str, int]],
    sizes: _Sizes,
    pair_point: Callable[[int, str, int, int], MarkerPoint | None],
    rig: StereoRig,
) -> tuple[int, MarkerPoint] | None:
    """(camera ``b``, the nearer marker's point) where ``point``'s blob in ``b`` is a
    nearer marker's (module doc), the one of least reprojection error; None if none is."""
    found: list[tuple[float, int, MarkerPoint]] = []
    for b, shared in point.blobs.items():
        view = rig.view(b)
        depth = float(view.ref2cam[2, :3] @ point.position + view.ref2cam[2, 3])
        for a in point.blobs:
            pair = next((p for p, cams in RIG_PAIRS.items() if set(cams) == {a, b}), None)
            if a == b or pair is None or pair not in rig.pairs:
                continue
            for blob in range(len(tables[a].by_color.get(point.color, ()))):
                if (a, point.color, blob) in taken:
                    continue
                left, right = (blob, shared) if RIG_PAIRS[pair][0] == a else (shared, blob)
                front = pair_point(pair, point.color, left, right)
                if front is None:
                    continue
                front_depth = float(view.ref2cam[2, :3] @ front.position + view.ref2cam[2, 3])
                if (
                    front_depth < depth
                    and sizes.apart(point, front, a)
                    and all(sizes.whole(front, c, i, front.position) for c, i in front.blobs.items())
                ):
                    found.append((front.reprojection_error, b, front))
    if not found:
        return None
    _, b, front = min(found, key=lambda item: item[0])
    return b, front


def _whole_blob_near(
    point: MarkerPoint,
    camera: int,
    *,
    kept: Mapping[int, int],
    tables: Mapping[int, BlobTable],
    taken: set[tuple[int, str, int]],
    sizes: _Sizes,
    rig: StereoRig,
) -> int | None:
    """A blob of ``point``'s colour in ``camera`` (one ``point`` lacks, not the camera it
    was hidden in) that no point took, within half a marker's radius of ``point``'s
    projection and whole at its depth; None if none is."""
    if camera in point.blobs or camera in kept or camera not in tables:
        return None
    centroids = tables[camera].by_color.get(point.color)
    if not centroids:
        return None
    projected = rig.view(camera).pixels(point.position.reshape(1, 3))[0]
    gaps = np.hypot(*(np.asarray(centroids, dtype=np.float64) - projected).T)
    radius = expected_radius_px(rig, camera, point.position, point.kind, sizes.marker_radii_mm)
    for blob in np.argsort(gaps).tolist():
        if gaps[blob] > 0.5 * radius:
            return None
        if (camera, point.color, blob) not in taken and sizes.whole(point, camera, blob, point.position):
            return int(blob)
    return None


def _only(table: BlobTable, color: str, blob: int) -> BlobTable:
    """``table`` with nothing but blob ``blob`` of ``color``."""
    return table.without({(k, i) for k in table.keys for i in table.indices[k] if (k, i) != (color, blob)})
