"""HandPose: the 26 DOF, limits, interpolation."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.hand.anatomy import Finger
from handle_app.core.hand.limits import JOINT_DOFS, THESIS_LIMITS, dof
from handle_app.core.hand.pose import (
    FINGERS_UP_FOREARM2REF,
    HandPose,
    interpolate,
    rotation_about,
    rotation_z,
)


def test_rest_pose_is_flat_and_within_limits():
    pose = HandPose.rest()
    assert pose.within_limits()
    assert pose.vector().shape == (26,)
    for finger in (Finger.INDEX, Finger.MIDDLE, Finger.RING, Finger.LITTLE):
        assert all(pose.flexion(finger, j) == 0.0 for j in finger.joints)
    assert pose.flexion(Finger.THUMB, "mcp") > 0.0  # thesis 4.2.1 constraint 2
    assert np.allclose(pose.forearm2ref, FINGERS_UP_FOREARM2REF)
    assert np.linalg.det(FINGERS_UP_FOREARM2REF) == pytest.approx(1.0)


def test_replace_and_accessors():
    key = dof(Finger.RING, "mcp")
    pose = HandPose.rest().replace({key: 0.5}, wrist_position=np.array([1.0, 2.0, 3.0]))
    assert pose.flexion(Finger.RING, "mcp") == 0.5
    assert pose.as_dict()[key] == 0.5
    assert np.array_equal(pose.wrist_position, [1.0, 2.0, 3.0])
    assert pose.abduction(None, "ru") == 0.0


def test_clipped_brings_a_pose_into_limits():
    angles = np.full(len(JOINT_DOFS), 3.0)
    pose = HandPose(angles=angles)
    assert not pose.within_limits()
    assert len(pose.violations()) == len(JOINT_DOFS)
    clipped = pose.clipped()
    assert clipped.within_limits()
    assert np.allclose(clipped.angles, THESIS_LIMITS.upper)


def test_forearm2ref_must_be_a_rotation():
    with pytest.raises(ValueError, match="rotation"):
        HandPose(forearm2ref=np.diag([1.0, 1.0, -1.0]))


def test_interpolate_endpoints_and_midpoint():
    a = HandPose.rest()
    R = rotation_about(np.array([1.0, 1.0, 0.0]), 0.8) @ a.forearm2ref
    b = a.replace({dof(Finger.INDEX, "pip"): 1.0}, wrist_position=a.wrist_position + 10.0, forearm2ref=R)
    assert np.allclose(interpolate(a, b, 0.0).forearm2ref, a.forearm2ref)
    assert np.allclose(interpolate(a, b, 1.0).forearm2ref, b.forearm2ref)
    mid = interpolate(a, b, 0.5)
    assert mid.flexion(Finger.INDEX, "pip") == pytest.approx(0.5)
    assert np.allclose(mid.wrist_position, a.wrist_position + 5.0)
    assert np.allclose(mid.forearm2ref, rotation_about(np.array([1.0, 1.0, 0.0]), 0.4) @ a.forearm2ref)
    half_turn = a.replace(forearm2ref=rotation_z(np.pi) @ a.forearm2ref)
    quarter = interpolate(a, half_turn, 0.5).forearm2ref
    assert np.allclose(quarter @ quarter.T, np.eye(3))
