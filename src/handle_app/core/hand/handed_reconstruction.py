"""The hand stage for either hand: which one (:mod:`~handle_app.core.hand.handedness`),
then a right hand as it is and a left one as its mirror image
(:mod:`~handle_app.core.hand.mirroring`).

:class:`HandedReconstructor` is what a session's processing uses in place of
:class:`~handle_app.core.hand.reconstruction.HandReconstructor` (which knows only the
right hand of the session format). Per frame set it lets the points vote (until the
decision stands), then hands them to the reconstructor of the session's hand, one per
hand with its own state (fixture, bone lengths, labels), so each follows its own
hand from frame set to frame set. While the hand is not known, the frame set is
reported failed with the reason, its points unassigned: never guessed. Where the
votes' majority changes hands after frame sets were written, each later frame set
says so.
"""

from __future__ import annotations

import numpy as np

from handle_app.core.hand.anatomy import FINGERS, Finger, Handedness
from handle_app.core.hand.fixture import hand_cue
from handle_app.core.hand.handedness import HandednessDecision, HandednessOptions, handedness_vote
from handle_app.core.hand.mirroring import left_hand_configuration, mirrored_points
from handle_app.core.hand.reconstruction import (
    STAGE,
    HandReconstructor,
    ReconstructionParameters,
    no_hand,
    positions_of,
)
from handle_app.core.imaging.blobs import MarkerKind
from handle_app.core.session.color_thresholds import ColorThresholds
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.session.output import HandConfiguration, Problem
from handle_app.core.stereo.points import MarkerPoint


class HandedReconstructor:
    """Reconstructs each frame set's hand, left or right, in frame order (module doc).

    Args:
        dims: the subject's hand (its optional ``<hand>`` decides which hand it is).
        thresholds: the colours.
        parameters: the hand stage's thresholds (for either hand; default ones).
        options: the handedness vote's thresholds (default ones).

    Raises:
        ProcessingError: as :class:`HandReconstructor`.
    """

    def __init__(
        self,
        dims: HandDimensions,
        thresholds: ColorThresholds,
        *,
        parameters: ReconstructionParameters | None = None,
        options: HandednessOptions | None = None,
    ) -> None:
        self.dims = dims
        self.thresholds = thresholds
        self.parameters = parameters = parameters or ReconstructionParameters()
        self.decision = HandednessDecision.of(dims, options or HandednessOptions())
        first = HandReconstructor(dims, thresholds, parameters=parameters)  # checks dims and colours
        self._reconstructors: dict[Handedness, HandReconstructor] = {Handedness.RIGHT: first}
        self._written_as: Handedness | None = None  # the hand of the frame sets written so far

    @property
    def hand(self) -> Handedness | None:
        """The session's hand as decided so far (None: not known)."""
        return self.decision.hand

    def _reconstructor(self, hand: Handedness) -> HandReconstructor:
        if hand not in self._reconstructors:
            self._reconstructors[hand] = HandReconstructor(
                self.dims, self.thresholds, parameters=self.parameters
            )
        return self._reconstructors[hand]

    def _vote(self, points: list[MarkerPoint]) -> None:
        finger_of_color = self._reconstructors[Handedness.RIGHT].finger_of_color
        wrist_color = self._reconstructors[Handedness.RIGHT].wrist_color
        wrist: list[np.ndarray] = []
        by_finger: dict[Finger, list[np.ndarray]] = {f: [] for f in FINGERS}
        for point, position in _finite(points):
            if point.kind is MarkerKind.WRIST:
                if point.color == wrist_color:
                    wrist.append(position)
            elif point.color in finger_of_color:
                by_finger[finger_of_color[point.color]].append(position)
        if len(wrist) != 3:
            return
        cue = hand_cue({f: np.array(p).reshape(-1, 3) for f, p in by_finger.items()})
        self.decision.add(handedness_vote(np.array(wrist), cue, self.dims, options=self.decision.options))

    def reconstruct(
        self, points: list[MarkerPoint], *, frame: int, timestamp: float | None = None
    ) -> HandConfiguration:
        """The hand configuration of one frame set from its marker points."""
        if self.decision.wants_votes:
            self._vote(points)
        hand = self.decision.hand
        if hand is None:
            unassigned = [position for _, position in _finite(points)]
            problem = Problem(STAGE, f"frame {frame}: no hand: {self.decision.why_unknown()}")
            return no_hand(frame, timestamp, unassigned, [problem])
        reconstructor = self._reconstructor(hand)
        if hand is Handedness.RIGHT:
            config = reconstructor.reconstruct(points, frame=frame, timestamp=timestamp)
        else:
            config = left_hand_configuration(
                reconstructor.reconstruct(mirrored_points(points), frame=frame, timestamp=timestamp)
            )
        contradiction = self.decision.contradiction()
        if contradiction is not None:
            config.problems.append(Problem(STAGE, f"frame {frame}: {contradiction}"))
        if self._written_as is not None and self._written_as is not hand:
            config.problems.append(
                Problem(
                    STAGE,
                    f"frame {frame}: processed as a {hand.value} hand, earlier frame sets as a "
                    f"{self._written_as.value} one ({self.decision.tally()}): those may be mislabelled; "
                    "say which hand it is in hand_dimensions.xml (<hand>left</hand> or <hand>right</hand>) "
                    "and process again",
                )
            )
        else:
            self._written_as = hand
        return config


def _finite(points: list[MarkerPoint]) -> list[tuple[MarkerPoint, np.ndarray]]:
    """The points whose position is three finite numbers, each with its (3,) position
    (a row of one array made for all: numpy calls per point cost more than the vote)."""
    positions, finite = positions_of(points)
    return [(point, positions[row]) for row, (point, ok) in enumerate(zip(points, finite, strict=True)) if ok]


__all__ = ["HandedReconstructor"]
