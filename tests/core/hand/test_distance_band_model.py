"""The flattened distance-band model against a segment-by-segment evaluation (the
module doc's planar marker model written out directly), and its cache."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.hand import assignment as asg
from handle_app.core.hand.anatomy import FINGERS, Finger
from handle_app.core.hand.assignment import AssignmentOptions, DistanceBandModel, distance_bands
from handle_app.core.hand.limits import THESIS_LIMITS
from handle_app.core.session.hand_dimensions import HandDimensions

DIMS = HandDimensions.thesis()


def _reference_bands(finger: Finger, lengths: np.ndarray, options: AssignmentOptions) -> dict:
    """One meshgrid per segment, as the model doc describes it."""
    margin = np.radians(options.angle_margin_deg)
    radii = asg.marker_offsets(finger, DIMS)
    joints = finger.marker_joints
    out = {}
    for i in range(-1, len(joints) - 1):
        for j in (i + 1, i + 2):
            if j >= len(joints):
                continue
            if i < 0:
                r1, b1 = 0.0, np.zeros(1)
            else:
                r1 = float(radii[i])
                b1 = asg._joint_half_angles(finger, joints[i], THESIS_LIMITS, margin, distal=False)
            r2 = float(radii[j])
            b2 = asg._joint_half_angles(finger, joints[j], THESIS_LIMITS, margin, distal=True)
            mids = (
                np.zeros(1) if j == i + 1 else asg._mid_angles(finger, joints[i + 1], THESIS_LIMITS, margin)
            )
            B1, P, B2 = np.meshgrid(b1, mids, b2, indexing="ij")
            l1 = lengths[i + 1]
            l2 = lengths[j] if j == i + 2 else 0.0
            jx = l1 + l2 * np.cos(P)
            jz = -l2 * np.sin(P)
            mx = jx + r2 * (np.sin(B2) * np.cos(P) + np.cos(B2) * np.sin(P))
            mz = jz + r2 * (np.sin(B2) * -np.sin(P) + np.cos(B2) * np.cos(P))
            d = np.hypot(mx + r1 * np.sin(B1), mz - r1 * np.cos(B1))
            out[(i, j)] = (
                float(d.min()) - options.distance_tolerance,
                float(d.max()) + options.distance_tolerance,
            )
    return out


@pytest.mark.parametrize("finger", FINGERS)
def test_bands_equal_the_segment_by_segment_model(finger: Finger) -> None:
    rng = np.random.default_rng(int(finger.number))
    options = AssignmentOptions()
    model = DistanceBandModel(finger, DIMS, options=options)
    for _ in range(20):
        lengths = rng.uniform(5.0, 80.0, 4)
        bands = model.bands(lengths)
        reference = _reference_bands(finger, lengths, options)
        assert set(bands) == set(reference)
        for key, (low, high) in reference.items():
            assert bands[key].low == low and bands[key].high == high  # same operations: same bits


def test_options_and_function_agree() -> None:
    options = AssignmentOptions(distance_tolerance=2.0, angle_margin_deg=0.0)
    lengths = np.array([45.0, 40.0, 25.0, 18.0])
    model = DistanceBandModel(Finger.INDEX, DIMS, options=options)
    assert model.bands(lengths) == distance_bands(Finger.INDEX, lengths, DIMS, options=options)
    reference = _reference_bands(Finger.INDEX, lengths, options)
    assert {k: (b.low, b.high) for k, b in model.bands(lengths).items()} == reference


def test_cached_bands_follow_the_lengths_and_are_not_shared() -> None:
    model = DistanceBandModel(Finger.RING, DIMS)
    first = np.array([50.0, 40.0, 26.0, 20.0])
    bands = model.bands(first)
    bands.clear()  # a caller's dict: the cache is not affected
    assert model.bands(first) == distance_bands(Finger.RING, first, DIMS)
    longer = first * 1.1
    assert model.bands(longer) == distance_bands(Finger.RING, longer, DIMS)
    assert model.bands(longer) != model.bands(first)
