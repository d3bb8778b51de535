"""Forward kinematics: bone lengths, the base frame, dorsal directions, signs."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.hand.anatomy import FINGERS, Finger, Handedness
from handle_app.core.hand.limits import JOINT_DOFS, THESIS_LIMITS, dof
from handle_app.core.hand.pose import HandPose, rotation_about
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.synth.skeleton import hand_skeleton

DIMS = HandDimensions.thesis()


def random_poses(n: int, seed: int = 7) -> list[HandPose]:
    rng = np.random.default_rng(seed)
    poses = []
    for _ in range(n):
        R = rotation_about(rng.normal(size=3), rng.uniform(0, np.pi))
        angles = rng.uniform(THESIS_LIMITS.lower, THESIS_LIMITS.upper)
        poses.append(
            HandPose(np.array([*rng.uniform(-200, 200, size=2), 600.0 + rng.uniform(-200, 200)]), R, angles)
        )
    return poses


@pytest.mark.parametrize("pose", [HandPose.rest(), *random_poses(25)])
def test_bone_lengths_are_table_4_7_for_any_pose(pose: HandPose):
    skeleton = hand_skeleton(pose, DIMS)
    for finger in FINGERS:
        chain = skeleton.chain(finger)
        lengths = np.linalg.norm(np.diff(chain, axis=0), axis=1)
        expected = [DIMS.bone_length(finger, b) for b in finger.bones]
        assert lengths == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("pose", [HandPose.rest(), *random_poses(10, seed=3)])
def test_base_frame_is_orthonormal_right_handed_and_at_the_wrist(pose: HandPose):
    skeleton = hand_skeleton(pose, DIMS)
    base2ref = skeleton.base2ref
    R = base2ref[:3, :3]
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert np.array_equal(base2ref[3], [0.0, 0.0, 0.0, 1.0])
    assert np.allclose(skeleton.wrist_centre, pose.wrist_position)
    # thesis 4.4 / 4.6.1: the wrist joint is wrist_offset towards the hand (X) and
    # ru radius + wrist marker radius below (-Z, dorsal is +Z) the fixture's point
    below = (DIMS.wrist_diameter + DIMS.wrist_marker_diameter) / 2.0
    expected = skeleton.fixture_point + DIMS.wrist_offset * R[:, 0] - below * R[:, 2]
    assert np.allclose(skeleton.wrist_centre, expected)
    assert below == pytest.approx(28.5)


def test_base_frame_axes_point_to_the_hand_the_thumb_and_the_back():
    skeleton = hand_skeleton(HandPose.rest(), DIMS)
    R = skeleton.base2ref[:3, :3]
    ru = skeleton.wrist_centre
    middle_mcp = skeleton.centres[(Finger.MIDDLE, "mcp")] - ru
    assert np.dot(middle_mcp, R[:, 0]) > 0.99 * np.linalg.norm(middle_mcp)  # X towards the hand
    thumb_vs_little = skeleton.centres[(Finger.THUMB, "tip")] - skeleton.centres[(Finger.LITTLE, "tip")]
    assert np.dot(thumb_vs_little, R[:, 1]) > 100.0  # Y radial
    for finger in FINGERS[1:]:  # flat fingers: dorsal is base Z
        for joint in finger.marker_joints:
            assert np.dot(skeleton.dorsal[(finger, joint)], R[:, 2]) > 0.99
    # the rest pose faces camera 2 with its back, fingers up
    assert R[:, 2] == pytest.approx([0.0, 0.0, -1.0])
    assert R[:, 0] == pytest.approx([0.0, -1.0, 0.0])


def test_mcp_row_is_fanned_across_the_palm_and_the_thumb_cmc_is_radial_and_palmar():
    skeleton = hand_skeleton(HandPose.rest(), DIMS)
    R = skeleton.palm2ref[:3, :3]
    ru = skeleton.wrist_centre
    local = {k: R.T @ (p - ru) for k, p in skeleton.centres.items()}
    ys = [local[(f, "mcp")][1] for f in FINGERS[1:]]
    assert ys == sorted(ys, reverse=True)  # index (radial) .. little (ulnar)
    gaps = -np.diff(ys)
    assert np.all(gaps > 14.0) and np.all(gaps < 25.0)
    cmc = local[(Finger.THUMB, "cmc")]
    assert cmc[1] > ys[0]  # radial of the index MCP
    assert cmc[2] < -5.0  # palmar


@pytest.mark.parametrize("pose", [HandPose.rest(), *random_poses(10, seed=5)])
def test_dorsal_directions_are_bisector_normals(pose: HandPose):
    skeleton = hand_skeleton(pose, DIMS)
    for finger in FINGERS:
        chain = skeleton.chain(finger)
        for k, joint in enumerate(finger.marker_joints):
            n = skeleton.dorsal[(finger, joint)]
            assert np.linalg.norm(n) == pytest.approx(1.0)
            u_in = chain[k + 1] - chain[k]
            u_in /= np.linalg.norm(u_in)
            if joint == "tip":
                assert np.dot(n, u_in) == pytest.approx(0.0, abs=1e-9)
                continue
            u_out = chain[k + 2] - chain[k + 1]
            u_out /= np.linalg.norm(u_out)
            axis = skeleton.flexion_axes[(finger, joint)]
            assert np.dot(n, axis) == pytest.approx(0.0, abs=1e-9)
            assert np.dot(u_out, axis) == pytest.approx(0.0, abs=1e-9)
            if finger is Finger.THUMB and joint == "cmc":  # thesis 4.4 step 6
                assert np.dot(n, u_out) == pytest.approx(0.0, abs=1e-9)
            else:
                assert np.dot(n, u_in + u_out) == pytest.approx(0.0, abs=1e-9)


def test_half_angle_rule_of_thesis_4_4():
    theta = np.radians(80.0)
    pose = HandPose.rest().replace({dof(Finger.MIDDLE, "pip"): theta})
    skeleton = hand_skeleton(pose, DIMS)
    Z = skeleton.palm2ref[:3, 2]
    n = skeleton.dorsal[(Finger.MIDDLE, "pip")]
    assert np.degrees(np.arccos(np.dot(n, Z))) == pytest.approx(40.0)


@pytest.mark.parametrize("finger", FINGERS)
def test_flexion_moves_the_fingertip_palmar(finger: Finger):
    rest = HandPose.rest()
    base = hand_skeleton(rest, DIMS)
    for joint in finger.joints:
        key = dof(finger, joint)
        flexed = hand_skeleton(rest.replace({key: rest.angle(finger, joint) + 0.3}), DIMS)
        move = flexed.centres[(finger, "tip")] - base.centres[(finger, "tip")]
        assert np.dot(move, base.dorsal[(finger, joint)]) < -1.0, joint
    if finger is not Finger.THUMB:  # and towards the palm of the hand
        Z = base.palm2ref[:3, 2]
        curled = rest.replace({dof(finger, j): 1.0 for j in finger.joints})
        tip = hand_skeleton(curled, DIMS).centres[(finger, "tip")]
        assert np.dot(tip - base.wrist_centre, Z) < -50.0


def test_wrist_flexion_and_radial_deviation_signs():
    rest = HandPose.rest()
    base = hand_skeleton(rest, DIMS)
    R = base.base2ref[:3, :3]
    tip = base.centres[(Finger.MIDDLE, "tip")]
    flexed = hand_skeleton(rest.replace({dof(None, "ru"): 0.5}), DIMS).centres[(Finger.MIDDLE, "tip")]
    assert np.dot(flexed - tip, R[:, 2]) < -50.0  # palmar
    key = JOINT_DOFS[1]
    deviated = hand_skeleton(rest.replace({key: 0.3}), DIMS).centres[(Finger.MIDDLE, "tip")]
    assert np.dot(deviated - tip, R[:, 1]) > 30.0  # radial
    # the fixture does not move with the hand
    assert np.allclose(hand_skeleton(rest.replace({key: 0.3}), DIMS).fixture_point, base.fixture_point)


def test_named_centres_use_session_names():
    names = hand_skeleton(HandPose.rest(), DIMS).named_centres()
    assert ("wrist", "ru") in names
    assert ("thumb", "cmc") in names and ("little", "tip") in names
    assert len(names) == 21


@pytest.mark.parametrize("pose", [HandPose.rest(), *random_poses(10, seed=5)])
def test_a_left_hand_is_the_right_ones_mirror_image(pose: HandPose):
    right = hand_skeleton(pose, DIMS)
    left = hand_skeleton(pose, DIMS, Handedness.LEFT)
    assert np.array_equal(left.base2ref, right.base2ref)  # the format's frame: Y = Z x X, ulnar here
    R, ru = right.base2ref[:3, :3], right.wrist_centre
    flip = np.array([1.0, -1.0, 1.0])
    for key, p in right.centres.items():
        assert np.allclose(R.T @ (left.centres[key] - ru), flip * (R.T @ (p - ru)))
        assert np.allclose(R.T @ left.dorsal[key], flip * (R.T @ right.dorsal[key]))
    for finger in FINGERS:
        lengths = np.linalg.norm(np.diff(left.chain(finger), axis=0), axis=1)
        assert lengths == pytest.approx([DIMS.bone_length(finger, b) for b in finger.bones], abs=1e-9)
    assert np.allclose(left.fixture_point, right.fixture_point)
    palm = left.palm2ref[:3, :3]
    assert np.linalg.det(palm) == pytest.approx(1.0) and np.allclose(palm.T @ palm, np.eye(3))


def test_a_left_hands_thumb_is_on_the_base_frames_minus_y_and_flexion_stays_palmar():
    left = hand_skeleton(HandPose.rest(), DIMS, Handedness.LEFT)
    R, ru = left.base2ref[:3, :3], left.wrist_centre
    thumb_vs_little = left.centres[(Finger.THUMB, "tip")] - left.centres[(Finger.LITTLE, "tip")]
    assert np.dot(thumb_vs_little, R[:, 1]) < -50.0
    rest = HandPose.rest()
    flexed = hand_skeleton(rest.replace({dof(Finger.INDEX, "pip"): 0.6}), DIMS, Handedness.LEFT)
    moved = flexed.centres[(Finger.INDEX, "tip")] - left.centres[(Finger.INDEX, "tip")]
    assert np.dot(moved, R[:, 2]) < -5.0  # towards the palm (-Z), as on a right hand
    axis = left.flexion_axes[(Finger.INDEX, "pip")]
    bone = left.centres[(Finger.INDEX, "dip")] - left.centres[(Finger.INDEX, "pip")]
    turned = rotation_about(axis, 0.6) @ bone  # positive flexion about the axis: palmar
    assert np.dot(turned - bone, left.dorsal[(Finger.INDEX, "pip")]) < 0.0
    assert np.linalg.norm(ru - rest.wrist_position) == pytest.approx(0.0)
