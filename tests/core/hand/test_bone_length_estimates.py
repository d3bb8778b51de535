"""The bone-length tracker's cached estimates against a direct median of its samples."""

from __future__ import annotations

import numpy as np

from handle_app.core.hand.anatomy import Finger
from handle_app.core.hand.bone_lengths import BoneLengthTracker
from handle_app.core.session.hand_dimensions import HandDimensions

DIMS = HandDimensions.thesis()


def _expected(tracker: BoneLengthTracker, finger: Finger, history: list[np.ndarray]) -> np.ndarray:
    """np.median over the accepted samples in the window, clipped, else the anchor."""
    out = []
    for k, bone in enumerate(finger.bones):
        anchor = tracker.anchor[(finger, bone)]
        accepted = [h[k] for h in history if abs(h[k] - anchor) <= tracker.max_relative_deviation * anchor]
        accepted = accepted[-tracker.window :]
        if len(accepted) < tracker.min_samples:
            out.append(anchor)
            continue
        low, high = (
            anchor * (1 - tracker.max_relative_deviation),
            anchor * (1 + tracker.max_relative_deviation),
        )
        out.append(float(np.clip(np.median(accepted), low, high)))
    return np.array(out)


def test_estimates_follow_every_update() -> None:
    tracker = BoneLengthTracker.from_dimensions(DIMS, window=9, min_samples=3)
    finger = Finger.MIDDLE
    anchor = np.array([tracker.anchor[(finger, b)] for b in finger.bones])
    rng = np.random.default_rng(4)
    history: list[np.ndarray] = []
    for step in range(40):
        measured = anchor * rng.uniform(0.8, 1.2, 4)  # some outside the accepted window
        if step % 7 == 0:
            measured[1] = np.nan
        tracker.update(finger, measured)
        history.append(measured)
        np.testing.assert_array_equal(tracker.lengths(finger), _expected(tracker, finger, history))
        np.testing.assert_array_equal(tracker.lengths(finger), tracker.lengths(finger))  # cached: same


def test_returned_lengths_are_copies() -> None:
    tracker = BoneLengthTracker.from_dimensions(DIMS)
    lengths = tracker.lengths(Finger.THUMB)
    lengths[:] = 0.0
    assert np.all(tracker.lengths(Finger.THUMB) > 0)


def test_rejected_updates_keep_the_estimate() -> None:
    tracker = BoneLengthTracker.from_dimensions(DIMS, min_samples=1)
    before = tracker.lengths(Finger.INDEX)
    assert tracker.update(Finger.INDEX, before * 2.0) == 0
    np.testing.assert_array_equal(tracker.lengths(Finger.INDEX), before)
