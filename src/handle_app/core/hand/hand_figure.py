"""What a 3D view draws of one reconstructed hand configuration (thesis figure 5.13).

Joints as spheres of the subject's joint diameters (``hand_dimensions.xml``), bones
as cylinders between consecutive joint centres from the wrist outwards, the base
frame, and the marker cloud. A degraded finger is drawn as far as it was
reconstructed: its chain stops at the first joint centre the output lacks.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from handle_app.core.hand.anatomy import FINGERS, FINGERTIP, WRIST, WRIST_JOINT, Finger
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.session.output import HandConfiguration

BONE_RADIUS_SHARE = 0.45
"""A bone's cylinder radius as a share of the smaller of its two joints' radii."""

PALM_OUTLINE: tuple[tuple[str, str], ...] = (
    (WRIST, WRIST_JOINT),
    (Finger.THUMB.value, "cmc"),
    *((f.value, "mcp") for f in FINGERS[1:]),
)
"""The joints round the palm, in order."""

DEFAULT_JOINT_DIAMETER_MM = 12.0
"""Sphere diameter of a joint whose diameter ``hand_dimensions.xml`` does not give."""


@dataclass(frozen=True, eq=False)
class HandFigure:
    """One frame set's hand, ready to draw. Positions are mm in the reference frame.

    Attributes:
        joints: (N, 3) joint centres. joint_radii: (N,) sphere radii, mm.
        joint_fingers: (N,) ``wrist`` or a finger name per joint. joint_names: (N,).
        bones: (M, 2) indices into ``joints`` of each bone's two ends.
        bone_radii: (M,) cylinder radii, mm.
        bone_fingers: (M,) finger name of each bone.
        base2ref: (4, 4) the base frame, or None.
        markers: (K, 3) labelled markers; marker_fingers: (K,) their finger (or ``wrist``).
        unassigned: (U, 3) markers no finger was assigned.
        complete: the output's ``model_complete``.
        palm: (P, 3) the palm's outline, wrist outwards and round (RU, thumb CMC,
            index to little MCP: those reconstructed), P = 0 with fewer than three.
    """

    joints: np.ndarray
    joint_radii: np.ndarray
    joint_fingers: tuple[str, ...]
    joint_names: tuple[str, ...]
    bones: np.ndarray
    bone_radii: np.ndarray
    bone_fingers: tuple[str, ...]
    base2ref: np.ndarray | None
    markers: np.ndarray
    marker_fingers: tuple[str, ...]
    unassigned: np.ndarray
    complete: bool
    palm: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def empty(self) -> bool:
        """Nothing to draw: no joint, no marker."""
        return len(self.joints) == 0 and len(self.markers) == 0 and len(self.unassigned) == 0

    def centre(self) -> np.ndarray | None:
        """(3,) mean of the joints (else of the markers), or None if there is nothing."""
        for points in (self.joints, self.markers, self.unassigned):
            if len(points):
                return np.asarray(points.mean(axis=0))
        return None


def joint_diameter(dims: HandDimensions, finger: str, name: str) -> float:
    """Diameter in mm of joint ``name`` of ``finger`` (``wrist``/``ru`` included)."""
    if finger == WRIST:
        return dims.wrist_diameter
    finger_dims = dims.fingers.get(Finger(finger))
    if finger_dims is None:
        return DEFAULT_JOINT_DIAMETER_MM
    if name == FINGERTIP:
        return finger_dims.fingertip_diameter or DEFAULT_JOINT_DIAMETER_MM
    return finger_dims.joints.get(name, DEFAULT_JOINT_DIAMETER_MM)


def hand_figure(config: HandConfiguration, dims: HandDimensions) -> HandFigure:
    """The figure of ``config`` with the joint sizes of ``dims``."""
    by_key = {(j.finger, j.name): np.asarray(j.position, dtype=np.float64) for j in config.joint_centres}
    positions: list[np.ndarray] = []
    radii: list[float] = []
    fingers: list[str] = []
    names: list[str] = []
    index: dict[tuple[str, str], int] = {}

    def add(finger: str, name: str) -> int:
        index[(finger, name)] = len(positions)
        positions.append(by_key[(finger, name)])
        radii.append(joint_diameter(dims, finger, name) / 2.0)
        fingers.append(finger)
        names.append(name)
        return index[(finger, name)]

    bones: list[tuple[int, int]] = []
    bone_fingers: list[str] = []
    wrist = add(WRIST, WRIST_JOINT) if (WRIST, WRIST_JOINT) in by_key else None
    for finger in FINGERS:
        previous = wrist
        for name in finger.marker_joints:
            if (finger.value, name) not in by_key:
                break  # a degraded chain: drawn as far as it was reconstructed
            current = add(finger.value, name)
            if previous is not None:
                bones.append((previous, current))
                bone_fingers.append(finger.value)
            previous = current

    joint_radii = np.array(radii, dtype=np.float64)
    bone_array = np.array(bones, dtype=np.int64).reshape(-1, 2)
    bone_radii = (
        BONE_RADIUS_SHARE * np.minimum(joint_radii[bone_array[:, 0]], joint_radii[bone_array[:, 1]])
        if len(bone_array)
        else np.zeros(0)
    )
    return HandFigure(
        joints=np.array(positions, dtype=np.float64).reshape(-1, 3),
        joint_radii=joint_radii,
        joint_fingers=tuple(fingers),
        joint_names=tuple(names),
        bones=bone_array,
        bone_radii=bone_radii,
        bone_fingers=tuple(bone_fingers),
        base2ref=config.base_frame.base2ref if config.base_frame is not None else None,
        markers=np.array([m.position for m in config.markers], dtype=np.float64).reshape(-1, 3),
        marker_fingers=tuple(m.finger for m in config.markers),
        unassigned=np.array(config.unassigned, dtype=np.float64).reshape(-1, 3),
        complete=config.model_complete,
        palm=_palm(by_key),
    )


def _palm(by_key: dict[tuple[str, str], np.ndarray]) -> np.ndarray:
    outline = [by_key[key] for key in PALM_OUTLINE if key in by_key]
    return np.array(outline, dtype=np.float64).reshape(-1, 3) if len(outline) >= 3 else np.zeros((0, 3))
