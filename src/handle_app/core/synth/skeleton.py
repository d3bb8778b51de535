"""Our renderer's hand: forward kinematics of the 26-DOF hand, joint centres and dorsal directions.

The layout below (where each finger's first segment points, the thumb's neutral frame)
is this synthetic hand's, one hand among many: processing never reads it (a session's
hand is its ``hand_dimensions.xml`` and its markers).

Frames (all right-handed, mm):

- **base** (thesis 4.6.1): origin at the wrist joint (RU) centre, X distal (normal to
  the transverse plane of the wrist fixture, pointing towards the hand), Z dorsal,
  Y = Z x X, which for the right hand modelled here points radially (to the thumb).
  Its rotation is ``HandPose.forearm2ref``; the wrist fixture is fixed in it.
- **palm**: the base frame after the wrist's radioulnar deviation (about base Z,
  radial positive) and then flexion (about the deviated Y, palmar positive):
  ``palm2base = Rz(deviation) @ Ry(flexion)``. The palm is rigid.
- **joint frames**: each bone has a frame with X along the bone (distal), Y the
  flexion axis and Z its dorsal side. A 2-DOF joint applies abduction about Z, then
  flexion about the new Y: ``Rz(abduction) @ Ry(flexion)``; a hinge only ``Ry``.
  Positive flexion turns X towards -Z, the palmar side.

Layout of the first segments (table 4.7 "segment 1", wrist joint to CMC/MCP), as
directions in the palm frame ``Rz(yaw) @ Ry(drop) @ X`` (degrees; yaw radial positive,
drop palmar positive):

====== ===== ===== ===========================================================
finger yaw   drop  note
====== ===== ===== ===========================================================
index  17    2     MCP heads about 18-20 mm apart, the row arched palmarly
middle 5     0     towards its ends (the transverse metacarpal arch)
ring   -7    2
little -20   5
thumb  45    17    the CMC sits radially and palmarly of the wrist's axis
====== ===== ===== ===========================================================

The four fingers start straight along their metacarpals (so the flat hand is slightly
spread). The thumb's frame at the CMC with zero angles is
``palm2base @ Rz(30 deg) @ Ry(10 deg) @ Rx(-45 deg)``: pointing distally and radially,
tipped slightly palmar and pronated 45 degrees about its own axis, so its dorsal (nail)
side faces radially-dorsally and its flexion sweeps across the palm.

Dorsal directions (where the glove's markers sit, thesis 4.4): at a joint, the unit
vector perpendicular to the bisector of the incoming and outgoing bone, in the plane
normal to the joint's flexion axis, pointing dorsally; this is the local frame turned
by half the flexion angle (theta/2) that thesis 4.4 uses. At the fingertip it is the
distal bone's dorsal axis. At the thumb's CMC thesis 4.4 step 6 uses no half angle:
the direction is perpendicular to the metacarpal, in the plane of the metacarpal and
the proximal phalanx (the thumb MCP's flexion plane), dorsal side.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handle_app.core.hand.anatomy import FINGERS, WRIST, WRIST_JOINT, Finger, Handedness
from handle_app.core.hand.limits import DofKind
from handle_app.core.hand.pose import HandPose, rotation_x, rotation_y, rotation_z
from handle_app.core.session.hand_dimensions import HandDimensions

FIRST_SEGMENT_LAYOUT_DEG: dict[Finger, tuple[float, float]] = {
    Finger.THUMB: (45.0, 17.0),
    Finger.INDEX: (17.0, 2.0),
    Finger.MIDDLE: (5.0, 0.0),
    Finger.RING: (-7.0, 2.0),
    Finger.LITTLE: (-20.0, 5.0),
}
"""(yaw, drop) in degrees of the wrist-to-CMC/MCP direction in the palm frame."""

THUMB_BASE_DEG = (30.0, 10.0, -45.0)
"""(yaw, palmar pitch, roll) in degrees of the thumb's CMC frame in the palm frame."""

JointKey = tuple[Finger, str]
"""(finger, joint name or ``tip``)."""


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _bisector_normal(u_in: np.ndarray, u_out: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """(3,) unit normal of the bisector of ``u_in`` and ``u_out``, normal to ``axis``.

    ``axis`` is the flexion axis (positive flexion turns X towards -Z), so
    ``bisector x axis`` points dorsally.
    """
    return _unit(np.cross(_unit(u_in + u_out), axis))


def wrist_fixture_point_base(dims: HandDimensions) -> np.ndarray:
    """(3,) the wrist fixture's reference point in the base frame, mm.

    Thesis 4.4 inverted: the wrist joint lies ``wrist_offset`` from the reference
    point towards the hand and ``ru radius + wrist marker radius`` below it.
    """
    return np.array([-dims.wrist_offset, 0.0, dims.wrist_diameter / 2.0 + dims.wrist_marker_diameter / 2.0])


@dataclass(frozen=True, eq=False)
class HandSkeleton:
    """Joint centres of one pose, all in the reference frame (mm).

    Attributes:
        base2ref: (4, 4) the base frame of thesis 4.6.1, origin at the RU centre.
        palm2ref: (4, 4) the palm frame (base after wrist deviation and flexion).
        fixture_point: (3,) the wrist fixture's reference point (thesis 4.3).
        centres: (finger, joint) -> (3,) centre of every joint and fingertip
            (``Finger.marker_joints``: thumb ``cmc mcp ip tip``, others
            ``mcp pip dip tip``).
        dorsal: same keys -> (3,) unit dorsal direction at that joint (module doc).
        flexion_axes: same keys -> (3,) unit flexion axis of the bone leaving the
            joint (the fingertip: the distal bone's).
    """

    base2ref: np.ndarray
    palm2ref: np.ndarray
    fixture_point: np.ndarray
    centres: dict[JointKey, np.ndarray]
    dorsal: dict[JointKey, np.ndarray]
    flexion_axes: dict[JointKey, np.ndarray]

    @property
    def wrist_centre(self) -> np.ndarray:
        """(3,) the RU joint centre."""
        return self.base2ref[:3, 3]

    def chain(self, finger: Finger) -> np.ndarray:
        """(5, 3) RU centre, then the finger's joints and tip, wrist outwards."""
        return np.stack([self.wrist_centre, *(self.centres[(finger, j)] for j in finger.marker_joints)])

    def named_centres(self) -> dict[tuple[str, str], np.ndarray]:
        """Joint centres named as in the session format: ``("wrist", "ru")``,
        ``("index", "mcp")`` ... ``("index", "tip")``."""
        out = {(WRIST, WRIST_JOINT): self.wrist_centre.copy()}
        out.update({(f.value, j): p.copy() for (f, j), p in self.centres.items()})
        return out


def hand_skeleton(pose: HandPose, dims: HandDimensions, hand: Handedness = Handedness.RIGHT) -> HandSkeleton:
    """Forward kinematics of ``pose`` for a hand of ``dims`` (module docstring).

    The distance between consecutive centres of a finger's chain (RU, CMC/MCP, ...,
    tip) is exactly the bone length of table 4.7 for every pose. A left ``hand`` is the
    right hand's :func:`mirror_image`: its angles mean what a right hand's do.
    """
    right = _right_hand_skeleton(pose, dims)
    return mirror_image(right) if hand is Handedness.LEFT else right


def mirror_image(skeleton: HandSkeleton) -> HandSkeleton:
    """The left hand whose mirror image ``skeleton`` is, reflected in the plane of the
    base frame's X and Z axes through the RU centre.

    The base frame stays what it is (X distal, Z dorsal, ``Y = Z x X``, a rotation), so
    the left hand's radial side is its -Y: the session format's frame for a left hand.
    Joint centres and dorsal directions are reflected; a flexion axis is reflected and
    reversed (a mirror reverses the sense of turning, so positive flexion stays palmar);
    the palm frame (for the palm's box) is the reflected one with its Y reversed, again a
    rotation.
    """
    R = skeleton.base2ref[:3, :3]
    origin = skeleton.base2ref[:3, 3]
    flip = np.diag([1.0, -1.0, 1.0])
    M = R @ flip @ R.T  # (3, 3) the reflection, reference frame

    def point(p: np.ndarray) -> np.ndarray:
        return origin + M @ (p - origin)

    palm2ref = skeleton.palm2ref.copy()
    palm2ref[:3, :3] = M @ skeleton.palm2ref[:3, :3] @ flip
    return HandSkeleton(
        base2ref=skeleton.base2ref.copy(),
        palm2ref=palm2ref,
        fixture_point=point(skeleton.fixture_point),
        centres={k: point(p) for k, p in skeleton.centres.items()},
        dorsal={k: M @ n for k, n in skeleton.dorsal.items()},
        flexion_axes={k: -(M @ a) for k, a in skeleton.flexion_axes.items()},
    )


def _right_hand_skeleton(pose: HandPose, dims: HandDimensions) -> HandSkeleton:
    R_base = pose.forearm2ref
    origin = pose.wrist_position

    def to_ref(p: np.ndarray) -> np.ndarray:
        return R_base @ p + origin

    palm = rotation_z(pose.abduction(None, WRIST_JOINT)) @ rotation_y(pose.flexion(None, WRIST_JOINT))
    centres: dict[JointKey, np.ndarray] = {}
    dorsal: dict[JointKey, np.ndarray] = {}
    axes: dict[JointKey, np.ndarray] = {}

    for finger in FINGERS:
        yaw, drop = np.radians(FIRST_SEGMENT_LAYOUT_DEG[finger])
        first = palm @ rotation_z(yaw) @ rotation_y(drop)  # X: wrist -> first joint
        lengths = [dims.bone_length(finger, b) for b in finger.bones]
        joints = finger.joints
        # frame of the bone arriving at the first joint (X along it)
        if finger is Finger.THUMB:
            t_yaw, t_pitch, t_roll = np.radians(THUMB_BASE_DEG)
            arriving = palm @ rotation_z(t_yaw) @ rotation_y(t_pitch) @ rotation_x(t_roll)
            two_dof: tuple[str, ...] = ("cmc", "mcp")
        else:
            arriving = first
            two_dof = ("mcp",)
        p = first @ np.array([lengths[0], 0.0, 0.0])
        u_in = first[:, 0]
        frame = arriving
        positions = [p]
        frames_out: list[np.ndarray] = []
        flex_axes: list[np.ndarray] = []
        for joint, length in zip(joints, lengths[1:], strict=True):
            abduct = pose.angle(finger, joint, DofKind.ABDUCTION) if joint in two_dof else 0.0
            after_abduction = frame @ rotation_z(abduct)
            frame = after_abduction @ rotation_y(pose.flexion(finger, joint))
            flex_axes.append(after_abduction[:, 1])
            frames_out.append(frame)
            p = p + frame @ np.array([length, 0.0, 0.0])
            positions.append(p)
        # dorsal directions
        normals: list[np.ndarray] = []
        for k, joint in enumerate(joints):
            u_out = frames_out[k][:, 0]
            if finger is Finger.THUMB and joint == "cmc":
                normals.append(_unit(np.cross(u_out, flex_axes[1])))
            else:
                incoming = u_in if k == 0 else frames_out[k - 1][:, 0]
                normals.append(_bisector_normal(incoming, u_out, flex_axes[k]))
        normals.append(frames_out[-1][:, 2])
        flex_axes.append(frames_out[-1][:, 1])
        for name, pos, n, ax in zip(finger.marker_joints, positions, normals, flex_axes, strict=True):
            centres[(finger, name)] = to_ref(pos)
            dorsal[(finger, name)] = R_base @ n
            axes[(finger, name)] = R_base @ ax

    base2ref = np.eye(4)
    base2ref[:3, :3] = R_base
    base2ref[:3, 3] = origin
    palm2ref = base2ref.copy()
    palm2ref[:3, :3] = R_base @ palm
    return HandSkeleton(
        base2ref=base2ref,
        palm2ref=palm2ref,
        fixture_point=to_ref(wrist_fixture_point_base(dims)),
        centres=centres,
        dorsal=dorsal,
        flexion_axes=axes,
    )


__all__ = [
    "FIRST_SEGMENT_LAYOUT_DEG",
    "THUMB_BASE_DEG",
    "HandSkeleton",
    "JointKey",
    "hand_skeleton",
    "mirror_image",
    "wrist_fixture_point_base",
]
