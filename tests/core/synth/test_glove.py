"""The glove: markers on the joints' dorsal side, the wrist fixture, colours, occluders."""

from __future__ import annotations

import colorsys
import itertools

import numpy as np
import pytest

from handle_app.core.hand.anatomy import FINGERS, WRIST_MARKERS, Finger
from handle_app.core.hand.base_frame import base_frame_from_fixture
from handle_app.core.hand.limits import THESIS_LIMITS
from handle_app.core.hand.pose import HandPose, rotation_about
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.synth.glove import (
    FIXTURE_APEX,
    GLOVE_COLORS,
    finger_marker_positions,
    glove_marker_positions,
    glove_scene,
    srgb_encode,
    wrist_marker_positions,
)
from handle_app.core.synth.scene import Box, Capsule, MarkerId, Scene
from handle_app.core.synth.skeleton import hand_skeleton

DIMS = HandDimensions.thesis()


def capsule_distance(point: np.ndarray, capsule: Capsule) -> float:
    """Signed distance from ``point`` to the capsule's surface (negative inside)."""
    a, b = capsule.p0, capsule.p1
    ab = b - a
    t = 0.0 if not ab.any() else float(np.clip(np.dot(point - a, ab) / np.dot(ab, ab), 0.0, 1.0))
    return float(np.linalg.norm(point - (a + t * ab))) - capsule.radius


def box_distance(point: np.ndarray, box: Box) -> float:
    """Signed distance from ``point`` to the box's surface (negative inside)."""
    R, t = box.box2ref[:3, :3], box.box2ref[:3, 3]
    q = np.abs(R.T @ (point - t)) - box.half_extents
    return float(np.linalg.norm(np.maximum(q, 0.0)) + min(float(q.max()), 0.0))


def worst_marker_penetration(scene: Scene) -> tuple[float, str]:
    """Smallest (most negative) gap in mm between a marker sphere and an occluder."""
    worst, what = np.inf, ""
    for sphere in scene.spheres:
        for k, capsule in enumerate(scene.capsules):
            gap = capsule_distance(sphere.centre, capsule) - sphere.radius
            if gap < worst:
                worst, what = gap, f"{sphere.marker} in capsule {k}"
        for k, box in enumerate(scene.boxes):
            gap = box_distance(sphere.centre, box) - sphere.radius
            if gap < worst:
                worst, what = gap, f"{sphere.marker} in box {k}"
    return float(worst), what


def random_pose(rng: np.random.Generator) -> HandPose:
    R = rotation_about(rng.normal(size=3), rng.uniform(0, np.pi))
    return HandPose(
        np.array([*rng.uniform(-100, 100, 2), 600.0 + rng.uniform(-100, 100)]),
        R,
        rng.uniform(THESIS_LIMITS.lower, THESIS_LIMITS.upper),
    )


@pytest.mark.parametrize("seed", range(8))
def test_marker_sits_joint_radius_plus_marker_radius_from_its_joint_centre(seed: int):
    pose = HandPose.rest() if seed == 0 else random_pose(np.random.default_rng(seed))
    skeleton = hand_skeleton(pose, DIMS)
    markers = finger_marker_positions(skeleton, DIMS)
    assert len(markers) == 20
    for finger in FINGERS:
        for joint in finger.marker_joints:
            distance = np.linalg.norm(
                markers[MarkerId(finger.value, joint)] - skeleton.centres[(finger, joint)]
            )
            expected = DIMS.joint_diameter(finger, joint) / 2.0 + DIMS.finger_marker_diameter / 2.0
            assert distance == pytest.approx(expected, abs=1e-9)


def test_fixture_triangle_and_the_base_frame_rebuilt_from_it():
    pose = random_pose(np.random.default_rng(11))
    skeleton = hand_skeleton(pose, DIMS)
    w = wrist_marker_positions(skeleton)
    assert list(w) == list(WRIST_MARKERS)
    assert FIXTURE_APEX == "w3"
    sides = {
        "w1w2": np.linalg.norm(w["w1"] - w["w2"]),
        "w1w3": np.linalg.norm(w["w1"] - w["w3"]),
        "w2w3": np.linalg.norm(w["w2"] - w["w3"]),
    }
    assert max(sides, key=lambda k: sides[k]) == "w1w2"  # w3 is opposite the longest side
    assert len({round(v, 3) for v in sides.values()}) == 3  # scalene: labels recoverable
    assert min(sides.values()) > DIMS.wrist_marker_diameter  # spheres do not touch
    # the foot of the perpendicular from w3 onto w1 w2 is the fixture's reference point
    base = (w["w1"] - w["w2"]) / sides["w1w2"]
    foot = w["w2"] + np.dot(w["w3"] - w["w2"], base) * base
    assert np.allclose(foot, skeleton.fixture_point)
    # the triangle lies in the transverse plane (normal = base X)
    X = skeleton.base2ref[:3, 0]
    for a, b in itertools.combinations(w.values(), 2):
        assert np.dot(a - b, X) == pytest.approx(0.0, abs=1e-9)
    assert np.allclose(base_frame_from_fixture(w, DIMS), skeleton.base2ref, atol=1e-9)


def test_glove_has_23_coloured_markers():
    scene = glove_scene(hand_skeleton(HandPose.rest(), DIMS), DIMS)
    assert len(scene.spheres) == 23
    ids = {s.marker for s in scene.spheres}
    assert len(ids) == 23
    assert ids == set(glove_marker_positions(hand_skeleton(HandPose.rest(), DIMS), DIMS))
    for sphere in scene.spheres:
        assert sphere.marker is not None
        color = GLOVE_COLORS[str(sphere.color)]
        assert np.array_equal(sphere.albedo, color.albedo)
        if sphere.marker.finger == "wrist":
            assert color.wrist and sphere.radius == 7.5
        else:
            assert color.finger.value == sphere.marker.finger and sphere.radius == 3.0


def test_colour_table():
    assert {c.finger for c in GLOVE_COLORS.values()} == set(FINGERS)
    wrist = [c for c in GLOVE_COLORS.values() if c.wrist]
    assert len(wrist) == 1 and wrist[0].finger is Finger.THUMB
    assert {"red", "orange"} <= set(GLOVE_COLORS)
    for c in GLOVE_COLORS.values():
        h, s, v = colorsys.rgb_to_hsv(*srgb_encode(c.albedo))
        assert s > 0.7 and v > 0.75, c.name
        assert c.hue_degrees() == pytest.approx(360.0 * h)
    for srgb in (True, False):
        for a, b in itertools.combinations(GLOVE_COLORS.values(), 2):
            gap = abs(a.hue_degrees(srgb=srgb) - b.hue_degrees(srgb=srgb)) % 360.0
            gap = min(gap, 360.0 - gap)
            if {a.name, b.name} == {"red", "orange"}:
                assert 10.0 < gap < 40.0  # the hard case
            else:
                assert gap > 35.0, (a.name, b.name, srgb)


def test_occluders_are_near_black_and_thinner_than_the_joints():
    skeleton = hand_skeleton(HandPose.rest(), DIMS)
    scene = glove_scene(skeleton, DIMS)
    assert scene.capsules and scene.boxes
    for obj in [*scene.capsules, *scene.boxes]:
        assert np.all(obj.albedo < 0.05)  # type: ignore[attr-defined]
    phalanx_radii = {
        (f, a, b): min(DIMS.joint_diameter(f, a), DIMS.joint_diameter(f, b)) / 2.0
        for f in FINGERS
        for a, b in itertools.pairwise(f.marker_joints)
    }
    for (f, a, b), limit in phalanx_radii.items():
        p0, p1 = skeleton.centres[(f, a)], skeleton.centres[(f, b)]
        capsule = next(c for c in scene.capsules if np.allclose(c.p0, p0) and np.allclose(c.p1, p1))
        assert capsule.radius <= limit


@pytest.mark.parametrize(
    "pose",
    [
        HandPose.rest(),
        HandPose.rest().replace(forearm2ref=rotation_about(np.array([0.3, 1.0, 0.2]), 1.0)),
        HandPose(angles=np.clip(np.full(23, 0.15), THESIS_LIMITS.lower, THESIS_LIMITS.upper)),
    ],
)
def test_markers_sit_on_the_glove_not_inside_it(pose: HandPose):
    gap, where = worst_marker_penetration(glove_scene(hand_skeleton(pose, DIMS), DIMS))
    assert gap > 0.0, where
