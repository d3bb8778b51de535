"""The hand stage's shortcuts against the plain code they stand in for.

The references below are the hand stage as first written (an exhaustive assignment
search, the joint-centre iteration on the vector helpers, one SVD per finger, DH
frames by 4x4 matrix products); the fast code must give the same labels and, to
rounding, the same numbers.
"""

from __future__ import annotations

import math
from itertools import pairwise

import numpy as np
import pytest

from handle_app.core.hand import vec3 as v
from handle_app.core.hand.anatomy import FINGERS, Finger
from handle_app.core.hand.assignment import (
    AssignmentOptions,
    ChainAssignment,
    DistanceBand,
    DistanceBandModel,
    assign_finger,
    band_limits,
    choose_labelling,
    distance_bands,
    marker_offsets,
)
from handle_app.core.hand.dh import FrameKind, finger_chain, frame_specs
from handle_app.core.hand.joint_centres import (
    CONVERGED_MM,
    MAX_ITERATIONS,
    finger_joint_centres,
    fingers_joint_centres,
    neutral_thumb_axis_base,
)
from handle_app.core.hand.reconstruction import HandReconstructor
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.session.output import DHFrame
from handle_app.core.stereo.points import MarkerPoint
from handle_app.core.synth.glove import finger_marker_positions
from handle_app.core.synth.glove_thresholds import glove_color_thresholds
from handle_app.core.synth.motions import HAND_MOTIONS, motion_frames
from handle_app.core.synth.skeleton import HandSkeleton, hand_skeleton
from helpers.hand_markers import glove_points

DIMS = HandDimensions.thesis()


@pytest.fixture(scope="module")
def skeletons() -> list[HandSkeleton]:
    out = []
    for motion in sorted(HAND_MOTIONS):
        for frame in motion_frames(motion, 12, seed=3):
            assert frame.pose is not None
            out.append(hand_skeleton(frame.pose, DIMS))
    return out


def _finger_markers(skeleton: HandSkeleton, finger: Finger) -> np.ndarray:
    """(4, 3) the finger's glove markers, wrist outwards."""
    positions = finger_marker_positions(skeleton, DIMS)
    by_joint = {m.joint: p for m, p in positions.items() if m.finger == finger.value}
    return np.array([by_joint[j] for j in finger.marker_joints])


# -- the distance bands ---------------------------------------------------------------


@pytest.mark.parametrize("finger", FINGERS)
def test_kept_band_ends_follow_drifting_lengths_exactly(finger: Finger) -> None:
    rng = np.random.default_rng(finger.number)
    model = DistanceBandModel(finger, DIMS)
    anchor = np.array([DIMS.bone_length(finger, b) for b in finger.bones])
    lengths = anchor.copy()
    kept_used = 0
    for step in range(300):
        lengths = np.clip(lengths + rng.normal(0.0, 0.03, 4), 0.85 * anchor, 1.15 * anchor)
        if step % 97 == 50:
            lengths = anchor * rng.uniform(0.85, 1.15, 4)  # a jump: evaluated afresh
        kept = model._kept
        bands = model.bands(lengths)
        kept_used += model._kept is kept
        assert bands == distance_bands(finger, lengths, DIMS)  # a fresh model: every grid value
        assert model.limits(lengths) == band_limits(bands)
    assert kept_used > 200  # the kept grid values decided most of them


def test_limits_of_new_lengths_are_the_bands_limits() -> None:
    model = DistanceBandModel(Finger.MIDDLE, DIMS)
    for lengths in (np.array([50.0, 45.0, 28.0, 20.0]), np.array([52.0, 44.0, 27.0, 21.0])):
        limits = model.limits(lengths)
        bands = distance_bands(Finger.MIDDLE, lengths, DIMS)
        assert limits == {k: (b.low, b.high, b.centre, b.half_width) for k, b in bands.items()}


# -- the assignment search ----------------------------------------------------------------


def _reference_assign(
    finger: Finger,
    points: np.ndarray,
    ru_centre: np.ndarray,
    bands: dict[tuple[int, int], DistanceBand],
    options: AssignmentOptions,
) -> ChainAssignment:
    """The exhaustive search of every hypothesis, without pruning."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    n = len(pts)
    if n == 0:
        return ChainAssignment(finger, (), reason="no marker of its colour was reconstructed")
    if n > options.max_candidates:
        return ChainAssignment(
            finger, (), reason=f"{n} points of its colour (at most {options.max_candidates} are searched)"
        )
    root = np.asarray(ru_centre, dtype=np.float64).reshape(3)
    cos_max_turn = float(np.cos(np.radians(options.max_turn_deg)))
    n_slots = len(finger.marker_joints)
    nodes_array = np.vstack([pts, root[None, :]])
    nodes = nodes_array.tolist()
    dist = np.linalg.norm(nodes_array[:, None, :] - nodes_array[None, :, :], axis=2).tolist()
    limits = {key: (b.low, b.high, b.centre, b.half_width) for key, b in bands.items()}

    def turn_ok(before: int, last: int, j: int) -> bool:
        a, b, c = nodes[before], nodes[last], nodes[j]
        dot = (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]) + (b[2] - a[2]) * (c[2] - b[2])
        denom = dist[before][last] * dist[last][j]
        return denom > 0.0 and dot / denom >= cos_max_turn

    found: list[tuple[tuple[int, ...], float]] = []

    def extend(slots: tuple[int, ...], cost: float, gap: bool) -> None:
        found.append((slots, cost))
        s = len(slots)
        if s == n_slots:
            return
        assigned = [(k, p) for k, p in enumerate(slots) if p >= 0]
        last_slot, last = assigned[-1] if assigned else (-1, n)
        band = limits.get((last_slot, s))
        if band is not None:
            low, high, centre, half_width = band
            used = {p for _, p in assigned}
            before = assigned[-2][1] if len(assigned) >= 2 else n
            for j in range(n):
                if j in used:
                    continue
                d = dist[last][j]
                if not low <= d <= high:
                    continue
                if assigned and not turn_ok(before, last, j):
                    continue
                extend((*slots, j), cost + ((d - centre) / half_width) ** 2, gap)
        if not gap and s < n_slots - 1:
            extend((*slots, -1), cost, True)

    extend((), 0.0, False)

    counted = [(slots, cost, sum(1 for p in slots if p >= 0)) for slots, cost in found]
    return choose_labelling(finger, counted, n_points=n, options=options)


@pytest.mark.parametrize("finger", FINGERS)
def test_pruned_assignment_equals_the_exhaustive_search(
    skeletons: list[HandSkeleton], finger: Finger
) -> None:
    rng = np.random.default_rng(40 + finger.number)
    options = AssignmentOptions()
    anchor = np.array([DIMS.bone_length(finger, b) for b in finger.bones])
    outcomes = set()
    for skeleton in skeletons:
        markers = _finger_markers(skeleton, finger) + rng.normal(0.0, 0.5, (4, 3))
        keep = [k for k in range(4) if rng.random() > 0.2]  # missing markers
        spurious = markers[rng.integers(0, 4, int(rng.integers(0, 3)))] + rng.normal(0.0, 12.0, (1, 3))
        points = np.vstack([markers[keep], spurious.reshape(-1, 3)])[
            rng.permutation(len(keep) + len(spurious))
        ]
        bands = distance_bands(finger, anchor * rng.uniform(0.9, 1.1, 4), DIMS)
        got = assign_finger(finger, points, skeleton.wrist_centre, bands, options=options)
        assert got == _reference_assign(finger, points, skeleton.wrist_centre, bands, options)
        outcomes.add((len(got.indices), got.ambiguous))
    assert len(outcomes) >= 3  # complete, shortened and ambiguous chains were compared


# -- the joint centres ----------------------------------------------------------------------


def _reference_axis(
    finger: Finger, m: np.ndarray, root: np.ndarray, base2ref: np.ndarray, min_plane_spread: float
) -> tuple[np.ndarray, bool]:
    R = base2ref[:3, :3]
    points = v.rows(m)
    if finger is Finger.THUMB:
        prior_base = neutral_thumb_axis_base()
        prior = v.vec3(R @ (prior_base / np.linalg.norm(prior_base)))
        plane_points = points[1:] if len(points) == 4 else points
    else:
        prior = v.vec3(R[:, 1])
        plane_points = points
    direction = v.unit(v.sub(points[-1], v.vec3(root)))
    if len(plane_points) >= 3:
        k = len(plane_points)
        mean = v.vec3(sum(c) / k for c in zip(*plane_points, strict=True))
        _, s, vt = np.linalg.svd(np.array([v.sub(p, mean) for p in plane_points]))
        if float(s[1]) / math.sqrt(k) >= min_plane_spread:
            axis = vt[2]
            sign = v.dot(v.vec3(axis), prior)
            if finger is Finger.THUMB:
                segments = [v.sub(b, a) for a, b in pairwise(plane_points)]
                bend = sum(v.dot(v.cross(v.unit(p), v.unit(q)), v.vec3(axis)) for p, q in pairwise(segments))
                if abs(bend) > 0.1:
                    sign = bend
            return (axis if sign >= 0.0 else -axis), True
    return np.array(v.unit(v.sub(prior, v.scale(direction, v.dot(prior, direction))))), False


def _reference_centres(
    finger: Finger, m: np.ndarray, offsets: np.ndarray, root: np.ndarray, axis: np.ndarray
) -> tuple[np.ndarray, int]:
    """The fixed-point iteration on the vector helpers, normals function and all."""
    markers = v.rows(m)
    root_v, axis_v = v.vec3(root), v.vec3(axis)
    offs = [float(o) for o in offsets[: len(markers)]]

    def normals(centres: list[v.Vec3]) -> list[v.Vec3]:
        chain = [root_v, *centres]
        bones = [v.unit(v.sub(chain[k + 1], chain[k])) for k in range(len(centres))]
        out = []
        for k in range(len(centres)):
            u_out = bones[k + 1] if k + 1 < len(centres) else None
            if k == 3:
                direction = bones[k]
            elif finger is Finger.THUMB and k == 0:
                direction = u_out if u_out is not None else bones[k]
            else:
                direction = bones[k] if u_out is None else v.unit(v.add(bones[k], u_out))
            out.append(v.unit(v.cross(direction, axis_v)))
        return out

    def centres_for(ns: list[v.Vec3]) -> list[v.Vec3]:
        return [v.sub(p, v.scale(n, o)) for p, n, o in zip(markers, ns, offs, strict=True)]

    centres = centres_for(normals(markers))
    iterations = 0
    for iterations in range(1, MAX_ITERATIONS + 1):  # noqa: B007
        updated = centres_for(normals(centres))
        steps = [v.norm(v.sub(a, b)) for a, b in zip(updated, centres, strict=True)]
        change = math.inf if any(math.isnan(s) for s in steps) else max(steps)
        centres = updated
        if change < CONVERGED_MM:
            break
    return np.array(centres), iterations


@pytest.mark.parametrize("finger", FINGERS)
@pytest.mark.parametrize("m", [1, 2, 3, 4])
def test_joint_centres_equal_the_vector_helper_iteration(
    skeletons: list[HandSkeleton], finger: Finger, m: int
) -> None:
    rng = np.random.default_rng(60 + 5 * m + finger.number)
    offsets = marker_offsets(finger, DIMS)
    for skeleton in skeletons:
        markers = (_finger_markers(skeleton, finger) + rng.normal(0.0, 0.3, (4, 3)))[:m]
        root, base2ref = skeleton.wrist_centre, skeleton.base2ref
        got = finger_joint_centres(finger, markers, offsets, root, base2ref, thumb_prior_base=None)
        axis, fitted = _reference_axis(finger, markers, root, base2ref, 1.5)
        assert got.axis_from_plane == fitted
        np.testing.assert_allclose(got.axis, axis, rtol=0, atol=1e-12)
        centres, iterations = _reference_centres(finger, markers, offsets, root, got.axis)
        np.testing.assert_array_equal(got.centres, centres)  # the same operations: the same bits
        assert got.iterations == iterations


def test_all_fingers_at_once_equal_one_by_one(skeletons: list[HandSkeleton]) -> None:
    rng = np.random.default_rng(70)
    offsets = {f: marker_offsets(f, DIMS) for f in FINGERS}
    for skeleton in skeletons[::4]:
        markers = {
            f: (_finger_markers(skeleton, f) + rng.normal(0.0, 0.3, (4, 3)))[: int(rng.integers(1, 5))]
            for f in FINGERS
        }
        together = fingers_joint_centres(markers, offsets, skeleton.wrist_centre, skeleton.base2ref)
        assert list(together) == list(markers)
        for f, labelled in markers.items():
            alone = finger_joint_centres(f, labelled, offsets[f], skeleton.wrist_centre, skeleton.base2ref)
            np.testing.assert_array_equal(together[f].centres, alone.centres)
            np.testing.assert_array_equal(together[f].axis, alone.axis)


def test_a_chain_of_no_or_five_markers_is_refused(skeletons: list[HandSkeleton]) -> None:
    skeleton = skeletons[0]
    offsets = marker_offsets(Finger.RING, DIMS)
    for markers in (np.zeros((0, 3)), np.zeros((5, 3))):
        with pytest.raises(ValueError, match="a chain has 1 to 4"):
            finger_joint_centres(Finger.RING, markers, offsets, skeleton.wrist_centre, skeleton.base2ref)


# -- the DH chain ------------------------------------------------------------------------


@pytest.mark.parametrize("finger", FINGERS)
def test_dh_chain_equals_the_matrix_products(skeletons: list[HandSkeleton], finger: Finger) -> None:
    for skeleton in skeletons:
        centres = skeleton.chain(finger)[1:]  # the joint centres after the RU centre
        frame1 = skeleton.base2ref @ DHFrame(1, 0.3, 0.0, 0.0, math.pi / 2).matrix()
        got = finger_chain(finger, frame1, centres)
        T = frame1.copy()
        for spec, frame in zip(frame_specs(finger), got, strict=False):
            x, y, z, _ = np.linalg.inv(T) @ np.append(centres[spec.target], 1.0)
            assert frame.theta == pytest.approx(math.atan2(y, x), abs=1e-9)
            if spec.kind is FrameKind.REACH:
                assert (frame.d, frame.a) == pytest.approx((z, math.hypot(x, y)), abs=1e-9)
            T = T @ frame.matrix()


# -- the reconstructor's input ---------------------------------------------------------------


def test_points_without_three_numbers_are_dropped_not_fatal(skeletons: list[HandSkeleton]) -> None:
    frame = motion_frames(sorted(HAND_MOTIONS)[0], 1, seed=1)[0]
    assert frame.pose is not None
    points, _, _ = glove_points(frame.pose, DIMS, np.random.default_rng(2))
    bad = [
        MarkerPoint(np.array([1.0, 2.0, 3.0, 4.0]), "red", points[0].kind, frozenset({1})),
        MarkerPoint(np.array([1.0, 2.0]), "red", points[0].kind, frozenset({1})),
        MarkerPoint(np.array([np.nan, 2.0, 3.0]), "red", points[0].kind, frozenset({1})),
    ]
    reconstructor = HandReconstructor(DIMS, glove_color_thresholds())
    config = reconstructor.reconstruct([*points[:5], *bad, *points[5:]], frame=3)
    assert config.model_complete
    assert any("3 point(s) without a finite 3D position" in p.message for p in config.problems)
    assert len(config.markers) == 23
