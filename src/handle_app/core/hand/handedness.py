"""Which hand a session shows: a left or a right one, told from the markers.

The session format's conventions are a right hand's (``../shared/session-format.md``,
"The wrist fixture and the base frame"): ``w1`` is radial, and with X normal to the
fixture's triangle towards the hand and Z from ``P`` to the apex ``w3``, ``Y = Z x X``
points radially, from ``w2`` to ``w1``. On a left hand, the mirror image, ``Z x X``
points ulnar: the labelling the right-hand rules choose is the wrong one. So the hand
stage first needs to know which hand it has (a left one it processes as its mirror
image, :mod:`~handle_app.core.hand.mirroring`).

``<hand>left</hand>`` (or ``right``) in hand_dimensions.xml says it. Without it, each
frame set with exactly three wrist-kind points and finger markers casts a **vote**:

1. of the six labellings of the three points, each has its own X (``unit(w1 - w2) x
   Z``); where it points to the hand (the finger colours' centroid, as
   :func:`~handle_app.core.hand.fixture.hand_cue` finds it) the labelling is a right
   hand's, where it points away a left hand's;
2. with a measured ``<fixture>``, only the labellings whose sides match it (within
   ``side_tolerance``) are kept; if they are all of one hand, that is the vote (a
   scalene or an isosceles triangle's sides give the hand away);
3. otherwise the fingers' order decides among the labellings whose Z (dorsal) faces
   the reference camera (the glove's markers are on the back of the hand, the side the
   cameras see; camera 2 is the reference frame's origin): the base ``w2 -> w1`` runs
   radially, and the finger colours' centroids lie index, middle, ring, little from
   radial to ulnar; the labelling whose base is nearest that direction is the vote if
   it leads the nearest labelling of the other hand by ``min_margin_deg``.

The session's hand is the votes' majority once it leads the other hand ``dominance``
to one; before any vote, or while neither leads so, the hand is not known and the
frame set is reported, not guessed (:class:`HandednessDecision`). A declared hand is
still checked: where the votes decide the other one, every frame set says so. Votes are counted
over the first ``max_votes`` frame sets that cast one (then the decision stands and
costs nothing more).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import permutations

import numpy as np

from handle_app.core.hand.anatomy import Handedness
from handle_app.core.hand.fixture import HandCue, measured_sides
from handle_app.core.hand.vec3 import Vec3, add, cross, dot, norm, scale, sub, unit
from handle_app.core.session.hand_dimensions import HandDimensions


@dataclass(frozen=True)
class HandednessOptions:
    """Thresholds of the handedness vote (module doc).

    Attributes:
        side_tolerance: mm a labelled side may deviate from the measured fixture's.
        min_margin_deg: how much nearer (degrees) the winning labelling's base must be
            to the fingers' radial direction than the other hand's nearest.
        dominance: how many votes for one hand per vote for the other decide.
        max_votes: votes counted before the decision stands.
    """

    side_tolerance: float = 4.0
    min_margin_deg: float = 25.0
    dominance: int = 4
    max_votes: int = 30


@dataclass(frozen=True)
class HandednessVote:
    """One frame set's vote: the hand, what decided it and by how much.

    Attributes:
        hand: the hand the frame set shows.
        by_sides: the measured fixture's sides decided (else the fingers' order).
        margin_deg: the fingers' lead over the other hand, degrees (NaN by the sides).
    """

    hand: Handedness
    by_sides: bool
    margin_deg: float = math.nan


def _angle_deg(u: Vec3, v: Vec3) -> float:
    c = dot(unit(u), unit(v))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def handedness_vote(
    wrist_points: np.ndarray,
    cue: HandCue | None,
    dims: HandDimensions,
    *,
    options: HandednessOptions = HandednessOptions(),
) -> HandednessVote | None:
    """The vote of one frame set (module doc): its (3, 3) wrist-kind points (mm,
    reference frame) and the hand's ``cue``; None where it does not decide."""
    pts = np.asarray(wrist_points, dtype=np.float64).reshape(-1, 3)
    if len(pts) != 3 or cue is None:
        return None
    rows: list[Vec3] = [(a, b, c) for a, b, c in pts.tolist()]
    known = None if dims.fixture is None else measured_sides(dims.fixture)
    found: list[tuple[Handedness, Vec3, Vec3, bool]] = []  # (hand, unit base w2 -> w1, X, Z faces camera 2)
    for i, j, k in permutations(range(3)):
        w1, w2, w3 = rows[i], rows[j], rows[k]
        base_length = norm(sub(w1, w2))
        if base_length == 0.0:
            return None
        b = scale(sub(w1, w2), 1.0 / base_length)
        foot = add(w2, scale(b, dot(sub(w3, w2), b)))
        up = sub(w3, foot)
        if norm(up) == 0.0:
            return None  # no triangle
        z = unit(up)
        x = cross(b, z)
        towards = dot(x, sub(cue.centroid, foot))
        if towards == 0.0:
            continue
        if known is not None:
            sides = (base_length, norm(sub(w2, w3)), norm(sub(w3, w1)))
            if max(abs(s - m) for s, m in zip(sides, known, strict=True)) > options.side_tolerance:
                continue
        facing = dot(z, foot) < 0.0  # towards the origin, camera 2
        found.append((Handedness.RIGHT if towards > 0.0 else Handedness.LEFT, b, x, facing))
    if not found:
        return None
    hands = {hand for hand, _, _, _ in found}
    if known is not None and len(hands) == 1:
        return HandednessVote(found[0][0], by_sides=True)
    if cue.radial is None:
        return None
    best: dict[Handedness, float] = {h: 180.0 for h in Handedness}
    for hand, b, x, facing in found:
        if not facing:
            continue
        radial = sub(cue.radial, scale(x, dot(cue.radial, x)))
        if norm(radial) == 0.0:
            return None
        best[hand] = min(best[hand], _angle_deg(b, radial))
    winner = min(best, key=lambda h: best[h])
    margin = max(best.values()) - best[winner]
    if margin < options.min_margin_deg:
        return None
    return HandednessVote(winner, by_sides=False, margin_deg=margin)


@dataclass
class HandednessDecision:
    """The session's hand as the votes so far decide it (module doc).

    Attributes:
        declared: hand_dimensions.xml's ``<hand>``, None where it says nothing.
        votes: votes so far per hand.
        options: thresholds.
    """

    declared: Handedness | None = None
    votes: dict[Handedness, int] = field(default_factory=lambda: {h: 0 for h in Handedness})
    options: HandednessOptions = field(default_factory=HandednessOptions)

    @classmethod
    def of(cls, dims: HandDimensions, options: HandednessOptions = HandednessOptions()) -> HandednessDecision:
        """The starting decision: ``dims.hand`` if it says which hand."""
        return cls(declared=dims.hand, options=options)

    @property
    def wants_votes(self) -> bool:
        """Whether a frame set's vote still counts (also where the hand is declared: the
        votes then check the declaration, :meth:`contradiction`)."""
        return sum(self.votes.values()) < self.options.max_votes

    def add(self, vote: HandednessVote | None) -> None:
        """Count ``vote`` (None: the frame set did not decide)."""
        if vote is not None and self.wants_votes:
            self.votes[vote.hand] += 1

    @property
    def hand(self) -> Handedness | None:
        """The session's hand, None while it is not known (no votes, or neither leads)."""
        return self.declared if self.declared is not None else self.voted

    @property
    def voted(self) -> Handedness | None:
        """The hand the votes alone decide (None: no votes, or neither leads)."""
        right, left = self.votes[Handedness.RIGHT], self.votes[Handedness.LEFT]
        dominance = self.options.dominance
        if right > 0 and right >= dominance * left:
            return Handedness.RIGHT
        if left > 0 and left >= dominance * right:
            return Handedness.LEFT
        return None

    def contradiction(self) -> str | None:
        """Why the declared hand looks wrong (the votes decide the other one), else None."""
        voted = self.voted
        if self.declared is None or voted is None or voted is self.declared:
            return None
        return (
            f"hand_dimensions.xml says <hand>{self.declared.value}</hand>, but the markers look like a "
            f"{voted.value} hand ({self.tally()}): check which hand wears the glove"
        )

    def tally(self) -> str:
        """The votes in words: ``"5 frame sets look like a right hand, 1 like a left one"``."""
        right, left = self.votes[Handedness.RIGHT], self.votes[Handedness.LEFT]
        return f"{right} frame set(s) look like a right hand, {left} like a left one"

    def why_unknown(self) -> str:
        """Why :attr:`hand` is None, and what to do."""
        right, left = self.votes[Handedness.RIGHT], self.votes[Handedness.LEFT]
        fix = "say which in hand_dimensions.xml (<hand>left</hand> or <hand>right</hand>)"
        if right + left == 0:
            return (
                "it is not known yet whether this is a left or a right hand (no frame set so far showed "
                f"three wrist markers and the fingers' order clearly); {fix}"
            )
        return f"cannot tell a left from a right hand: {self.tally()}; {fix}"


__all__ = ["HandednessDecision", "HandednessOptions", "HandednessVote", "handedness_vote"]
