"""Joint angles and fingertip distances computed together, and the fast 3-vector cross."""

from __future__ import annotations

import numpy as np

from handle_app.core.hand.anatomy import Finger
from handle_app.core.hand.angles import _cross, angles_and_distances, fingertip_distances, joint_angles
from handle_app.core.hand.kinematics import chain_poses, frame1_to_ref, hand_kinematics, joint_centres_from_dh
from handle_app.core.hand.reconstruction import HandReconstructor
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.synth.glove_thresholds import glove_color_thresholds
from handle_app.core.synth.motions import Motion, motion_frames
from helpers.hand_markers import glove_points

DIMS = HandDimensions.thesis()


def test_cross_has_the_bits_of_numpy_cross() -> None:
    rng = np.random.default_rng(5)
    for _ in range(2000):
        u, v = rng.normal(size=3) * 10.0 ** rng.integers(-3, 4), rng.normal(size=3)
        assert _cross(u, v).tobytes() == np.cross(u, v).tobytes()


def test_together_equals_each_alone_and_the_kinematics_equal_the_chains() -> None:
    rng = np.random.default_rng(6)
    reconstructor = HandReconstructor(DIMS, glove_color_thresholds())
    frames = motion_frames(Motion.TIP_TO_TIP, 6, seed=3)
    for k, frame in enumerate(frames):
        # every other hand with a chain cut short: fewer angles, no ring tip distance
        drop = [("ring", "tip")] if k % 2 else []
        assert frame.pose is not None
        points, _, _ = glove_points(frame.pose, DIMS, rng, drop=drop)
        config = reconstructor.reconstruct(points, frame=frame.index)
        assert config.base_frame is not None
        angles, distances = angles_and_distances(config)
        assert angles == joint_angles(config) and distances == fingertip_distances(config)
        assert len(angles) >= 15 and len(distances) == (3 if k % 2 else 4)

        kinematics = hand_kinematics(config.base_frame, config.wrist_chain, config.chains)
        frame1 = frame1_to_ref(config.base_frame, config.wrist_chain)
        assert kinematics.frame1 is not None and np.array_equal(kinematics.frame1, frame1)
        for finger, chain in config.chains.items():
            expected = chain_poses(finger, frame1, chain) if chain else None
            assert expected is None or all(
                np.array_equal(a, b) for a, b in zip(kinematics.poses[finger], expected, strict=True)
            )
        centres = joint_centres_from_dh(config.base_frame, config.wrist_chain, config.chains)
        assert centres.keys() == kinematics.centres.keys()
        assert ("thumb", "tip") in centres and Finger.THUMB in kinematics.poses


def test_no_base_frame_gives_nothing() -> None:
    config = HandReconstructor(DIMS, glove_color_thresholds()).reconstruct([], frame=0)
    assert angles_and_distances(config) == ({}, {})
