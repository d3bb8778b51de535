"""Joint centres (thesis 4.4) against the synthetic skeleton."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.hand.reconstruction import HandReconstructor
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.synth.glove_thresholds import glove_color_thresholds
from handle_app.core.synth.motions import HAND_MOTIONS, Motion, motion_frames
from helpers.hand_markers import glove_points

DIMS = HandDimensions.thesis()


def _errors(motion: Motion, sigma: float) -> np.ndarray:
    rng = np.random.default_rng(21)
    reconstructor = HandReconstructor(DIMS, glove_color_thresholds())
    errors = []
    for frame in motion_frames(motion, 25, seed=7):
        assert frame.pose is not None
        points, _, skeleton = glove_points(frame.pose, DIMS, rng, sigma=sigma)
        config = reconstructor.reconstruct(points, frame=frame.index)
        truth = skeleton.named_centres()
        assert len(config.joint_centres) == 21
        errors += [np.linalg.norm(j.position - truth[(j.finger, j.name)]) for j in config.joint_centres]
    return np.array(errors)


@pytest.mark.parametrize("motion", sorted(HAND_MOTIONS))
def test_median_error_within_2_mm_with_noise(motion: Motion) -> None:
    errors = _errors(motion, 0.3)
    assert np.median(errors) <= 2.0
    assert np.percentile(errors, 95) <= 5.0


def test_exact_markers_give_nearly_exact_centres() -> None:
    errors = _errors(Motion.FIST, 0.0)
    assert np.median(errors) < 0.05
    assert errors.max() < 1.0
