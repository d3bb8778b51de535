"""The 26 degrees of freedom of the thesis's hand model (thesis 4.2), as one pose.

The 26 DOF are the global position of the wrist joint (3) and 23 joint angles:
wrist flexion/extension and radioulnar deviation (2); thumb CMC flexion and
abduction, MCP flexion and abduction, IP flexion (5); for each of index, middle, ring
and little: MCP flexion and abduction, PIP and DIP flexion (4 x 4).

A renderer needs one thing more, the orientation of the forearm (the wrist fixture
and the base frame of thesis 4.6.1): ``forearm2ref``. Thesis 4.1 counts three wrist
orientation DOF but the model of 4.2 keeps only flexion/extension and radioulnar
deviation of the hand *relative to* the base frame; the base frame itself is measured
from the wrist fixture in every frame. ``forearm2ref`` is that measured frame's
rotation and is not one of the 26 DOF.

Sign conventions (all angles in radians; axes of the base frame of thesis 4.6.1:
X distal, Y radial, Z dorsal, right hand):

- flexion is positive and moves the distal bone towards the palmar side,
  extension is negative;
- wrist deviation is positive towards the radial (thumb) side;
- finger MCP abduction is a rotation about the joint's dorsal axis, positive towards
  the radial side for every finger (anatomical abduction for the index finger,
  adduction for ring and little);
- thumb CMC and MCP abduction are rotations about the thumb's own dorsal axis,
  positive away from the palm (palmar/radial abduction).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from handle_app.core.hand.anatomy import Finger
from handle_app.core.hand.limits import (
    DOF_INDEX,
    JOINT_DOFS,
    N_DOF,
    THESIS_LIMITS,
    Dof,
    DofKind,
    JointLimits,
    dof,
)

__all__ = [
    "DOF_INDEX",
    "FINGERS_UP_FOREARM2REF",
    "JOINT_DOFS",
    "N_DOF",
    "Dof",
    "DofKind",
    "HandPose",
    "dof",
    "interpolate",
]


def rotation_x(angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` rad about +X."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` rad about +Y."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_z(angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` rad about +Z."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` rad about the (3,) ``axis`` (Rodrigues)."""
    k = np.asarray(axis, dtype=np.float64)
    k = k / np.linalg.norm(k)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


FINGERS_UP_FOREARM2REF = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
"""(3, 3) forearm (base) frame to reference frame with the fingers pointing up (-Y of
the camera), the back of the hand facing camera 2 (dorsal = -Z) and the thumb on the
image's left (radial = -X): columns are the base X, Y, Z axes in the reference frame."""


@dataclass(frozen=True, eq=False)
class HandPose:
    """A hand configuration: the 26 DOF of thesis 4.2 plus the forearm orientation.

    Attributes:
        wrist_position: (3,) centre of the wrist joint (RU), mm, reference frame.
        forearm2ref: (3, 3) rotation of the base frame (thesis 4.6.1: X distal,
            Y radial, Z dorsal) into the reference frame. Not one of the 26 DOF.
        angles: (23,) joint angles in radians, in :data:`JOINT_DOFS` order.
    """

    wrist_position: np.ndarray = field(default_factory=lambda: np.array([0.0, 60.0, 650.0]))
    forearm2ref: np.ndarray = field(default_factory=FINGERS_UP_FOREARM2REF.copy)
    angles: np.ndarray = field(default_factory=lambda: np.zeros(len(JOINT_DOFS)))

    def __post_init__(self) -> None:
        position = np.asarray(self.wrist_position, dtype=np.float64).reshape(3)
        R = np.asarray(self.forearm2ref, dtype=np.float64).reshape(3, 3)
        angles = np.asarray(self.angles, dtype=np.float64).reshape(len(JOINT_DOFS))
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0.0:
            raise ValueError("forearm2ref is not a rotation matrix")
        object.__setattr__(self, "wrist_position", position)
        object.__setattr__(self, "forearm2ref", R)
        object.__setattr__(self, "angles", angles)

    # access ----------------------------------------------------------------------
    def angle(self, finger: Finger | None, joint: str, kind: DofKind = DofKind.FLEXION) -> float:
        """One joint angle in radians (``finger`` None: the wrist ``ru``)."""
        return float(self.angles[DOF_INDEX[dof(finger, joint, kind)]])

    def flexion(self, finger: Finger | None, joint: str) -> float:
        """Flexion (+) / extension (-) of ``joint`` in radians."""
        return self.angle(finger, joint, DofKind.FLEXION)

    def abduction(self, finger: Finger | None, joint: str) -> float:
        """Abduction angle (wrist: radioulnar deviation) of a 2-DOF joint, radians."""
        return self.angle(finger, joint, DofKind.ABDUCTION)

    def as_dict(self) -> dict[Dof, float]:
        """Every joint angle keyed by its :class:`Dof`."""
        return {d: float(a) for d, a in zip(JOINT_DOFS, self.angles, strict=True)}

    def vector(self) -> np.ndarray:
        """(26,) wrist position (mm) followed by the joint angles (rad)."""
        return np.concatenate([self.wrist_position, self.angles])

    def violations(self, limits: JointLimits = THESIS_LIMITS, *, tolerance: float = 1e-9) -> list[str]:
        """Readable descriptions of every angle outside ``limits`` (empty: within)."""
        return limits.violations(self.angles, tolerance=tolerance)

    def within_limits(self, limits: JointLimits = THESIS_LIMITS, *, tolerance: float = 1e-9) -> bool:
        """Whether every joint angle lies in ``limits`` (thesis tables 4.4-4.6)."""
        return not self.violations(limits, tolerance=tolerance)

    def clipped(self, limits: JointLimits = THESIS_LIMITS) -> HandPose:
        """A copy with every joint angle clipped into ``limits``."""
        return HandPose(self.wrist_position, self.forearm2ref, limits.clip(self.angles))

    # derived poses ---------------------------------------------------------------
    def replace(
        self,
        angles: Mapping[Dof, float] | None = None,
        *,
        wrist_position: np.ndarray | None = None,
        forearm2ref: np.ndarray | None = None,
    ) -> HandPose:
        """A copy with some angles (radians), the position or the forearm rotation changed."""
        new = self.angles.copy()
        for key, value in (angles or {}).items():
            new[DOF_INDEX[key]] = value
        return HandPose(
            wrist_position=self.wrist_position if wrist_position is None else wrist_position,
            forearm2ref=self.forearm2ref if forearm2ref is None else forearm2ref,
            angles=new,
        )

    @classmethod
    def rest(
        cls, *, wrist_position: np.ndarray | None = None, forearm2ref: np.ndarray | None = None
    ) -> HandPose:
        """The flat basic position of thesis figure 5.13.

        Fingers straight along their metacarpals (so slightly spread), wrist neutral,
        thumb lying in the palm plane with its MCP slightly flexed: thesis 4.2.1
        constraint 2 needs ``theta_MCP-FE > 0`` for the thumb, 10 degrees here, and the
        IP 5 degrees. Default placement: wrist 650 mm in front of camera 2, fingers up,
        back of the hand to the cameras (:data:`FINGERS_UP_FOREARM2REF`).
        """
        pose = cls() if wrist_position is None else cls(wrist_position=wrist_position)
        pose = pose.replace(
            {
                dof(Finger.THUMB, "mcp"): np.radians(10.0),
                dof(Finger.THUMB, "ip"): np.radians(5.0),
            }
        )
        return pose if forearm2ref is None else pose.replace(forearm2ref=forearm2ref)


def interpolate(a: HandPose, b: HandPose, s: float) -> HandPose:
    """The pose ``s`` (0..1) of the way from ``a`` to ``b``.

    Position and angles are interpolated linearly, ``forearm2ref`` along the shortest
    rotation (geodesic).
    """
    R_rel = a.forearm2ref.T @ b.forearm2ref
    cos_angle = np.clip((np.trace(R_rel) - 1.0) / 2.0, -1.0, 1.0)
    angle = float(np.arccos(cos_angle))
    if angle < 1e-12:
        R = a.forearm2ref
    else:
        axis = np.array([R_rel[2, 1] - R_rel[1, 2], R_rel[0, 2] - R_rel[2, 0], R_rel[1, 0] - R_rel[0, 1]])
        if np.linalg.norm(axis) < 1e-9:  # 180 degrees: any perpendicular axis of symmetry
            w, v = np.linalg.eigh(R_rel + R_rel.T)
            axis = v[:, int(np.argmax(w))]
        R = a.forearm2ref @ rotation_about(axis, s * angle)
    return HandPose(
        wrist_position=(1.0 - s) * a.wrist_position + s * b.wrist_position,
        forearm2ref=R,
        angles=(1.0 - s) * a.angles + s * b.angles,
    )
