"""The wrist fixture of any shape, identified from the data and followed through a session.

Conventions: ``../shared/session-format.md`` ("The wrist fixture and the base frame"):
``w1`` (radial) and ``w2`` (ulnar) end the triangle's base, ``w3`` is the apex (dorsal);
X is normal to the triangle towards the hand, Z from the foot ``P`` of ``w3`` on
``w1 w2`` towards ``w3``, ``Y = Z x X`` (radial).

Of the six labellings of three points, the three that swap two labels flip X: the
**hand** decides which three are left (X points towards the centroid of the finger
markers, whose colours say they are fingers, never from labels). The three left are
the three choices of the apex; they are told apart by, in this order:

1. **the triangle's sides**, where known: measured (``<fixture>`` of
   hand_dimensions.xml) or learned from the session (the median of the labelled side
   lengths of the last ``window`` frame sets, used from ``min_samples`` on). A
   scalene or isosceles triangle leaves one labelling (an isosceles triangle's three
   rotations have different labelled sides); only a near-equilateral one leaves more;
2. **the last frame set** (the fixture is followed): the labelling whose markers are
   nearest to the last labelled ones, if every marker moved less than half the
   triangle's shortest side (then no other labelling can be as near);
3. **the hand's radial direction**: the finger colours' centroids lie in the order
   index, middle, ring, little from radial to ulnar whatever the flexion (abduction
   spreads them, flexion keeps them in their planes); the labelling whose Y is
   nearest to that direction wins if it leads the next by ``min_hand_margin_deg``.

Where only two of the three markers were reconstructed, the fixture is **followed**
from the last frame set that had all three (at most ``max_gap`` frame sets back): each
of the two must lie within half the shortest side of one last marker, and the third is
placed by the last triangle moved onto them; it gives the base frame, but is not
labelled (it was not seen).

A learned triangle starts from the hand's labelling; where the hand's confident
choice disagrees with the learned labels for ``relabel_after`` frame sets in a row,
the learned triangle is relabelled (one ambiguous frame set never swaps labels, a
persistent disagreement does); where exactly three wrist points fail to match the
learned triangle ``relabel_after`` times in a row, it is learned again (it was learned
from frame sets that were wrong). More wrist-sized points than three (a reflection, a
split marker) are searched triple by triple with the same rules.

The state (:class:`FixtureTrack`) is small and explicit: the side samples, the last
labelled markers and the disagreement count. A failure is a value: :class:`WristFixture`
with ``ok`` False and a ``reason``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from itertools import combinations, permutations

import numpy as np

from handle_app.core.hand.anatomy import FINGERS, WRIST_MARKERS, Finger
from handle_app.core.hand.base_frame import base_frame_from_fixture
from handle_app.core.hand.vec3 import Vec3, add, cross, dot, norm, scale, sub, unit, vec3
from handle_app.core.session.hand_dimensions import HandDimensions, MeasuredFixture

MAX_WRIST_CANDIDATES = 8
"""More wrist-kind points than this are not searched (C(8, 3) * 6 = 336 labellings)."""

Sides = tuple[float, float, float]
"""Labelled side lengths, mm: ``|w1 w2|``, ``|w2 w3|``, ``|w3 w1|``."""

# the six labellings of a triple (a, b, c): positions of w1, w2, w3 in it; the first
# three keep the triple's cyclic order (one handedness), the last three reverse it
_ORDERS: tuple[tuple[int, int, int], ...] = ((0, 1, 2), (1, 2, 0), (2, 0, 1), (0, 2, 1), (2, 1, 0), (1, 0, 2))
_RADIAL_WEIGHT: dict[Finger, float] = {
    Finger.INDEX: 1.5,
    Finger.MIDDLE: 0.5,
    Finger.RING: -0.5,
    Finger.LITTLE: -1.5,
}
"""Position of each long finger across the hand, radial positive (the fingers' order)."""


class LabelSource(StrEnum):
    """What decided the fixture's labels in a frame set."""

    SIDES = "sides"  # the triangle's side lengths left one labelling
    FOLLOWED = "followed"  # nearest to the last frame set's labelled markers
    HAND = "hand"  # the hand's radial direction


@dataclass(frozen=True)
class FixtureOptions:
    """Thresholds of the fixture's identification (module doc).

    Attributes:
        side_tolerance: mm a labelled side may deviate from the known triangle's.
        window: labelled frame sets the learned triangle's median is taken over.
        min_samples: labelled frame sets before the learned triangle is used.
        max_gap: frame sets after which the last labelled markers are not followed.
        min_hand_margin_deg: the hand's lead (degrees) over the next labelling.
        relabel_after: confident disagreements of the hand in a row that relabel a
            learned triangle, and mismatching frame sets in a row that make it learned again.
    """

    side_tolerance: float = 4.0
    window: int = 60
    min_samples: int = 5
    max_gap: int = 10
    min_hand_margin_deg: float = 25.0
    relabel_after: int = 15


@dataclass
class FixtureTrack:
    """The fixture's state across frame sets (module doc).

    Attributes:
        measured: the measured triangle's sides (``<fixture>``), else None.
        samples: labelled sides of the last labelled frame sets (a learned triangle).
        last_markers: ``w1 w2 w3`` -> (x, y, z) of the last labelled frame set.
        last_frame: its frame index.
        disagreements: confident hand choices in a row that differ from the labels.
        rejections: frame sets in a row whose three wrist points do not match the
            learned triangle.
    """

    measured: Sides | None = None
    samples: deque[Sides] = field(default_factory=deque)
    last_markers: dict[str, Vec3] = field(default_factory=dict)
    last_frame: int | None = None
    disagreements: int = 0
    rejections: int = 0

    @classmethod
    def of(cls, dims: HandDimensions) -> FixtureTrack:
        """The starting state: the measured triangle of ``dims`` if it has one."""
        return cls(measured=None if dims.fixture is None else measured_sides(dims.fixture))

    def sides(self, options: FixtureOptions) -> Sides | None:
        """The triangle's labelled sides: measured, learned (enough samples) or None."""
        if self.measured is not None:
            return self.measured
        if len(self.samples) < options.min_samples:
            return None
        columns = list(zip(*self.samples, strict=True))
        return (_median(columns[0]), _median(columns[1]), _median(columns[2]))


@dataclass(frozen=True)
class HandCue:
    """Where the hand is, from the finger markers' colours (reference frame, mm).

    Attributes:
        centroid: (x, y, z) where the finger markers are (:func:`hand_cue`).
        radial: direction from the ulnar to the radial fingers (not unit), or None
            where fewer than two of index to little (or thumb and one) were seen.
    """

    centroid: Vec3
    radial: Vec3 | None


def hand_cue(points_of: Mapping[Finger, np.ndarray]) -> HandCue | None:
    """The :class:`HandCue` of each finger's (n, 3) candidate points; None without any.

    The centroid is the per-coordinate median of the fingers' means (a stray point of
    one colour moves one mean, not the side of the triangle the hand is on)."""
    means: dict[Finger, Vec3] = {}
    for finger in FINGERS:
        pts = points_of.get(finger)
        if pts is None or len(pts) == 0:
            continue
        rows = np.asarray(pts, dtype=np.float64).reshape(-1, 3)
        sx, sy, sz = rows.sum(axis=0).tolist()
        means[finger] = (sx / len(rows), sy / len(rows), sz / len(rows))
    if not means:
        return None
    columns = list(zip(*means.values(), strict=True))
    centroid = (_median(columns[0]), _median(columns[1]), _median(columns[2]))
    long_fingers = [f for f in _RADIAL_WEIGHT if f in means]
    radial: Vec3 | None = None
    if len(long_fingers) >= 2:
        w_mean = sum(_RADIAL_WEIGHT[f] for f in long_fingers) / len(long_fingers)
        m_mean = scale(_sum(means[f] for f in long_fingers), 1.0 / len(long_fingers))
        radial = _sum(scale(sub(means[f], m_mean), _RADIAL_WEIGHT[f] - w_mean) for f in long_fingers)
    elif long_fingers and Finger.THUMB in means:
        radial = sub(means[Finger.THUMB], means[long_fingers[0]])
    return HandCue(centroid, radial)


@dataclass(frozen=True, eq=False)
class WristFixture:
    """The identified wrist fixture of one frame set, or why there is none.

    Attributes:
        ok: whether the three markers were identified.
        reason: why not (empty when ``ok``).
        indices: ``w1 w2 w3`` -> index into the candidate points given.
        markers: ``w1 w2 w3`` -> (3,) marker centre, mm, reference frame.
        reference_point: (3,) foot of the perpendicular from ``w3`` onto ``w1 w2``.
        base2ref: (4, 4) the base frame (thesis 4.6.1), origin at the RU centre.
        side_error: largest deviation (mm) of a labelled side from the known
            triangle's (NaN while the triangle is being learned).
        unused: indices of candidate points that are not fixture markers.
        source: what decided the labels.
        predicted: markers not reconstructed in this frame set, placed by the last
            frame set's triangle (in ``markers`` for the base frame; never labelled).
    """

    ok: bool
    reason: str = ""
    indices: dict[str, int] = field(default_factory=dict)
    markers: dict[str, np.ndarray] = field(default_factory=dict)
    reference_point: np.ndarray | None = None
    base2ref: np.ndarray | None = None
    side_error: float = float("nan")
    unused: tuple[int, ...] = ()
    source: LabelSource | None = None
    predicted: tuple[str, ...] = ()

    def __bool__(self) -> bool:
        return self.ok

    @property
    def ru_centre(self) -> np.ndarray:
        """(3,) the approximated RU (wrist) joint centre: the base frame's origin."""
        if self.base2ref is None:
            raise ValueError(f"no wrist fixture: {self.reason}")
        return self.base2ref[:3, 3].copy()


@dataclass(frozen=True)
class _Labelling:
    """One labelling of one triple: point indices of w1, w2, w3 and its frame's axes."""

    indices: tuple[int, int, int]
    foot: Vec3
    x: Vec3
    y: Vec3
    sides: Sides


def measured_sides(fixture: MeasuredFixture) -> Sides:
    """The labelled :data:`Sides` of a measured fixture."""
    return (fixture.side("w1", "w2"), fixture.side("w2", "w3"), fixture.side("w3", "w1"))


def _median(values: tuple[float, ...] | list[float]) -> float:
    ordered = sorted(values)
    k = len(ordered)
    return ordered[k // 2] if k % 2 else 0.5 * (ordered[k // 2 - 1] + ordered[k // 2])


def _sum(vectors: object) -> Vec3:
    x = y = z = 0.0
    for vx, vy, vz in vectors:  # type: ignore[attr-defined]
        x, y, z = x + vx, y + vy, z + vz
    return (x, y, z)


def _labelling(rows: list[Vec3], order: tuple[int, int, int]) -> _Labelling | None:
    """The frame of the labelling ``order`` (w1, w2, w3 rows); None for no triangle."""
    w1, w2, w3 = rows[order[0]], rows[order[1]], rows[order[2]]
    along = sub(w1, w2)
    base = norm(along)
    if base == 0.0:
        return None
    b = scale(along, 1.0 / base)
    foot = add(w2, scale(b, dot(sub(w3, w2), b)))
    up = sub(w3, foot)
    height = norm(up)
    if height == 0.0:
        return None
    z = scale(up, 1.0 / height)
    x = cross(b, z)
    y = cross(z, x)
    sides = (base, norm(sub(w2, w3)), norm(sub(w3, w1)))
    return _Labelling(order, foot, x, y, sides)


def _angle_deg(u: Vec3, v: Vec3) -> float:
    c = dot(unit(u), unit(v))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def _hand_angle(candidate: _Labelling, cue: HandCue) -> float | None:
    """Degrees between the candidate's Y and the hand's radial direction (made normal
    to the candidate's X); None where the hand gives none."""
    if cue.radial is None:
        return None
    r = sub(cue.radial, scale(candidate.x, dot(cue.radial, candidate.x)))
    if norm(r) == 0.0:
        return None
    return _angle_deg(candidate.y, r)


def _displacement(candidate: _Labelling, rows: list[Vec3], last: dict[str, Vec3]) -> float:
    """The largest distance (mm) of a labelled marker from its last position."""
    return max(
        norm(sub(rows[i], last[name])) for name, i in zip(WRIST_MARKERS, candidate.indices, strict=True)
    )


class FixtureIdentifier:
    """Labels the wrist fixture in each frame set, in frame order (module doc).

    Args:
        dims: the subject's hand (its optional measured ``<fixture>``; the marker and
            RU sizes for the base frame's origin).
        options: thresholds.
        track: the state to continue from (a new one from ``dims`` by default).
    """

    def __init__(
        self,
        dims: HandDimensions,
        *,
        options: FixtureOptions = FixtureOptions(),
        track: FixtureTrack | None = None,
    ) -> None:
        self.dims = dims
        self.options = options
        self.track = FixtureTrack.of(dims) if track is None else track
        self._computed: dict[tuple[int, int, int], _Labelling] = {}  # this frame set's labellings

    def identify(self, points: np.ndarray, cue: HandCue | None, *, frame: int) -> WristFixture:
        """Label the fixture among the (N, 3) wrist-kind ``points`` (mm, reference frame)
        of frame set ``frame``, with the hand's ``cue`` (:func:`hand_cue`), and update
        the track."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        n = len(pts)
        if n < 3:
            followed = self._two_followed(pts, frame) if n == 2 else None
            if followed is not None:
                return followed
            return WristFixture(False, f"{n} wrist marker(s) reconstructed; the base frame needs all 3")
        if n > MAX_WRIST_CANDIDATES:
            return WristFixture(
                False, f"{n} wrist-sized points reconstructed (at most {MAX_WRIST_CANDIDATES} are searched)"
            )
        rows: list[Vec3] = [(a, b, c) for a, b, c in pts.tolist()]
        track, options = self.track, self.options
        known = track.sides(options)
        orders = _ORDERS if cue is None else _ORDERS[:3]
        candidates: list[tuple[_Labelling, float]] = []
        self._computed = {}
        for triple in combinations(range(n), 3):
            for order in orders:
                labelling = _labelling(rows, (triple[order[0]], triple[order[1]], triple[order[2]]))
                if labelling is None:
                    continue
                # the hand's side of the triangle: flip the handedness where X points away
                if cue is not None and dot(labelling.x, sub(cue.centroid, labelling.foot)) < 0.0:
                    flipped = _labelling(
                        rows, (labelling.indices[1], labelling.indices[0], labelling.indices[2])
                    )
                    if flipped is None:
                        continue
                    labelling = flipped
                self._computed[labelling.indices] = labelling
                error = math.nan
                if known is not None:
                    error = max(abs(a - b) for a, b in zip(labelling.sides, known, strict=True))
                    if error > options.side_tolerance:
                        continue
                candidates.append((labelling, error))
        if not candidates:
            if known is None:
                return WristFixture(False, f"the {n} wrist markers form no triangle")
            if track.measured is None and n == 3:
                track.rejections += 1
                if track.rejections >= options.relabel_after:
                    track.samples.clear()  # the learned triangle is not this session's: learn again
                    track.rejections = 0
            return WristFixture(
                False,
                f"no three of the {n} wrist markers match the fixture triangle "
                f"(sides {', '.join(f'{v:.1f}' for v in known)} mm "
                f"{'measured' if track.measured is not None else 'learned from this session'}, "
                f"tolerance {options.side_tolerance:.1f} mm)",
            )
        chosen, source, reason = self._choose(candidates, rows, cue, frame)
        if chosen is None:
            return WristFixture(False, reason)
        labelling, error = chosen
        track.rejections = 0
        self._update(labelling, rows, frame, known)
        indices = dict(zip(WRIST_MARKERS, labelling.indices, strict=True))
        markers = {name: pts[i].copy() for name, i in indices.items()}
        return WristFixture(
            ok=True,
            indices=indices,
            markers=markers,
            reference_point=np.array(labelling.foot),
            base2ref=base_frame_from_fixture(markers, self.dims),
            side_error=error,
            unused=tuple(i for i in range(n) if i not in labelling.indices),
            source=source,
        )

    # ---------------------------------------------------------------------------
    def _choose(
        self,
        candidates: list[tuple[_Labelling, float]],
        rows: list[Vec3],
        cue: HandCue | None,
        frame: int,
    ) -> tuple[tuple[_Labelling, float] | None, LabelSource | None, str]:
        """The labelling the rules of the module doc decide, what decided it, or why none."""
        decided = candidates[0] if len(candidates) == 1 else self._followed(candidates, rows, frame)
        if decided is not None:
            checked = self._checked_by_hand(decided, rows, cue)
            if checked is not decided:
                return checked, LabelSource.HAND, ""
            return decided, LabelSource.SIDES if len(candidates) == 1 else LabelSource.FOLLOWED, ""
        by_hand = self._by_hand(candidates, cue)
        if by_hand is not None:
            self.track.disagreements = 0
            return by_hand, LabelSource.HAND, ""
        why = (
            "no finger markers show where the hand is"
            if cue is None
            else "the hand's radial direction does not decide"
        )
        return (
            None,
            None,
            f"the wrist markers fit the fixture triangle in {len(candidates)} ways, the last frame set "
            f"does not decide and {why}",
        )

    def _checked_by_hand(
        self, chosen: tuple[_Labelling, float], rows: list[Vec3], cue: HandCue | None
    ) -> tuple[_Labelling, float]:
        """``chosen`` (by the sides or the last frame set), or the hand's choice among the
        apexes of the same three points once it has disagreed ``relabel_after`` times in
        a row and the triangle is a learned one (module doc)."""
        track = self.track
        if track.measured is not None:
            return chosen
        labelling = chosen[0]
        i, j, k = labelling.indices
        rotations = [
            r
            for r in (self._computed.get(o) or _labelling(rows, o) for o in ((i, j, k), (j, k, i), (k, i, j)))
            if r is not None
        ]
        by_hand = self._by_hand([(r, math.nan) for r in rotations], cue)
        if by_hand is None:
            return chosen
        if by_hand[0].indices == labelling.indices:
            track.disagreements = 0
            return chosen
        track.disagreements += 1
        if track.disagreements < self.options.relabel_after:
            return chosen
        track.samples.clear()  # the learned labels were wrong: learn again from the hand's
        track.disagreements = 0
        return by_hand

    def _by_hand(
        self, candidates: list[tuple[_Labelling, float]], cue: HandCue | None
    ) -> tuple[_Labelling, float] | None:
        """The candidate whose Y is nearest the hand's radial direction, if it leads the
        next one of another labelling by the margin."""
        if cue is None or cue.radial is None:
            return None
        scored: list[tuple[float, int]] = []
        for k, (labelling, _) in enumerate(candidates):
            angle = _hand_angle(labelling, cue)
            if angle is not None:
                scored.append((angle, k))
        if not scored:
            return None
        scored.sort()
        best_angle, best = scored[0]
        if len(scored) > 1 and scored[1][0] - best_angle < self.options.min_hand_margin_deg:
            return None
        return candidates[best]

    def _followed(
        self, candidates: list[tuple[_Labelling, float]], rows: list[Vec3], frame: int
    ) -> tuple[_Labelling, float] | None:
        """The candidate nearest the last labelled markers, if each moved less than half
        the triangle's shortest side (then it is the only one that near)."""
        track = self.track
        if (
            track.last_frame is None
            or not track.last_markers
            or not 0 < frame - track.last_frame <= self.options.max_gap
        ):
            return None
        last = track.last_markers
        shortest = min(norm(sub(last[a], last[b])) for a, b in combinations(WRIST_MARKERS, 2))
        best: tuple[float, int] | None = None
        for k, (labelling, _) in enumerate(candidates):
            moved = _displacement(labelling, rows, last)
            if best is None or moved < best[0]:
                best = (moved, k)
        if best is None or best[0] >= 0.5 * shortest:
            return None
        return candidates[best[1]]

    def _two_followed(self, pts: np.ndarray, frame: int) -> WristFixture | None:
        """The fixture from two of its markers and the last frame set's (module doc),
        or None where they do not follow it.

        Each of the two (2, 3) points must lie within half the triangle's shortest side of
        one last marker (then no other labelling is as near), and their distance match
        those markers' within the side tolerance. The third marker is placed where the
        last triangle, moved by the least rotation that turns its two markers' side onto
        theirs (about their midpoint), puts it; it is not labelled (``predicted``)."""
        track, options = self.track, self.options
        if (
            track.last_frame is None
            or len(track.last_markers) != len(WRIST_MARKERS)
            or not 0 < frame - track.last_frame <= options.max_gap
        ):
            return None
        last = track.last_markers
        shortest = min(norm(sub(last[a], last[b])) for a, b in combinations(WRIST_MARKERS, 2))
        first, second = (vec3(p) for p in pts)
        moved, a, b = min(
            (max(norm(sub(first, last[a])), norm(sub(second, last[b]))), a, b)
            for a, b in permutations(WRIST_MARKERS, 2)
        )
        if moved >= 0.5 * shortest:
            return None
        if abs(norm(sub(first, second)) - norm(sub(last[a], last[b]))) > options.side_tolerance:
            return None
        (missing,) = (name for name in WRIST_MARKERS if name not in (a, b))
        rotation = _least_rotation(unit(sub(last[b], last[a])), unit(sub(second, first)))
        centre_last, centre = scale(add(last[a], last[b]), 0.5), scale(add(first, second), 0.5)
        offset = np.asarray(sub(last[missing], centre_last))
        placed = np.asarray(centre) + rotation @ offset
        markers = {a: pts[0].copy(), b: pts[1].copy(), missing: placed}
        track.last_markers = {name: vec3(markers[name]) for name in WRIST_MARKERS}
        return WristFixture(
            ok=True,
            indices={a: 0, b: 1},
            markers=markers,
            base2ref=base_frame_from_fixture(markers, self.dims),
            source=LabelSource.FOLLOWED,
            predicted=(missing,),
        )

    def _update(self, labelling: _Labelling, rows: list[Vec3], frame: int, known: Sides | None) -> None:
        track, options = self.track, self.options
        track.last_markers = {name: rows[i] for name, i in zip(WRIST_MARKERS, labelling.indices, strict=True)}
        track.last_frame = frame
        if track.measured is None and (
            known is None
            or max(abs(a - b) for a, b in zip(labelling.sides, known, strict=True)) <= options.side_tolerance
        ):
            track.samples.append(labelling.sides)
            while len(track.samples) > options.window:
                track.samples.popleft()


def _least_rotation(u: Vec3, v: Vec3) -> np.ndarray:
    """(3, 3) the rotation by the least angle that turns unit ``u`` onto unit ``v``
    (Rodrigues; the identity for equal, a half turn about a normal for opposite ones)."""
    axis, c = np.cross(u, v), float(dot(u, v))
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        if c > 0.0:
            return np.eye(3)
        normal = np.cross(u, (1.0, 0.0, 0.0) if abs(u[0]) < 0.9 else (0.0, 1.0, 0.0))
        normal = normal / np.linalg.norm(normal)
        return 2.0 * np.outer(normal, normal) - np.eye(3)
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + k + k @ k * ((1.0 - c) / (s * s))


def identify_wrist_fixture(
    points: np.ndarray,
    dims: HandDimensions,
    *,
    cue: HandCue | None = None,
    options: FixtureOptions = FixtureOptions(),
) -> WristFixture:
    """Label the fixture in one frame set on its own (no session to follow, module doc)."""
    return FixtureIdentifier(dims, options=options).identify(points, cue, frame=0)


__all__ = [
    "MAX_WRIST_CANDIDATES",
    "FixtureIdentifier",
    "FixtureOptions",
    "FixtureTrack",
    "HandCue",
    "LabelSource",
    "Sides",
    "WristFixture",
    "hand_cue",
    "identify_wrist_fixture",
    "measured_sides",
]
