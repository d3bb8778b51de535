"""Names of the hand's fingers, joints and bones (thesis 4.1-4.2).

These are the names the session format uses (``../shared/session-format.md``):
marker and joint-centre names, bone names of ``hand_dimensions.xml``, the order of
``finger_1`` ... ``finger_5`` in the DH output.
"""

from __future__ import annotations

from enum import StrEnum


class Finger(StrEnum):
    """A finger, in the order of the DH output's ``finger_1`` ... ``finger_5``."""

    THUMB = "thumb"
    INDEX = "index"
    MIDDLE = "middle"
    RING = "ring"
    LITTLE = "little"

    @property
    def number(self) -> int:
        """1-based position, as in the ``finger_N`` elements of the output."""
        return FINGERS.index(self) + 1

    @property
    def joints(self) -> tuple[str, ...]:
        """Joint names from the wrist outwards, without the fingertip."""
        return THUMB_JOINTS if self is Finger.THUMB else FINGER_JOINTS

    @property
    def marker_joints(self) -> tuple[str, ...]:
        """Names of the glove's markers on this finger: the joints and ``tip``."""
        return THUMB_MARKERS if self is Finger.THUMB else FINGER_MARKERS

    @property
    def bones(self) -> tuple[str, ...]:
        """Bone names of hand_dimensions.xml from the wrist outwards (table 4.7)."""
        return THUMB_BONES if self is Finger.THUMB else FINGER_BONES


class Handedness(StrEnum):
    """Which hand: the session format's conventions (``w1`` radial, the base frame's
    ``Y = Z x X`` radial) are a right hand's; a left hand is its mirror image."""

    RIGHT = "right"
    LEFT = "left"


FINGERS: tuple[Finger, ...] = tuple(Finger)
THUMB_JOINTS: tuple[str, ...] = ("cmc", "mcp", "ip")
FINGER_JOINTS: tuple[str, ...] = ("mcp", "pip", "dip")
THUMB_BONES: tuple[str, ...] = ("carpal", "metacarpal", "proximal", "distal")
FINGER_BONES: tuple[str, ...] = ("metacarpal", "proximal", "middle", "distal")
THUMB_MARKERS: tuple[str, ...] = (*THUMB_JOINTS, "tip")
FINGER_MARKERS: tuple[str, ...] = (*FINGER_JOINTS, "tip")
WRIST = "wrist"
WRIST_MARKERS: tuple[str, ...] = ("w1", "w2", "w3")
WRIST_JOINT = "ru"
FINGERTIP = "tip"
