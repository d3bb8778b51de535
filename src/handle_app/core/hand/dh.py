"""DH parameters of the hand from its joint centres (thesis 4.5-4.6, tables 4.9-4.11).

Convention ``T = Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)`` (thesis eq. 4.7).

- **Wrist** (table 4.9, ``frame_1``): ``theta_1`` is the yaw (radioulnar deviation) of
  the middle finger's MCP centre in the base frame's XY plane, ``d = a = 0``,
  ``alpha = 90``. Frame 1's Z is then the wrist's (segmented) pitch axis, pointing
  ulnar, and its Y dorsal.
- **Fingers** (4.6.2): each frame is found by transforming the next joint centre into
  the current frame, ``theta = atan2(y, x)``, ``d = z``, ``a = hypot(x, y)``, and
  ``alpha`` from the thesis's rule (:data:`FINGER_FRAMES`, :data:`THUMB_FRAMES`). The
  first DOF of a 2-DOF joint aims at the joint after it with ``d = a = 0`` (the same
  centre is used twice, 4.6.2), which puts that centre in the next frame's XY plane
  and makes the next frame's ``d`` zero, as tables 4.10 and 4.11 show.

Because every frame's origin is placed exactly on its joint centre, forward kinematics
of the parameters (:mod:`handle_app.core.hand.kinematics`) reproduces the centres to
rounding. A chain stops at the last centre reached: a degraded chain lists only those
frames (one centre: ``frame_2``; two: ``frame_2-4``; ...), an unreconstructed finger
has none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from handle_app.core.hand.anatomy import Finger
from handle_app.core.session.output import DHFrame

WRIST_FRAME_NUMBER = 1
WRIST_ALPHA = math.pi / 2.0


class FrameKind(StrEnum):
    """How a DH frame is found from its target joint centre."""

    REACH = "reach"  # origin moves onto the target: theta, d, a from it
    AIM = "aim"  # first DOF of a 2-DOF joint: theta towards the target, d = a = 0


@dataclass(frozen=True)
class FrameSpec:
    """One row of tables 4.10/4.11.

    Attributes:
        number: ``frame_N``.
        kind: reach or aim.
        target: index into the finger's centres (``Finger.marker_joints``) it uses.
        alpha: twist in radians (thesis 4.6.2's rule).
    """

    number: int
    kind: FrameKind
    target: int
    alpha: float


_R90 = math.pi / 2.0
FINGER_FRAMES: tuple[FrameSpec, ...] = (
    FrameSpec(2, FrameKind.REACH, 0, -_R90),  # wrist pitch to the MCP
    FrameSpec(3, FrameKind.AIM, 1, _R90),  # MCP abduction
    FrameSpec(4, FrameKind.REACH, 1, 0.0),  # MCP flexion to the PIP
    FrameSpec(5, FrameKind.REACH, 2, 0.0),  # PIP flexion to the DIP
    FrameSpec(6, FrameKind.REACH, 3, 0.0),  # DIP flexion to the tip
)
"""Table 4.11: index, middle, ring, little."""
THUMB_FRAMES: tuple[FrameSpec, ...] = (
    FrameSpec(2, FrameKind.REACH, 0, 0.0),  # wrist pitch to the CMC
    FrameSpec(3, FrameKind.AIM, 1, -_R90),  # CMC first DOF
    FrameSpec(4, FrameKind.REACH, 1, _R90),  # CMC second DOF to the MCP
    FrameSpec(5, FrameKind.AIM, 2, -_R90),  # MCP first DOF
    FrameSpec(6, FrameKind.REACH, 2, 0.0),  # MCP second DOF to the IP
    FrameSpec(7, FrameKind.REACH, 3, 0.0),  # IP flexion to the tip
)
"""Table 4.10: the thumb."""


def frame_specs(finger: Finger) -> tuple[FrameSpec, ...]:
    """The rows of table 4.10 (thumb) or 4.11 (other fingers)."""
    return THUMB_FRAMES if finger is Finger.THUMB else FINGER_FRAMES


def frames_reached(finger: Finger, n_centres: int) -> int:
    """How many DH frames a chain of ``n_centres`` joint centres (0-4) yields."""
    return sum(1 for spec in frame_specs(finger) if spec.target < n_centres)


def wrist_frame(base2ref: np.ndarray, reference: np.ndarray) -> DHFrame:
    """``frame_1`` (table 4.9) from the (3,) reference point (the middle MCP centre), ref frame."""
    # the reference point in the base frame, R^T (p - t): its x and y
    (r00, r01, _, tx), (r10, r11, _, ty), (r20, r21, _, tz) = np.asarray(base2ref, dtype=np.float64)[
        :3
    ].tolist()
    px, py, pz = np.asarray(reference, dtype=np.float64).reshape(3).tolist()
    dx, dy, dz = px - tx, py - ty, pz - tz
    x = dx * r00 + dy * r10 + dz * r20
    y = dx * r01 + dy * r11 + dz * r21
    return DHFrame(WRIST_FRAME_NUMBER, math.atan2(y, x), 0.0, 0.0, WRIST_ALPHA)


def finger_chain(finger: Finger, frame1_to_ref: np.ndarray, centres: np.ndarray) -> list[DHFrame]:
    """The finger's DH frames (table 4.10/4.11) for its (m, 3) joint centres, mm, ref frame.

    ``frame1_to_ref`` is (4, 4): the base frame times ``frame_1``'s transform.
    """
    pts: list[list[float]] = np.asarray(centres, dtype=np.float64).reshape(-1, 3).tolist()
    T = np.asarray(frame1_to_ref, dtype=np.float64)
    # the current frame as plain floats (a chain is six 4x4 products: numpy calls on
    # such small matrices cost more than the arithmetic): rotation rows and origin
    (r00, r01, r02, tx), (r10, r11, r12, ty), (r20, r21, r22, tz) = T[:3].tolist()
    out: list[DHFrame] = []
    for spec in frame_specs(finger):
        if spec.target >= len(pts):
            break
        # the target in the current frame, R^T (p - t)
        px, py, pz = pts[spec.target]
        dx, dy, dz = px - tx, py - ty, pz - tz
        x = dx * r00 + dy * r10 + dz * r20
        y = dx * r01 + dy * r11 + dz * r21
        z = dx * r02 + dy * r12 + dz * r22
        theta = math.atan2(y, x)
        if spec.kind is FrameKind.REACH:
            frame = DHFrame(spec.number, theta, z, math.hypot(x, y), spec.alpha)
        else:
            frame = DHFrame(spec.number, theta, 0.0, 0.0, spec.alpha)
        out.append(frame)
        # T @ frame.matrix(): Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)
        ct, st = math.cos(frame.theta), math.sin(frame.theta)
        ca, sa = math.cos(frame.alpha), math.sin(frame.alpha)
        m00, m01, m02, m03 = ct, -st * ca, st * sa, frame.a * ct
        m10, m11, m12, m13 = st, ct * ca, -ct * sa, frame.a * st
        m21, m22, m23 = sa, ca, frame.d
        tx, ty, tz = (
            r00 * m03 + r01 * m13 + r02 * m23 + tx,
            r10 * m03 + r11 * m13 + r12 * m23 + ty,
            r20 * m03 + r21 * m13 + r22 * m23 + tz,
        )
        r00, r01, r02 = (
            r00 * m00 + r01 * m10,
            r00 * m01 + r01 * m11 + r02 * m21,
            r00 * m02 + r01 * m12 + r02 * m22,
        )
        r10, r11, r12 = (
            r10 * m00 + r11 * m10,
            r10 * m01 + r11 * m11 + r12 * m21,
            r10 * m02 + r11 * m12 + r12 * m22,
        )
        r20, r21, r22 = (
            r20 * m00 + r21 * m10,
            r20 * m01 + r21 * m11 + r22 * m21,
            r20 * m02 + r21 * m12 + r22 * m22,
        )
    return out


__all__ = [
    "FINGER_FRAMES",
    "THUMB_FRAMES",
    "FrameKind",
    "FrameSpec",
    "finger_chain",
    "frame_specs",
    "frames_reached",
    "wrist_frame",
]
