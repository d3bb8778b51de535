"""Bone lengths tracked across frames (thesis 4.3: lengths updated from complete sets).

The thesis updates the bone segment lengths "with the measured lengths in the situation
where a complete reconstruction ... was possible". Done naively (replace the length by
the last measurement) one bad frame moves the lengths and the next frame's assignment
follows it: the lengths drift. :class:`BoneLengthTracker` guards against that:

- only lengths between approximated joint centres of a finger whose four markers were
  all labelled unambiguously are offered (:meth:`BoneLengthTracker.update`);
- a measurement further than ``max_relative_deviation`` from the subject's measured
  length (``hand_dimensions.xml``, the anchor) is rejected;
- the estimate is the median of the last ``window`` accepted measurements (a few bad
  frames cannot move it), used once ``min_samples`` were accepted, and it is clipped
  to the same window around the anchor, so it can never walk away from the subject's
  hand however long the session.

Keys are ``(finger, bone)`` with the bone names of table 4.7 (``Finger.bones``); the
first bone is "segment 1", wrist joint to the CMC/MCP joint.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from handle_app.core.hand.anatomy import FINGERS, Finger
from handle_app.core.session.hand_dimensions import HandDimensions

BoneKey = tuple[Finger, str]


@dataclass
class BoneLengthTracker:
    """Running bone-length estimates anchored at the subject's measured lengths (module doc).

    Attributes:
        anchor: (finger, bone) -> measured length, mm (``hand_dimensions.xml``).
        window: how many accepted measurements the median is taken over.
        min_samples: accepted measurements needed before the median replaces the anchor.
        max_relative_deviation: accepted measurements and estimates stay within
            ``anchor * (1 +- max_relative_deviation)``.
    """

    anchor: dict[BoneKey, float]
    window: int = 60
    min_samples: int = 5
    max_relative_deviation: float = 0.15
    _history: dict[BoneKey, deque[float]] = field(default_factory=dict, repr=False)
    # the same window kept sorted, so the median is read, not sorted for
    _sorted: dict[BoneKey, list[float]] = field(default_factory=dict, repr=False)
    rejected: int = 0
    # estimates are asked for every frame set but change only when a sample arrives:
    # (finger -> (4,) lengths) computed since the last update of that finger
    _estimates: dict[Finger, np.ndarray] = field(default_factory=dict, repr=False)

    @classmethod
    def from_dimensions(
        cls,
        dims: HandDimensions,
        *,
        window: int = 60,
        min_samples: int = 5,
        max_relative_deviation: float = 0.15,
    ) -> BoneLengthTracker:
        """A tracker anchored at the bone lengths of ``dims``."""
        anchor = {(f, b): dims.bone_length(f, b) for f in FINGERS for b in f.bones}
        return cls(
            anchor, window=window, min_samples=min_samples, max_relative_deviation=max_relative_deviation
        )

    def length(self, finger: Finger, bone: str) -> float:
        """Current estimate of the bone's length, mm."""
        key = (finger, bone)
        anchor = self.anchor[key]
        window = self._sorted.get(key)
        if window is None or len(window) < self.min_samples:
            return anchor
        # the median as statistics.median takes it: the middle value, or the mean of two
        n = len(window)
        estimate = window[n // 2] if n % 2 == 1 else (window[n // 2 - 1] + window[n // 2]) / 2
        low, high = anchor * (1.0 - self.max_relative_deviation), anchor * (1.0 + self.max_relative_deviation)
        return min(max(estimate, low), high)

    def lengths(self, finger: Finger) -> np.ndarray:
        """(4,) current estimates of the finger's bones, wrist outwards (a new array)."""
        cached = self._estimates.get(finger)
        if cached is None:
            cached = self._estimates[finger] = np.array([self.length(finger, b) for b in finger.bones])
        return cached.copy()

    def samples(self, finger: Finger, bone: str) -> int:
        """How many accepted measurements the estimate of this bone holds."""
        return len(self._history.get((finger, bone), ()))

    def update(self, finger: Finger, measured: np.ndarray | Sequence[float]) -> int:
        """Offer the (4,) measured bone lengths of a complete chain; returns how many
        were accepted (the others deviated too far from the anchor)."""
        values: list[float] = np.asarray(measured, dtype=np.float64).reshape(len(finger.bones)).tolist()
        accepted = 0
        for bone, value in zip(finger.bones, values, strict=True):
            key = (finger, bone)
            anchor = self.anchor[key]
            if not math.isfinite(value) or abs(value - anchor) > self.max_relative_deviation * anchor:
                self.rejected += 1
                continue
            history = self._history.get(key)
            if history is None:
                history = self._history[key] = deque(maxlen=self.window)
                self._sorted[key] = []
            window = self._sorted[key]
            if history and len(history) == history.maxlen:  # the oldest leaves the window
                del window[bisect.bisect_left(window, history[0])]
            history.append(value)
            bisect.insort(window, value)
            accepted += 1
        if accepted:
            self._estimates.pop(finger, None)
        return accepted


__all__ = ["BoneKey", "BoneLengthTracker"]
