"""The joint angles of the hand model and their static limits (thesis 4.1.2, 4.2).

Static constraints, tables 4.4 (index, middle, ring, little), 4.5 (thumb, after
Smutz et al.) and 4.6 (wrist). Angles are radians; flexion and (radial) deviation are
positive, extension negative, so a flexion DOF's range is ``[-extension, flexion]``.
Abduction/adduction ranges of the tables are symmetric, so their ranges do not depend
on the sign convention of abduction (see :mod:`handle_app.core.hand.pose`).
Hyperextension is not considered (extension 0 for every finger joint except the
thumb's CMC).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from handle_app.core.hand.anatomy import FINGERS, WRIST_JOINT, Finger


class DofKind(StrEnum):
    """The type of motion of a joint angle (thesis 4.1)."""

    FLEXION = "flexion"
    ABDUCTION = "abduction"


@dataclass(frozen=True)
class Dof:
    """One joint angle. ``finger`` None is the wrist (joint ``ru``), whose
    ``ABDUCTION`` is the radioulnar deviation."""

    finger: Finger | None
    joint: str
    kind: DofKind

    @property
    def label(self) -> str:
        """Readable name such as ``index.mcp.flexion`` or ``wrist.ru.abduction``."""
        owner = "wrist" if self.finger is None else self.finger.value
        return f"{owner}.{self.joint}.{self.kind.value}"


def _joint_dofs() -> tuple[Dof, ...]:
    dofs = [Dof(None, WRIST_JOINT, DofKind.FLEXION), Dof(None, WRIST_JOINT, DofKind.ABDUCTION)]
    for finger in FINGERS:
        two_dof = ("cmc", "mcp") if finger is Finger.THUMB else ("mcp",)
        for joint in finger.joints:
            dofs.append(Dof(finger, joint, DofKind.FLEXION))
            if joint in two_dof:
                dofs.append(Dof(finger, joint, DofKind.ABDUCTION))
    return tuple(dofs)


JOINT_DOFS: tuple[Dof, ...] = _joint_dofs()
"""The 23 joint angles, wrist first, then thumb .. little, each joint's flexion
before its abduction: the order of ``HandPose.angles``."""
DOF_INDEX: dict[Dof, int] = {d: i for i, d in enumerate(JOINT_DOFS)}
N_DOF = 3 + len(JOINT_DOFS)
"""26: the wrist position plus the joint angles (thesis 4.2)."""


def dof(finger: Finger | None, joint: str, kind: DofKind = DofKind.FLEXION) -> Dof:
    """The :class:`Dof` ``finger.joint.kind``; KeyError if the model has no such DOF."""
    key = Dof(finger, joint, kind)
    if key not in DOF_INDEX:
        raise KeyError(key.label)
    return key


@dataclass(frozen=True)
class AngleRange:
    """Allowed interval of one joint angle, radians, ``lower <= upper``."""

    lower: float
    upper: float

    def contains(self, angle: float, tolerance: float = 1e-9) -> bool:
        """Whether ``angle`` lies within the range (widened by ``tolerance``)."""
        return self.lower - tolerance <= angle <= self.upper + tolerance


@dataclass(frozen=True)
class JointLimits:
    """A range for every joint angle of :data:`JOINT_DOFS`."""

    ranges: dict[Dof, AngleRange]

    def __post_init__(self) -> None:
        missing = [d.label for d in JOINT_DOFS if d not in self.ranges]
        if missing:
            raise ValueError(f"joint limits lack {', '.join(missing)}")

    def __getitem__(self, key: Dof) -> AngleRange:
        return self.ranges[key]

    @property
    def lower(self) -> np.ndarray:
        """(23,) lower bounds in :data:`JOINT_DOFS` order."""
        return np.array([self.ranges[d].lower for d in JOINT_DOFS])

    @property
    def upper(self) -> np.ndarray:
        """(23,) upper bounds in :data:`JOINT_DOFS` order."""
        return np.array([self.ranges[d].upper for d in JOINT_DOFS])

    def clip(self, angles: np.ndarray) -> np.ndarray:
        """(23,) ``angles`` clipped into the ranges."""
        return np.clip(np.asarray(angles, dtype=np.float64), self.lower, self.upper)

    def violations(self, angles: np.ndarray, *, tolerance: float = 1e-9) -> list[str]:
        """One readable phrase per angle of the (23,) ``angles`` outside its range."""
        out = []
        for d, a in zip(JOINT_DOFS, np.asarray(angles, dtype=np.float64), strict=True):
            r = self.ranges[d]
            if not r.contains(float(a), tolerance):
                out.append(
                    f"{d.label} = {np.degrees(a):.2f} deg outside "
                    f"[{np.degrees(r.lower):.1f}, {np.degrees(r.upper):.1f}] deg"
                )
        return out


def _deg(lower: float, upper: float) -> AngleRange:
    return AngleRange(float(np.radians(lower)), float(np.radians(upper)))


def thesis_limits() -> JointLimits:
    """The static constraints of thesis tables 4.4-4.6."""
    F, A = DofKind.FLEXION, DofKind.ABDUCTION
    ranges = {
        # table 4.6: radial/ulnar deviation 30/30, flexion 70, extension 55
        Dof(None, WRIST_JOINT, F): _deg(-55.0, 70.0),
        Dof(None, WRIST_JOINT, A): _deg(-30.0, 30.0),
        # table 4.5: CMC ab/ad 20/20, flexion 20, extension 25; MCP 15/15, 60, 0; IP 60, 0
        Dof(Finger.THUMB, "cmc", F): _deg(-25.0, 20.0),
        Dof(Finger.THUMB, "cmc", A): _deg(-20.0, 20.0),
        Dof(Finger.THUMB, "mcp", F): _deg(0.0, 60.0),
        Dof(Finger.THUMB, "mcp", A): _deg(-15.0, 15.0),
        Dof(Finger.THUMB, "ip", F): _deg(0.0, 60.0),
    }
    for finger in FINGERS[1:]:
        # table 4.4: MCP ab/ad 15/15, flexion 90; PIP 110; DIP 90; no hyperextension
        ranges[Dof(finger, "mcp", F)] = _deg(0.0, 90.0)
        ranges[Dof(finger, "mcp", A)] = _deg(-15.0, 15.0)
        ranges[Dof(finger, "pip", F)] = _deg(0.0, 110.0)
        ranges[Dof(finger, "dip", F)] = _deg(0.0, 90.0)
    return JointLimits(ranges)


THESIS_LIMITS = thesis_limits()
"""The limits of tables 4.4-4.6."""
