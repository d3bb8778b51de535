"""The 26-DOF model's angles as the Shadow Dexterous Hand's joints (right hand, Hand E).

Joint names, limits and axes are those of Shadow Robot's own description,
``sr_description/hand/xacro`` in the ``shadow-robot/sr_common`` repository (commit
efa7d387, 2023-06-23): ``wrist/wrist.urdf.xacro`` (WRJ2), ``palm/palm_e.urdf.xacro``
(WRJ1), ``finger/knuckle`` (J4), ``finger/proximal`` (J3), ``finger/middle`` (J2),
``finger/distal`` (J1), ``finger/lfmetacarpal`` (LFJ5), ``thumb/thbase`` ...
``thumb/thdistal`` (THJ5 ... THJ1), ``hand_e.urdf.xacro`` (the knuckles' axes).

Signs follow from the axes of that description (right hand, ``reflect`` = 1; the palm
frame has X radial, Z distal, -Y palmar): J1-J3 and WRJ1 turn about +X, so positive is
flexion, as in our model; WRJ2 turns about +Y, positive radial, as ours; the FF and MF
knuckles (J4) turn about -Y (positive towards the little finger) and RF and LF about +Y
(positive towards the thumb), while our MCP abduction is positive radial for every
finger, so FFJ4 and MFJ4 take the opposite sign. The thumb's THJ1-THJ3 signs are the
description's flexion-positive axes matched to our thumb's; they have not been checked
on a robot.

The distal joints J1 and J2 of FF, MF, RF and LF are coupled in the hand: its
controllers drive one joint ``J0 = J1 + J2``. Both are given, clamped each to its
limits, and ``J0`` as their sum.

Joints the robot has and the model does not measure: LFJ5 (the little finger's
metacarpal cup), THJ4 and THJ5 (the thumb's CMC, whose angles the markers do not give,
see :mod:`handle_app.core.hand.angles`). What the model has and the robot lacks: the
wrist's position and the forearm's orientation (the robot's base is fixed), and PIP and
DIP flexion as independent joints (coupled in the robot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from handle_app.core.export.results import ANGLE_LABELS

SOURCE = "shadow-robot/sr_common, sr_description/hand/xacro (commit efa7d387, Hand E, right hand)"
ROS_PREFIX = "rh_"


@dataclass(frozen=True)
class ShadowJoint:
    """One joint of the Shadow hand.

    Attributes:
        name: ``FFJ3``.
        lower, upper: limits in radians (the description's).
        angle: the model's angle it takes (:data:`ANGLE_LABELS`), or None: not measured.
        sign: +1 or -1 between the model's angle and the joint's.
        description: the joint's motion, in words.
    """

    name: str
    lower: float
    upper: float
    angle: str | None
    sign: float
    description: str

    @property
    def driven(self) -> bool:
        """The model measures this joint."""
        return self.angle is not None


def _joint(
    name: str, limits_deg: tuple[float, float], angle: str | None, sign: float, what: str
) -> ShadowJoint:
    return ShadowJoint(name, math.radians(limits_deg[0]), math.radians(limits_deg[1]), angle, sign, what)


def _finger_joints(prefix: str, finger: str, knuckle_sign: float) -> list[ShadowJoint]:
    return [
        _joint(f"{prefix}J4", (-20.0, 20.0), f"{finger}.mcp.abduction", knuckle_sign, "knuckle ab/adduction"),
        _joint(f"{prefix}J3", (-15.0, 90.0), f"{finger}.mcp.flexion", 1.0, "MCP flexion"),
        _joint(f"{prefix}J2", (0.0, 90.0), f"{finger}.pip.flexion", 1.0, "PIP flexion (coupled with J1)"),
        _joint(f"{prefix}J1", (0.0, 90.0), f"{finger}.dip.flexion", 1.0, "DIP flexion (coupled with J2)"),
    ]


SHADOW_JOINTS: tuple[ShadowJoint, ...] = (
    _joint("WRJ2", (-30.0, 10.0), "wrist.ru.abduction", 1.0, "wrist radial (+) / ulnar deviation"),
    _joint("WRJ1", (-40.0, 28.0), "wrist.ru.flexion", 1.0, "wrist flexion (+) / extension"),
    *_finger_joints("FF", "index", -1.0),
    *_finger_joints("MF", "middle", -1.0),
    *_finger_joints("RF", "ring", 1.0),
    _joint("LFJ5", (0.0, 45.0), None, 1.0, "little finger metacarpal cup (not in the model)"),
    *_finger_joints("LF", "little", 1.0),
    _joint("THJ5", (-60.0, 60.0), None, 1.0, "thumb base rotation (CMC: not measured)"),
    _joint("THJ4", (0.0, 70.0), None, 1.0, "thumb base abduction (CMC: not measured)"),
    _joint("THJ3", (-12.0, 12.0), "thumb.mcp.abduction", 1.0, "thumb hub: MCP ab/adduction"),
    _joint("THJ2", (-40.0, 40.0), "thumb.mcp.flexion", 1.0, "thumb MCP flexion"),
    _joint("THJ1", (-15.0, 90.0), "thumb.ip.flexion", 1.0, "thumb IP flexion"),
)
"""Every joint of the hand, wrist first, in the order of the exported columns."""

COUPLED_FINGERS: tuple[str, ...] = ("FF", "MF", "RF", "LF")
"""Fingers whose J1 and J2 the hand drives as one joint ``J0 = J1 + J2``."""

LACKING_IN_ROBOT: tuple[str, ...] = (
    "wrist position (3 DOF) and forearm orientation: the robot's base is fixed",
    "independent PIP and DIP flexion: the robot couples J1 and J2 (J0 = J1 + J2)",
)
"""What the 26-DOF model measures that the robot cannot take."""


@dataclass(frozen=True)
class ShadowAngles:
    """The hand's joint angles over n samples.

    Attributes:
        joints: the driven joints (:attr:`ShadowJoint.driven`), the columns.
        positions: (n, j) radians, clamped into the limits; NaN where the model's angle is missing.
        clamped: (n, j) True where the model's angle lay outside the joint's limits.
        filled: (n, j) True where the model's angle was gap-filled.
        coupled: (n, 4) radians, ``J0 = J1 + J2`` of FF, MF, RF, LF (:data:`COUPLED_FINGERS`).
    """

    joints: tuple[ShadowJoint, ...]
    positions: np.ndarray
    clamped: np.ndarray
    filled: np.ndarray
    coupled: np.ndarray


def shadow_angles(angles_deg: np.ndarray, angles_filled: np.ndarray) -> ShadowAngles:
    """Map (n, 23) model angles in degrees (:data:`ANGLE_LABELS`) to the hand (module doc).

    ``angles_filled`` is (n, 23): which of the model's angles gap filling set.
    """
    driven = tuple(j for j in SHADOW_JOINTS if j.driven)
    columns = [ANGLE_LABELS.index(j.angle) for j in driven if j.angle is not None]
    sign = np.array([j.sign for j in driven])
    raw = np.radians(angles_deg[:, columns]) * sign  # (n, j)
    lower = np.array([j.lower for j in driven])
    upper = np.array([j.upper for j in driven])
    with np.errstate(invalid="ignore"):
        clamped = (raw < lower) | (raw > upper)
    positions = np.clip(raw, lower, upper)
    names = [j.name for j in driven]
    coupled = np.stack(
        [positions[:, names.index(f"{f}J1")] + positions[:, names.index(f"{f}J2")] for f in COUPLED_FINGERS],
        axis=1,
    )
    return ShadowAngles(driven, positions, clamped, angles_filled[:, columns], coupled)
