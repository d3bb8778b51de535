"""The whole stereo stage: both pairs, merging, missing cameras, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SessionFactory
from handle_app.core.errors import CalibrationError, ProcessingError
from handle_app.core.imaging.blobs import Blob, CameraDetections, MarkerKind
from handle_app.core.session import CalibrationSet, StereoCalibration
from handle_app.core.session.calibration_index import THESIS_MERGE_THRESHOLDS
from handle_app.core.stereo.parameters import PairScheme, StereoParameters
from handle_app.core.stereo.reconstruct import reconstruct
from handle_app.core.stereo.rig import StereoRig
from handle_app.core.synth.rig import thesis_rig
from helpers.sessions import thesis_calibration
from helpers.stereo_scenes import ScenePoint, film, synth_stereo_rig, working_volume_points

COLORS = ("red", "blue", "green", "orange", "yellow")
THESIS = StereoParameters(scheme=PairScheme.THESIS_PAIRS)


@pytest.fixture(scope="module")
def rig() -> StereoRig:
    return synth_stereo_rig()


def scene(rng: np.random.Generator, n: int = 5) -> list[ScenePoint]:
    return [ScenePoint(c, COLORS[k % len(COLORS)]) for k, c in enumerate(working_volume_points(n, rng))]


def marker_of(point_blobs: dict[int, int], color: str, truth: dict[tuple[int, str, int], int]) -> int:
    markers = {truth[(camera, color, index)] for camera, index in point_blobs.items()}
    assert len(markers) == 1, "a point made of blobs of different markers"
    return markers.pop()


@pytest.mark.parametrize(("parameters", "pairs"), [(THESIS, {1, 2}), (StereoParameters(), {1, 2, 3})])
def test_all_three_cameras_merge_the_pairs(
    rig: StereoRig, parameters: StereoParameters, pairs: set[int]
) -> None:
    points = scene(np.random.default_rng(1))
    detections, truth = film(points)
    result = reconstruct(detections, rig, parameters=parameters)
    assert set(result.per_pair) == pairs
    assert len(result.per_pair[1]) == len(result.per_pair[2]) == len(points)
    assert result.per_pair.get(3) in (None, [])  # pair 3 matches only what the others left
    assert len(result.points) == len(points)
    for p in result.points:
        assert p.pairs == frozenset({1, 2})
        assert sorted(p.blobs) == [1, 2, 3]
        np.testing.assert_allclose(p.position, points[marker_of(p.blobs, p.color, truth)].centre, atol=1e-6)
        assert p.reprojection_error < 1e-6


def test_noisy_centroids_merged_median_error(rig: StereoRig) -> None:
    rng = np.random.default_rng(2)
    errors, reprojection = [], []
    for _ in range(40):
        points = scene(rng)
        detections, truth = film(points, noise_px=0.15, rng=rng)
        for p in reconstruct(detections, rig, parameters=THESIS).points:
            errors.append(np.linalg.norm(p.position - points[marker_of(p.blobs, p.color, truth)].centre))
            reprojection.append(p.reprojection_error)
    assert len(errors) == 200
    assert np.median(errors) <= 0.3
    assert 0.0 < np.median(reprojection) < 0.5


@pytest.mark.parametrize(
    ("cameras", "pairs", "parameters"),
    [
        ((2, 3), [2], THESIS),
        ((1, 2), [1], THESIS),
        ((1, 3), [], THESIS),
        ((2, 3), [2], StereoParameters()),
        ((1, 3), [3], StereoParameters()),
    ],
)
def test_a_missing_camera_leaves_the_pair_that_has_both(
    rig: StereoRig, cameras: tuple[int, ...], pairs: list[int], parameters: StereoParameters
) -> None:
    points = scene(np.random.default_rng(3))
    detections, truth = film(points, cameras=cameras)
    result = reconstruct(detections, rig, parameters=parameters)
    assert sorted(result.per_pair) == pairs
    assert len(result.points) == (len(points) if pairs else 0)
    for p in result.points:
        assert p.pairs == frozenset(pairs)
        np.testing.assert_allclose(p.position, points[marker_of(p.blobs, p.color, truth)].centre, atol=1e-6)


def test_a_marker_seen_by_one_pair_only_is_kept(rig: StereoRig) -> None:
    rng = np.random.default_rng(4)
    points = scene(rng, 4)
    points[0] = ScenePoint(points[0].centre, points[0].color, cameras=(1, 2))  # hidden from camera 3
    points[1] = ScenePoint(points[1].centre, points[1].color, cameras=(2, 3))  # hidden from camera 1
    points[3] = ScenePoint(points[3].centre, points[3].color, cameras=(1, 3))  # hidden from camera 2
    detections, truth = film(points)
    result = reconstruct(detections, rig, parameters=THESIS)
    pairs = {marker_of(p.blobs, p.color, truth): p.pairs for p in result.points}
    assert pairs == {0: frozenset({1}), 1: frozenset({2}), 2: frozenset({1, 2})}
    result = reconstruct(detections, rig)
    pairs = {marker_of(p.blobs, p.color, truth): p.pairs for p in result.points}
    assert pairs == {0: frozenset({1}), 1: frozenset({2}), 2: frozenset({1, 2}), 3: frozenset({3})}
    for p in result.points:
        np.testing.assert_allclose(p.position, points[marker_of(p.blobs, p.color, truth)].centre, atol=1e-6)


def test_no_blobs_give_an_empty_result(rig: StereoRig) -> None:
    result = reconstruct({c: CameraDetections(c) for c in (1, 2, 3)}, rig, parameters=THESIS)
    assert result.points == []
    assert result.per_pair == {1: [], 2: []}
    assert reconstruct({c: CameraDetections(c) for c in (1, 2, 3)}, rig).per_pair == {1: [], 2: [], 3: []}
    assert reconstruct({}, rig).points == []


def test_merge_thresholds_come_from_the_calibration(rig: StereoRig) -> None:
    calibration = thesis_calibration()
    calibration.index.merge_thresholds = (1.0, 2.0, 3.0)
    assert StereoRig.from_calibration(calibration).merge_thresholds == (1.0, 2.0, 3.0)
    # tiny thresholds: the (exact) points still merge, noisy ones stop merging
    points = scene(np.random.default_rng(5))
    detections, _ = film(points, noise_px=0.3, rng=np.random.default_rng(6))
    tight = reconstruct(
        detections,
        rig,
        parameters=StereoParameters(scheme=PairScheme.THESIS_PAIRS, merge_thresholds_mm=(1e-3, 1e-3, 1e-3)),
    )
    assert all(len(p.pairs) == 1 for p in tight.points)
    assert len(tight.points) == 2 * len(points)


def test_matching_survives_the_thesis_calibrations_disagreement() -> None:
    """The thesis's two pair files hold two estimates of camera 2 (cx differs by 3 px).

    Filmed with one camera 2, pair 1's points come out a few millimetres off (as in
    thesis tables 6.10/6.11); every marker must still be matched in both pairs.
    """
    rig = StereoRig.from_calibration(thesis_calibration())
    points = scene(np.random.default_rng(7))
    detections, truth = film(points, rig=thesis_rig())
    result = reconstruct(detections, rig)
    for pair in (1, 2):
        assert len(result.per_pair[pair]) == len(points)
        for p in result.per_pair[pair]:
            error = np.linalg.norm(p.position - points[marker_of(p.blobs, p.color, truth)].centre)
            assert error < (1e-6 if pair == 2 else 15.0)


def test_rig_of_a_session(make_session: SessionFactory) -> None:
    session = make_session()
    rig = StereoRig.from_session(session)
    assert rig.merge_thresholds == session.calibration.index.merge_thresholds
    assert rig.third_camera(1) == 3 and rig.third_camera(2) == 1


def test_a_missing_pair_is_refused() -> None:
    calibration = thesis_calibration()
    only_one = CalibrationSet(
        calibration.hand_dimensions, calibration.color_thresholds, {1: calibration.stereo[1]}
    )
    with pytest.raises(CalibrationError, match="no stereo pair 2"):
        StereoRig.from_calibration(only_one)


def small_calibration_rig() -> StereoRig:
    """A rig calibrated for 320x240 images (the thesis rig scaled by one half)."""
    pairs = {}
    for pair_id, c in thesis_calibration().stereo.items():
        half = np.diag([0.5, 0.5, 1.0])
        pairs[pair_id] = StereoCalibration(
            (320, 240), half @ c.K_left, c.D_left, half @ c.K_right, c.D_right, c.R, c.T
        )
    return StereoRig.from_pairs(pairs, merge_thresholds=THESIS_MERGE_THRESHOLDS)


def test_blobs_outside_the_calibrated_image_are_refused() -> None:
    detections, _ = film(scene(np.random.default_rng(8)))
    with pytest.raises(ProcessingError, match=r"outside the 320x240 images.*does not fit"):
        reconstruct(detections, small_calibration_rig())


@pytest.mark.parametrize(
    ("detections", "message"),
    [
        ({4: CameraDetections(4)}, "cameras 1, 2 and 3 only"),
        ({1: CameraDetections(2)}, "filed as camera 1 say they are camera 2"),
        (
            {1: CameraDetections(1, {"red": [Blob(np.array([np.nan, 3.0]), 30.0, 1.0, "red")]})},
            "not two finite",
        ),
        (
            {1: CameraDetections(1, {"red": [Blob(np.array([1.0, 2.0, 3.0]), 30.0, 1.0, "red")]})},
            "not two finite",
        ),
        (
            {1: CameraDetections(1, {"red": [Blob(np.array([1.0, 2.0]), 30.0, 1.0, "blue")]})},
            "filed under red",
        ),
    ],
)
def test_bad_detections_are_refused(
    rig: StereoRig, detections: dict[int, CameraDetections], message: str
) -> None:
    with pytest.raises(ProcessingError, match=message):
        reconstruct(detections, rig)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"row_tolerance_px": 0.0},
        {"depth_range_mm": (900.0, 300.0)},
        {"third_view_tolerance_px": -1.0},
        {"merge_thresholds_mm": (6.0, 0.0, 7.0)},
    ],
)
def test_bad_parameters_are_refused(kwargs: dict[str, object]) -> None:
    with pytest.raises(ProcessingError):
        StereoParameters(**kwargs)  # type: ignore[arg-type]


def test_row_tolerance_follows_the_calibration_rms() -> None:
    parameters = StereoParameters()
    assert parameters.row_tolerance(None) == 2.0
    assert parameters.row_tolerance(0.5) == 5.0
    assert StereoParameters(row_tolerance_px=1.0).row_tolerance(0.5) == 1.0


def _merge_blobs(
    detections: dict[int, CameraDetections], camera: int, first: int, second: int, *, seen: float = 1.0
) -> None:
    """Camera ``camera`` sees its yellow blobs ``first`` and ``second`` as one region, of
    ``second`` the share ``seen`` (the rest hidden behind ``first``): centroid and area
    weighted so; the other blobs keep their order before it."""
    blobs = detections[camera].blobs["yellow"]
    kept = [b for i, b in enumerate(blobs) if i not in (first, second)]
    centroid = (blobs[first].centroid + seen * blobs[second].centroid) / (1.0 + seen)
    area = blobs[first].area + seen * blobs[second].area
    merged = Blob(centroid, area, 1.0, "yellow", blobs[first].kind)
    detections[camera].blobs["yellow"] = [*kept, merged]


def test_a_pair_takes_the_other_pairs_certain_matches_as_anchors(rig: StereoRig) -> None:
    """The wrist fixture of a fist seen from the thesis cameras: its three markers on one
    image row, camera 1 seeing w2 behind w3 (one region), camera 3 w1 behind w3. Pair
    (2, 3) alone cannot tell w2's match from matches through the merged regions (ambiguous,
    or a pairing of other markers' blobs is cheaper than leaving three blobs unmatched);
    pair (1, 2)'s certain match of w1 fixes where camera 1 sees w1's camera-2 blob, which
    refuses those, so w2 gets its own point (main 229941e: w2 has no point of its own in 9 of these 10)."""
    rng = np.random.default_rng(7)
    for k in range(10):
        centre = np.array([-15.0 + 3.0 * k, 90.0 - k, 565.0 + k])
        offsets = np.array([[-24.0, 0.0, 8.0], [24.0, 0.0, 8.0 + 0.5 * k], [0.0, 0.0, -22.0]])
        w1, w2, w3 = centre + offsets
        points = [ScenePoint(p, "yellow", MarkerKind.WRIST) for p in (w1, w2, w3)]
        detections, _ = film(points, noise_px=0.05, rng=rng)
        _merge_blobs(detections, 1, 1, 2)  # camera 1: w1, then w2 + w3
        _merge_blobs(detections, 3, 0, 2)  # camera 3: w2, then w1 + w3
        result = reconstruct(detections, rig)
        for marker, blobs in ((w1, {1: 0, 2: 0}), (w2, {2: 1, 3: 0})):
            near = [p for p in result.points if np.linalg.norm(p.position - marker) < 0.5]
            assert len(near) == 1, (k, [(p.position.round(1), p.blobs) for p in result.points])
            assert near[0].blobs == blobs


def test_a_view_of_two_markers_as_one_region_is_left_out_of_the_three_view_point(rig: StereoRig) -> None:
    """Two wrist markers 16 mm apart, camera 3 seeing them as one region, the second
    half hidden behind the first (the region's centroid a few pixels off the first's):
    the marker whose track takes that region is placed by cameras 1 and 2 alone, not
    pulled towards the other marker (main 229941e: up to 6 mm off)."""
    rng = np.random.default_rng(5)
    errors = []
    for _ in range(10):
        first = np.array([rng.uniform(-40.0, 40.0), rng.uniform(0.0, 80.0), rng.uniform(560.0, 640.0)])
        second = first + np.array([16.0, 0.0, rng.uniform(-10.0, 10.0)])
        detections, truth = film([ScenePoint(p, "yellow", MarkerKind.WRIST) for p in (first, second)])
        for (camera, _, index), n in truth.items():  # each blob one 15 mm sphere's image at its depth
            view, blob = rig.view(camera), detections[camera].blobs["yellow"][index]
            depth = view.ref2cam[2, :3] @ (first, second)[n] + view.ref2cam[2, 3]
            radius = view.K[0, 0] * 7.5 / depth
            detections[camera].blobs["yellow"][index] = Blob(
                blob.centroid, np.pi * radius**2, 1.0, "yellow", blob.kind
            )
        _merge_blobs(detections, 3, 0, 1, seen=0.5)
        result = reconstruct(detections, rig, marker_radii_mm=(3.0, 7.5))
        assert len(result.points) == 2, [(p.position.round(1), p.blobs) for p in result.points]
        for p in result.points:
            errors.append(min(np.linalg.norm(p.position - first), np.linalg.norm(p.position - second)))
            assert sorted(p.blobs) == [1, 2], p.blobs
    assert max(errors) < 0.05


def _union_region(rig: StereoRig, camera: int, centres: list[np.ndarray], radius_mm: float) -> Blob:
    """The one region camera ``camera`` sees of spheres of ``radius_mm`` at ``centres``
    (mm, reference frame) whose images overlap: the union of their discs, rasterised
    (its centroid and area; the oracle, independent of processing's closed form)."""
    view = rig.view(camera)
    pixels = view.pixels(np.array(centres))
    radii = [view.K[0, 0] * radius_mm / (view.ref2cam[2, :3] @ c + view.ref2cam[2, 3]) for c in centres]
    step = 0.05
    low, high = pixels.min(axis=0) - max(radii), pixels.max(axis=0) + max(radii)
    xs, ys = np.meshgrid(np.arange(low[0], high[0], step), np.arange(low[1], high[1], step))
    grid = np.column_stack([xs.ravel(), ys.ravel()]) + step / 2
    inside = np.any([np.hypot(*(grid - p).T) < r for p, r in zip(pixels, radii, strict=True)], axis=0)
    return Blob(grid[inside].mean(axis=0), inside.sum() * step**2, 1.0, "yellow", MarkerKind.WRIST)


def test_a_marker_placed_from_regions_it_shares_lies_where_its_own_discs_are(rig: StereoRig) -> None:
    """The fist's wrist fixture again, every blob one 7.5 mm sphere's image at its depth:
    camera 1 sees w2 and w3 as one region, camera 3 w1 and w3, so pair (1, 3) places w3
    from two regions whose centroids lie pixels towards the other markers. Each region is
    the union of two discs; with w1 and w2 placed by their clean pairs, w3's own disc in
    each is solved back, camera 2's blob of w3 joins, and w3 lies within 0.5 mm (main
    aff9046: 3-4 mm off in every frame set, as in the independent rig's
    vga-600-fist-isosceles)."""
    rng = np.random.default_rng(7)
    for k in range(10):
        centre = np.array([-15.0 + 3.0 * k, 90.0 - k, 565.0 + k])
        offsets = np.array([[-24.0, 0.0, 8.0], [24.0, 0.0, 8.0 + 0.5 * k], [0.0, 0.0, -22.0]])
        w1, w2, w3 = centre + offsets
        detections, truth = film([ScenePoint(p, "yellow", MarkerKind.WRIST) for p in (w1, w2, w3)], rng=rng)
        for (camera, _, index), n in truth.items():
            blob = detections[camera].blobs["yellow"][index]
            size = _union_region(rig, camera, [(w1, w2, w3)[n]], 7.5)
            detections[camera].blobs["yellow"][index] = Blob(
                blob.centroid, size.area, 1.0, "yellow", blob.kind
            )
        for camera, first, second, pair in ((1, 1, 2, (w2, w3)), (3, 0, 2, (w1, w3))):
            blobs = detections[camera].blobs["yellow"]
            kept = [b for i, b in enumerate(blobs) if i not in (first, second)]
            detections[camera].blobs["yellow"] = [*kept, _union_region(rig, camera, list(pair), 7.5)]
        result = reconstruct(detections, rig, marker_radii_mm=(3.0, 7.5))
        errors = [min(np.linalg.norm(p.position - m) for p in result.points) for m in (w1, w2, w3)]
        third = min(result.points, key=lambda p: float(np.linalg.norm(p.position - w3)))
        assert sorted(third.blobs) == [1, 2, 3]  # camera 2's own blob of w3, which no pair took, joins
        assert max(errors) < 0.5, (
            k,
            np.round(errors, 2),
            [(p.position.round(1), p.blobs) for p in result.points],
        )
