"""What the hand stage carries from one frame set to the next (frame sets in order).

:class:`HandState` is all of it, small and explicit, so a runner can keep one per
session and feed that session's frame sets in order:

- the wrist fixture (:class:`~handle_app.core.hand.fixture.FixtureTrack`): the learned
  or measured triangle and the last labelled markers;
- the bone lengths (:class:`~handle_app.core.hand.bone_lengths.BoneLengthTracker`);
- each finger's last labelled marker positions (:class:`FingerTrack`), which decide
  between labellings one frame set leaves about equally good;
- the thumb's flexion axis in the base frame (:class:`AxisTrack`), learned where the
  thumb is bent enough for its markers to span a plane, the prior of a nearly straight
  thumb.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

from handle_app.core.hand.anatomy import FINGERS, Finger
from handle_app.core.hand.bone_lengths import BoneLengthTracker
from handle_app.core.hand.fixture import FixtureTrack
from handle_app.core.hand.vec3 import Vec3


@dataclass
class FingerTrack:
    """One finger's last labelled markers.

    Attributes:
        last: slot (``Finger.marker_joints`` index) -> (position, reference frame, mm;
            frame index it was labelled in).
    """

    last: dict[int, tuple[Vec3, int]] = field(default_factory=dict)

    def recent(self, frame: int, max_gap: int) -> dict[int, Vec3]:
        """Slot -> position of the markers labelled at most ``max_gap`` frame sets before ``frame``."""
        return {slot: p for slot, (p, seen) in self.last.items() if 0 < frame - seen <= max_gap}

    def update(self, labelled: dict[int, Vec3], frame: int) -> None:
        """Remember the markers labelled in ``frame``."""
        for slot, position in labelled.items():
            self.last[slot] = (position, frame)


@dataclass
class AxisTrack:
    """A running mean of unit axes (the thumb's flexion axis in the base frame).

    Attributes:
        window: axes the mean is taken over.
        min_samples: axes before the mean is used.
        samples: the last axes.
    """

    window: int = 60
    min_samples: int = 5
    samples: deque[Vec3] = field(default_factory=deque)
    _sum: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0], repr=False)

    def add(self, axis: Vec3) -> None:
        """Add one unit axis."""
        self.samples.append(axis)
        total = self._sum
        total[0], total[1], total[2] = total[0] + axis[0], total[1] + axis[1], total[2] + axis[2]
        while len(self.samples) > self.window:
            ox, oy, oz = self.samples.popleft()
            total[0], total[1], total[2] = total[0] - ox, total[1] - oy, total[2] - oz

    def mean(self) -> Vec3 | None:
        """The unit mean axis, None before ``min_samples`` axes (or for a zero mean)."""
        if len(self.samples) < self.min_samples:
            return None
        x, y, z = self._sum
        length = math.sqrt(x * x + y * y + z * z)
        return None if length == 0.0 else (x / length, y / length, z / length)


@dataclass
class HandState:
    """The hand stage's whole state across frame sets (module doc)."""

    fixture: FixtureTrack
    bones: BoneLengthTracker
    fingers: dict[Finger, FingerTrack] = field(default_factory=lambda: {f: FingerTrack() for f in FINGERS})
    thumb_axis: AxisTrack = field(default_factory=AxisTrack)


__all__ = ["AxisTrack", "FingerTrack", "HandState"]
