"""The stereo stage on random rigs (image size, K, poses) and hands at 350-1000 mm."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.imaging.blobs import MarkerKind
from handle_app.core.stereo.parameters import PairScheme, StereoParameters
from handle_app.core.stereo.points import MarkerPoint
from handle_app.core.stereo.reconstruct import reconstruct
from handle_app.core.stereo.working_volume import WorkingVolume
from helpers.random_rigs import RADII_MM, Marker, film_markers, random_hand, random_rig

SETS_PER_RIG = 6


def _score(
    points: list[MarkerPoint],
    truth: dict[tuple[int, str, int], int],
    markers: list[Marker],
    seen: list[set[int]],
) -> tuple[float, int, list[float], int]:
    """(recall, wrong points, errors in mm, wrong kinds) of the points against the truth;
    recall is over the markers at least two cameras see."""
    found: set[int] = set()
    wrong = 0
    errors = []
    kinds_wrong = 0
    for p in points:
        owners = {truth[(camera, p.color, index)] for camera, index in p.blobs.items()}
        if len(owners) != 1:
            wrong += 1
            continue
        i = owners.pop()
        found.add(i)
        errors.append(float(np.linalg.norm(p.position - markers[i].centre)))
        kinds_wrong += int(p.kind is not markers[i].kind)
    recallable = {i for i, cameras in enumerate(seen) if len(cameras) >= 2}
    return len(found & recallable) / max(1, len(recallable)), wrong, errors, kinds_wrong


@pytest.mark.parametrize("image_size", [(640, 480), (1280, 960)])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_any_two_cameras_reconstruct_a_marker(image_size: tuple[int, int], seed: int) -> None:
    rng = np.random.default_rng(seed + image_size[0])
    rig, cameras = random_rig(rng, image_size)
    volume = WorkingVolume.of_rig(rig, finger_marker_radius_mm=RADII_MM[0])
    near, far = volume.camera_depths[2]
    assert near < 350.0 and far > 1000.0  # the hand's range lies in the rig's volume
    recalls, thesis_recalls, errors, wrong, kinds_wrong, points = [], [], [], 0, 0, 0
    for depth in np.linspace(350.0, 1000.0, SETS_PER_RIG):
        markers = random_hand(rng, float(depth))
        detections, truth, seen = film_markers(cameras, markers, rng=rng)
        result = reconstruct(detections, rig, volume=volume, marker_radii_mm=RADII_MM)
        recall, bad, errs, kinds = _score(result.points, truth, markers, seen)
        recalls.append(recall)
        wrong += bad
        kinds_wrong += kinds
        points += len(result.points)
        errors += [e / (depth / 500.0) ** 2 for e in errs]  # depth error grows with z^2
        thesis = reconstruct(
            detections,
            rig,
            parameters=StereoParameters(scheme=PairScheme.THESIS_PAIRS),
            volume=volume,
            marker_radii_mm=RADII_MM,
        )
        thesis_recalls.append(_score(thesis.points, truth, markers, seen)[0])
    assert np.mean(recalls) >= 0.95, recalls
    assert np.mean(recalls) > np.mean(thesis_recalls)  # camera 2 is no longer needed
    assert wrong <= 0.01 * points
    assert kinds_wrong == 0  # wrist or thumb, by size at the triangulated depth
    assert np.median(errors) < 0.5 and np.percentile(errors, 95) < 1.5  # mm, scaled to 500 mm


@pytest.mark.parametrize("image_size", [(640, 480), (1280, 960)])
def test_three_views_beat_the_pairs(image_size: tuple[int, int]) -> None:
    """Markers all three cameras see: the three-view estimate is more accurate than a pair's."""
    rng = np.random.default_rng(11)
    rig, cameras = random_rig(rng, image_size)
    three, pair_errors = [], []
    for depth in (450.0, 700.0, 950.0):
        for _ in range(3):
            markers = random_hand(rng, depth)
            detections, truth, _ = film_markers(cameras, markers, rng=rng, noise_px=0.2, hidden=0.0)
            result = reconstruct(detections, rig, marker_radii_mm=RADII_MM)
            for p in result.points:
                if len(p.blobs) == 3:
                    (i,) = {truth[(c, p.color, k)] for c, k in p.blobs.items()}
                    three.append(float(np.linalg.norm(p.position - markers[i].centre)))
            for pair_points in result.per_pair.values():
                for p in pair_points:
                    owners = {truth[(c, p.color, k)] for c, k in p.blobs.items()}
                    if len(owners) == 1:
                        pair_errors.append(float(np.linalg.norm(p.position - markers[owners.pop()].centre)))
    assert len(three) > 100
    assert np.median(three) < np.median(pair_errors)


def test_wrist_and_thumb_told_apart_by_size_at_depth() -> None:
    """Undecided blobs of one colour: a thumb marker near and wrist markers far look alike
    in the image; at their triangulated depths they do not."""
    rng = np.random.default_rng(5)
    rig, cameras = random_rig(rng, (640, 480))
    markers = random_hand(rng, 800.0)
    near_thumb = [m for m in random_hand(rng, 380.0) if m.color == "yellow" and m.kind is MarkerKind.FINGER]
    markers = [m for m in markers if m.color != "yellow" or m.kind is MarkerKind.WRIST] + near_thumb
    detections, truth, _ = film_markers(cameras, markers, rng=rng, hidden=0.0)
    result = reconstruct(detections, rig, marker_radii_mm=RADII_MM)
    kinds = {}
    for p in result.points:
        if p.color == "yellow":
            (i,) = {truth[(c, p.color, k)] for c, k in p.blobs.items()}
            kinds[i] = p.kind
    assert len(kinds) == 7
    assert all(kinds[i] is markers[i].kind for i in kinds)
    # without the marker sizes nothing undecided is matched
    assert all(p.color != "yellow" for p in reconstruct(detections, rig).points)
