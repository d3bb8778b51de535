"""Assignment of one finger's markers to its joints (thesis 4.3, made robust).

The thesis labels a complete set (four markers of a finger's colour) by a closest-point
rule and an "m1/m2/m3" rule for the last three, and an incomplete set by walking from
the wrist reference point to the next closest marker while its distance is within
5 mm of the bone length. Both fail quietly: the m1/m2/m3 rule mislabels a curled finger
(the tip can be closer to the MCP than the DIP is), a spurious point of the colour is
taken as a joint, and with the joints flexed the marker distances exceed the bone
lengths by more than 5 mm (the markers ride ``joint radius + marker radius`` above the
joint centres on the bisector normal, thesis 4.4).

Here every ordered selection of the candidate points is a hypothesis of a chain
prefix (RU centre, then CMC/MCP, ...). A hypothesis is *plausible* when

- every marker-to-marker distance lies in its **distance band**: the range the
  marker distance takes for the tracked bone length over the joint's flexion range
  (static limits widened by ``angle_margin_deg``, planar marker model below), widened
  by ``distance_tolerance`` (the thesis's 5 mm);
- the marker chain never turns by more than ``max_turn_deg`` at a marker.

The longest plausible prefix wins (a complete chain if there is one); among equally
long ones the lowest cost (sum of squared distances from the band centres, in band
half-widths). If another hypothesis of that length is within ``ambiguity_margin`` of
the best cost, only the prefix the close hypotheses agree on is labelled: a wrong label
is worse than none. Points not in the chosen prefix stay unassigned.

Planar marker model of one bone of length ``L`` (x along the bone, z dorsal): the
proximal marker sits at ``R1 (-sin b1, cos b1)``, the distal one at
``(L + R2 sin b2, R2 cos b2)``, ``b`` half the joint's flexion (0 at a fingertip; the
thumb's CMC marker is perpendicular to the metacarpal, ``b1 = 0``, and its angle to
the carpal segment is unknown, ``b2`` in +-60 degrees); ``R1 = 0`` for the RU centre.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from handle_app.core.hand.anatomy import FINGERTIP, Finger
from handle_app.core.hand.limits import THESIS_LIMITS, DofKind, JointLimits, dof
from handle_app.core.hand.vec3 import Vec3, vec3
from handle_app.core.session.hand_dimensions import HandDimensions

FOLLOW_NEAR = 0.25
"""A followed hypothesis moves each marker less than this fraction of the shortest
spacing of the last labelled markers ..."""
FOLLOW_FAR = 0.5
"""... and every other one moves a marker more than this fraction (choose_labelling)."""
THUMB_CMC_MARKER_ANGLE_DEG = 60.0
"""Half range of the thumb CMC marker's direction relative to the carpal segment."""
_GRID = 13


@dataclass(frozen=True)
class AssignmentOptions:
    """How a finger's markers are assigned (module doc).

    Attributes:
        distance_tolerance: mm added on both sides of each distance band (thesis: 5 mm).
        angle_margin_deg: degrees by which the static joint limits are widened for the
            bands (subjects and marker slip exceed the tables a little).
        max_turn_deg: largest turn of the marker chain at one marker.
        ambiguity_margin: cost difference under which two hypotheses are ambiguous.
        max_candidates: more points of one colour than this are not searched.
    """

    distance_tolerance: float = 5.0
    angle_margin_deg: float = 10.0
    max_turn_deg: float = 150.0
    ambiguity_margin: float = 0.5
    max_candidates: int = 8


@dataclass(frozen=True)
class DistanceBand:
    """Plausible marker distances of one chain segment, mm (tolerance included)."""

    low: float
    high: float

    @property
    def centre(self) -> float:
        return 0.5 * (self.low + self.high)

    @property
    def half_width(self) -> float:
        return 0.5 * (self.high - self.low)

    def contains(self, distance: float) -> bool:
        return self.low <= distance <= self.high


@dataclass(frozen=True)
class ChainAssignment:
    """The labelled prefix of one finger's chain.

    Attributes:
        finger: the finger.
        indices: indices into the candidate points, wrist outwards: the first is the
            CMC (thumb) or MCP marker, then the next joints, the fourth the tip.
        reason: why the chain is shorter than four (empty for a complete chain).
        ambiguous: whether close competing hypotheses shortened the chain.
        cost: the chosen hypothesis's cost (0 for an empty chain).
        after_gap: indices of the points labelled beyond one missing marker (slots
            ``len(indices) + 1`` on), where no other hypothesis competes.
        followed: whether the last frame sets' labels decided between close hypotheses.
    """

    finger: Finger
    indices: tuple[int, ...]
    reason: str = ""
    ambiguous: bool = False
    cost: float = 0.0
    after_gap: tuple[int, ...] = ()
    followed: bool = False

    @property
    def complete(self) -> bool:
        """All four markers (joints and tip) labelled."""
        return len(self.indices) == len(self.finger.marker_joints)

    @property
    def joints(self) -> tuple[str, ...]:
        """Marker names of the labelled prefix (``mcp pip ...``)."""
        return self.finger.marker_joints[: len(self.indices)]

    @property
    def joints_after_gap(self) -> tuple[str, ...]:
        """Marker names of :attr:`after_gap`."""
        start = len(self.indices) + 1
        return self.finger.marker_joints[start : start + len(self.after_gap)]

    def labelled(self) -> dict[int, int]:
        """Slot (``Finger.marker_joints`` index) -> point index of every labelled marker."""
        out = dict(enumerate(self.indices))
        out.update({len(self.indices) + 1 + k: i for k, i in enumerate(self.after_gap)})
        return out


def marker_offsets(finger: Finger, dims: HandDimensions) -> np.ndarray:
    """(4,) distance of each marker centre from its joint centre: joint radius plus
    finger marker radius, wrist outwards (last: the fingertip)."""
    r = dims.finger_marker_diameter / 2.0
    return np.array([dims.joint_diameter(finger, j) / 2.0 + r for j in finger.marker_joints])


def _half_angle_range(finger: Finger, joint: str, limits: JointLimits, margin: float) -> np.ndarray:
    if joint == FINGERTIP:
        return np.zeros(1)
    if finger is Finger.THUMB and joint == "cmc":
        return np.zeros(1)
    r = limits[dof(finger, joint, DofKind.FLEXION)]
    return np.linspace(r.lower - margin, r.upper + margin, _GRID) / 2.0


def _joint_half_angles(
    finger: Finger, joint: str, limits: JointLimits, margin: float, *, distal: bool
) -> np.ndarray:
    """Half angles (rad) of a marker's tilt at ``joint``: proximal end (``distal`` False)
    or distal end of a segment."""
    if distal and finger is Finger.THUMB and joint == "cmc":
        half = np.radians(THUMB_CMC_MARKER_ANGLE_DEG)
        return np.linspace(-half, half, _GRID)
    return _half_angle_range(finger, joint, limits, margin)


def _mid_angles(finger: Finger, joint: str, limits: JointLimits, margin: float) -> np.ndarray:
    """Flexion angles (rad) of a joint a span skips."""
    if finger is Finger.THUMB and joint == "cmc":
        half = np.radians(THUMB_CMC_MARKER_ANGLE_DEG)
        return np.linspace(-half, half, _GRID)
    r = limits[dof(finger, joint, DofKind.FLEXION)]
    return np.linspace(r.lower - margin, r.upper + margin, _GRID)


BandLimits = dict[tuple[int, int], tuple[float, float, float, float]]
"""Band key -> ``(low, high, centre, half width)`` of its :class:`DistanceBand`."""

REFERENCE_GAP_MM = 1.0
"""Grid values this close to a band's end are re-evaluated for new lengths (DistanceBandModel)."""
ROUNDING_MARGIN_MM = 1e-9
"""Margin for rounding in the test that the kept grid values still make the band ends."""


@dataclass(frozen=True, eq=False)
class _KeptExtremes:
    """The grid values near each segment's band ends at ``lengths`` (DistanceBandModel).

    Attributes:
        lengths: the 4 bone lengths and 0.0 of the full evaluation.
        terms: the fixed terms (DistanceBandModel._terms) of the kept grid values,
            segment after segment.
        starts: (S,) each segment's first entry in ``rows``.
        top_out, bot_out: per segment, the largest and smallest distance of a segment's other
            grid values at ``lengths`` (-inf/inf where none).
    """

    lengths: list[float]
    terms: tuple[np.ndarray, ...]
    starts: np.ndarray
    top_out: list[float]
    bot_out: list[float]


class DistanceBandModel:
    """:func:`distance_bands` of one finger for any bone lengths, its trigonometry done once.

    The bands depend on the bone lengths (tracked, so they change from frame set to
    frame set) and on the joint limits and marker offsets (fixed). The fixed terms of
    every segment's grid (proximal tilt ``B1`` x skipped flexion ``P`` x distal tilt
    ``B2``, module doc) are computed here once and all segments' grids are flattened
    into one array, so the bands for new lengths are a dozen numpy operations on a
    few thousand values, their minima and maxima per segment by ``reduceat`` (one
    small grid per segment would cost ten times as much in call overhead). The bands
    of the last lengths asked for are kept, so an unchanged estimate costs nothing.
    Each grid value is computed by the same operations as a segment-by-segment
    evaluation, so the bands are the same to the last bit.

    The tracked lengths drift slowly, and a band's ends are made by one or two grid
    values. So after a full evaluation at lengths ``L0`` the model keeps, per
    segment, the grid values within ``REFERENCE_GAP_MM`` of its minimum or maximum
    there, and the nearest of the others (``top_out``, ``bot_out``). A marker distance
    moves by at most ``|dl1| + |dl2|`` when its segment's two bone lengths move by
    ``dl1`` and ``dl2`` (triangle inequality: it is the length of a vector that is
    linear in them with unit coefficients), so for new lengths the kept values alone
    give the exact ends as long as ``top_out + |dl1| + |dl2|`` stays below their
    maximum and ``bot_out - |dl1| - |dl2|`` above their minimum (with a margin for
    rounding); otherwise all values are evaluated again and the kept set renewed.
    """

    def __init__(
        self,
        finger: Finger,
        dims: HandDimensions,
        *,
        options: AssignmentOptions = AssignmentOptions(),
        limits: JointLimits = THESIS_LIMITS,
    ) -> None:
        self.finger = finger
        self.tolerance = options.distance_tolerance
        margin = np.radians(options.angle_margin_deg)
        radii = marker_offsets(finger, dims)
        joints = finger.marker_joints
        no_length = len(joints)  # index of the 0.0 appended to the lengths
        self._keys: list[tuple[int, int]] = []
        starts: list[int] = []
        terms: dict[str, list[np.ndarray]] = {
            k: [] for k in ("first", "second", "cos_p", "sin_p", "m2x", "m2z", "m1x", "m1z")
        }
        size = 0
        for i in range(-1, len(joints) - 1):
            for j in (i + 1, i + 2):
                if j >= len(joints):
                    continue
                if i < 0:
                    r1, b1 = 0.0, np.zeros(1)
                else:
                    r1, b1 = (
                        float(radii[i]),
                        _joint_half_angles(finger, joints[i], limits, margin, distal=False),
                    )
                r2 = float(radii[j])
                b2 = _joint_half_angles(finger, joints[j], limits, margin, distal=True)
                mids = np.zeros(1) if j == i + 1 else _mid_angles(finger, joints[i + 1], limits, margin)
                B1, P, B2 = np.meshgrid(b1, mids, b2, indexing="ij")
                along_x, along_z = np.cos(P), -np.sin(P)
                dorsal_x, dorsal_z = np.sin(P), np.cos(P)
                # the first bone (lengths[i + 1]) along x; the second (lengths[j] for a
                # span, none for one bone) turned palmar (-z) by the skipped joint's flexion
                terms["first"].append(np.full(B1.size, i + 1))
                terms["second"].append(np.full(B1.size, j if j == i + 2 else no_length))
                terms["cos_p"].append(np.cos(P).ravel())
                terms["sin_p"].append(np.sin(P).ravel())
                terms["m2x"].append((r2 * (np.sin(B2) * along_x + np.cos(B2) * dorsal_x)).ravel())
                terms["m2z"].append((r2 * (np.sin(B2) * along_z + np.cos(B2) * dorsal_z)).ravel())
                terms["m1x"].append((r1 * np.sin(B1)).ravel())
                terms["m1z"].append((r1 * np.cos(B1)).ravel())
                self._keys.append((i, j))
                starts.append(size)
                size += B1.size
        flat = {k: np.concatenate(v) for k, v in terms.items()}
        self._first, self._second = flat["first"], flat["second"]
        self._cos_p, self._sin_p = flat["cos_p"], flat["sin_p"]
        self._marker2_x, self._marker2_z = flat["m2x"], flat["m2z"]
        self._marker1_x, self._marker1_z = flat["m1x"], flat["m1z"]
        self._starts = np.array(starts)
        # per segment, the index of its first and second bone length in ``padded``
        self._segment_lengths = [i + 1 for i, _ in self._keys]
        self._segment_lengths_second = [j if j == i + 2 else no_length for i, j in self._keys]
        self._last_bands: tuple[tuple[float, ...], dict[tuple[int, int], DistanceBand]] | None = None
        self._last_limits: tuple[tuple[float, ...], BandLimits] | None = None
        self._kept: _KeptExtremes | None = None

    def bands(self, lengths: np.ndarray) -> dict[tuple[int, int], DistanceBand]:
        """The finger's bands for its (4,) bone ``lengths``, mm (see :func:`distance_bands`)."""
        key = tuple(np.asarray(lengths, dtype=np.float64).reshape(-1).tolist())
        if self._last_bands is None or self._last_bands[0] != key:
            low, high = self._ends(key)
            bands = {k: DistanceBand(lo, hi) for k, lo, hi in zip(self._keys, low, high, strict=True)}
            self._last_bands = (key, bands)
        return dict(self._last_bands[1])

    def limits(self, lengths: Sequence[float] | np.ndarray) -> BandLimits:
        """:func:`band_limits` of :meth:`bands` (the same numbers, without the band objects)."""
        key = tuple(np.asarray(lengths, dtype=np.float64).reshape(-1).tolist())
        if self._last_limits is None or self._last_limits[0] != key:
            low, high = self._ends(key)
            limits = {
                k: (lo, hi, 0.5 * (lo + hi), 0.5 * (hi - lo))  # DistanceBand's centre and half width
                for k, lo, hi in zip(self._keys, low, high, strict=True)
            }
            self._last_limits = (key, limits)
        return dict(self._last_limits[1])

    def _ends(self, key: tuple[float, ...]) -> tuple[list[float], list[float]]:
        """Every band's (low, high) for the bone lengths ``key``."""
        padded = np.array((*key, 0.0))
        ends = self._kept_ends(padded, key) if self._kept is not None else None
        if ends is None:
            d = self._distances(padded)
            ends = (
                np.minimum.reduceat(d, self._starts).tolist(),
                np.maximum.reduceat(d, self._starts).tolist(),
            )
            self._keep_extremes(padded, d)
        tolerance = self.tolerance
        return [lo - tolerance for lo in ends[0]], [hi + tolerance for hi in ends[1]]

    def _distances(self, padded: np.ndarray, terms: tuple[np.ndarray, ...] | None = None) -> np.ndarray:
        """The marker distances of the grid values for the (5,) lengths ``padded`` (the
        bone lengths and a 0.0): all, or those of ``terms`` (:meth:`_terms` of a subset)."""
        first, second, cos_p, sin_p, marker2_x, marker2_z, marker1_x, marker1_z = terms or self._terms()
        l1, l2 = padded[first], padded[second]
        mx = (l1 + l2 * cos_p) + marker2_x
        mz = (-l2 * sin_p) + marker2_z
        return np.asarray(np.hypot(mx + marker1_x, mz - marker1_z))

    def _terms(self, rows: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
        """The fixed terms of every grid value (or of ``rows``), in :meth:`_distances`' order."""
        terms = (
            self._first,
            self._second,
            self._cos_p,
            self._sin_p,
            self._marker2_x,
            self._marker2_z,
            self._marker1_x,
            self._marker1_z,
        )
        return terms if rows is None else tuple(t[rows] for t in terms)

    def _keep_extremes(self, padded: np.ndarray, d: np.ndarray) -> None:
        """Keep the grid values near each segment's ends at ``padded`` (class doc)."""
        rows: list[np.ndarray] = []
        starts: list[int] = []
        top_out: list[float] = []
        bot_out: list[float] = []
        bounds = [*self._starts.tolist(), len(d)]
        for start, end in itertools.pairwise(bounds):
            segment = d[start:end]
            near = (segment >= segment.max() - REFERENCE_GAP_MM) | (
                segment <= segment.min() + REFERENCE_GAP_MM
            )
            starts.append(sum(len(r) for r in rows))
            rows.append(start + np.nonzero(near)[0])
            others = segment[~near]
            top_out.append(float(others.max()) if len(others) else -math.inf)
            bot_out.append(float(others.min()) if len(others) else math.inf)
        kept = np.concatenate(rows)
        self._kept = _KeptExtremes(
            lengths=padded.tolist(),
            terms=self._terms(kept),
            starts=np.array(starts),
            top_out=top_out,
            bot_out=bot_out,
        )

    def _kept_ends(
        self, padded: np.ndarray, key: tuple[float, ...]
    ) -> tuple[list[float], list[float]] | None:
        """Each segment's (min, max) distance from the kept grid values for the lengths
        ``key`` (``padded``: with a 0.0 appended), or None where they cannot be shown to
        be the ends (class doc)."""
        kept = self._kept
        assert kept is not None
        d = self._distances(padded, kept.terms)
        low = np.minimum.reduceat(d, kept.starts).tolist()
        high = np.maximum.reduceat(d, kept.starts).tolist()
        # the test on seven numbers: plain floats
        moved = [abs(a - b) for a, b in zip(key, kept.lengths, strict=False)]  # the 0.0 never moves
        moved.append(0.0)
        for first, second, top, bottom, lo, hi in zip(
            self._segment_lengths,
            self._segment_lengths_second,
            kept.top_out,
            kept.bot_out,
            low,
            high,
            strict=True,
        ):
            reach = moved[first] + moved[second] + ROUNDING_MARGIN_MM
            if not (top + reach < hi and bottom - reach > lo):
                return None
        return low, high


def distance_bands(
    finger: Finger,
    lengths: np.ndarray,
    dims: HandDimensions,
    *,
    options: AssignmentOptions = AssignmentOptions(),
    limits: JointLimits = THESIS_LIMITS,
) -> dict[tuple[int, int], DistanceBand]:
    """Distance bands between chain slots for the (4,) bone ``lengths`` (mm) of ``finger``.

    Keys ``(i, j)``: slot ``i`` (-1: the RU centre; 0..3: ``Finger.marker_joints``) to slot
    ``j``, for ``j = i + 1`` (one bone) and ``j = i + 2`` (a span over one missing
    marker, the skipped joint anywhere in its flexion range); module doc. Per frame set,
    use a :class:`DistanceBandModel` (same bands, trigonometry once).
    """
    return DistanceBandModel(finger, dims, options=options, limits=limits).bands(lengths)


def band_limits(bands: dict[tuple[int, int], DistanceBand]) -> BandLimits:
    """The bands as plain numbers, as :func:`assign_finger`'s search reads them."""
    return {key: (b.low, b.high, b.centre, b.half_width) for key, b in bands.items()}


def assign_finger(
    finger: Finger,
    points: np.ndarray,
    ru_centre: np.ndarray,
    bands: dict[tuple[int, int], DistanceBand],
    *,
    options: AssignmentOptions = AssignmentOptions(),
) -> ChainAssignment:
    """Label the finger's markers among the (N, 3) candidate ``points`` of its colour.

    Hypotheses may skip one slot (a missing marker, bridged by the span band). A
    hypothesis with a gap competes by its cost like any other: a marker shifted into
    the slot of a missing one (a curled finger's DIP taken for its PIP) fits that slot's
    band about as well as the truth only when it is; where it fits clearly worse (the
    common case of a curled finger whose DIP and tip are hidden), treating every gap
    hypothesis as a close competitor would leave its visible PIP unlabelled in every
    frame set, with nothing in later frame sets to decide it either.

    Args:
        finger: the finger.
        points: (N, 3) mm, reference frame: every reconstructed point of the colour.
        ru_centre: (3,) the RU joint centre (the chain's root).
        bands: :func:`distance_bands`.
        options: the search's thresholds.

    Returns:
        The labelled chain prefix (possibly empty, with the reason).
    """
    return assign_finger_with_limits(finger, points, ru_centre, band_limits(bands), options=options)


def assign_finger_with_limits(
    finger: Finger,
    points: np.ndarray,
    ru_centre: np.ndarray,
    limits: BandLimits,
    *,
    options: AssignmentOptions = AssignmentOptions(),
    previous: Mapping[int, Vec3] | None = None,
) -> ChainAssignment:
    """:func:`assign_finger` with the bands as :func:`band_limits` (or
    :meth:`DistanceBandModel.limits`) give them; ``previous`` (slot -> last labelled
    position, reference frame) lets the last frame sets decide between close
    hypotheses (:func:`choose_labelling`)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    n = len(pts)
    if n == 0:
        return ChainAssignment(finger, (), reason="no marker of its colour was reconstructed")
    if n > options.max_candidates:
        return ChainAssignment(
            finger, (), reason=f"{n} points of its colour (at most {options.max_candidates} are searched)"
        )
    cos_max_turn = float(np.cos(np.radians(options.max_turn_deg)))
    n_slots = len(finger.marker_joints)
    # the search visits a few dozen hypotheses of at most nine 3-vectors: plain floats
    # (lists) are several times faster here than numpy calls on 3-vectors
    nodes: list[list[float]] = [*pts.tolist(), list(vec3(np.asarray(ru_centre, dtype=np.float64)))]
    dist = _distances(nodes)  # node n is the RU centre
    found = _hypotheses(n, n_slots, nodes, dist, limits=limits, cos_max_turn=cos_max_turn)
    return choose_labelling(finger, found, n_points=n, options=options, nodes=nodes, previous=previous)


def choose_labelling(
    finger: Finger,
    found: list[tuple[tuple[int, ...], float, int]],
    *,
    n_points: int,
    options: AssignmentOptions = AssignmentOptions(),
    nodes: Sequence[Sequence[float]] | None = None,
    previous: Mapping[int, Vec3] | None = None,
) -> ChainAssignment:
    """The assignment the search's hypotheses decide (:func:`assign_finger`).

    Where close hypotheses compete, the one that moves each marker by less than
    :data:`FOLLOW_NEAR` of the shortest spacing of the ``previous`` labelled markers
    (at least two) while every other moves one by more than :data:`FOLLOW_FAR`, or puts
    a point where another slot's marker was, wins (the finger is followed); else only
    the prefix the close hypotheses agree on is labelled. A chain that reaches the tip
    with one missing marker is labelled beyond the gap where no other hypothesis competes.

    Args:
        finger: the finger.
        found: every hypothesis the search reached: (slots (point index per joint,
            -1 for a gap), cost, number of points labelled); the empty one included.
        n_points: candidate points of the colour.
        options: the search's thresholds (the ambiguity margin).
        nodes: the candidate points (rows), for following.
        previous: slot -> (x, y, z) of the last labelled markers.
    """
    n, n_slots = n_points, len(finger.marker_joints)
    most = max(count for _, _, count in found)
    if most == 0:
        return ChainAssignment(
            finger, (), reason=f"none of its {n} point(s) is at a plausible distance from the wrist joint"
        )
    candidates = sorted(((s, c) for s, c, count in found if count == most and s[-1] >= 0), key=lambda x: x[1])
    best, best_cost = candidates[0]
    close = [s for s, c in candidates if c - best_cost < options.ambiguity_margin]
    ambiguous = any(s != best for s in close)
    followed = False
    if ambiguous and nodes is not None and previous:
        winner = _followed(close, nodes, previous)
        if winner is not None:
            best, ambiguous, followed = winner, False, True
            best_cost = next(c for s, c in candidates if s == best)
    chosen = _labelled(best)
    after_gap: tuple[int, ...] = ()
    if not ambiguous and -1 in best and len(best) == n_slots:
        # only a chain that reaches the tip: a last point after the gap that is not
        # the tip could as well be the tip with two markers missing (never searched)
        after_gap = best[len(chosen) + 1 :]
    if ambiguous:
        common: list[int] = []
        for k in range(n_slots):
            if k >= len(best) or best[k] < 0:
                break
            if any(k >= len(other) or other[k] != best[k] for other in close):
                break
            common.append(best[k])
        chosen = tuple(common)
    joints = finger.marker_joints
    reason = ""
    if nodes is not None and previous:
        labelled = {k: p for k, p in enumerate(chosen)}
        labelled.update({len(chosen) + 1 + k: p for k, p in enumerate(after_gap)})
        cut = _contradicted_slot(labelled, nodes, previous)
        if cut is not None:  # the labels end before a point where another marker was
            slot, was = cut
            prefix = len(chosen)
            after_gap = after_gap[: slot - prefix - 1] if slot > prefix else ()
            chosen = chosen[:slot]
            reason = f"its {joints[slot]} point lies where its {joints[was]} marker was in the last frame set"
    if len(chosen) < n_slots and not reason:
        if ambiguous:
            reason = f"{len(close)} labellings fit its {n} point(s) about equally well"
        elif -1 in best:
            reason = f"the {joints[len(chosen)]} marker is missing"
        elif len(chosen) == 0:
            reason = "no plausible chain"
        else:
            reason = (
                f"chain broken after {joints[len(chosen) - 1]}: no plausible {joints[len(chosen)]} marker"
            )
    return ChainAssignment(
        finger,
        chosen,
        reason=reason,
        ambiguous=ambiguous,
        cost=best_cost,
        after_gap=after_gap,
        followed=followed,
    )


def _contradicted_slot(
    labelled: Mapping[int, int], nodes: Sequence[Sequence[float]], previous: Mapping[int, Vec3]
) -> tuple[int, int] | None:
    """The first slot whose point lies within :data:`FOLLOW_NEAR` of the markers' spacing
    of where another slot's marker was, and not near its own slot's last position (more
    than :data:`FOLLOW_FAR` away, or never seen); with the other slot. None: no such slot."""
    if len(previous) < 2:
        return None
    last = list(previous.values())
    spacing = min(math.dist(a, b) for a, b in itertools.combinations(last, 2))
    near_mm, far_mm = FOLLOW_NEAR * spacing, FOLLOW_FAR * spacing
    for k in sorted(labelled):
        point = nodes[labelled[k]]
        own = previous.get(k)
        if own is not None and math.dist(point, own) <= far_mm:
            continue
        for j, q in previous.items():
            if j != k and math.dist(point, q) < near_mm:
                return k, j
    return None


def _followed(
    close: list[tuple[int, ...]], nodes: Sequence[Sequence[float]], previous: Mapping[int, Vec3]
) -> tuple[int, ...] | None:
    """The one close hypothesis that keeps every marker near its last position
    (:func:`choose_labelling`), or None."""
    if len(previous) < 2:
        return None
    last = list(previous.values())
    spacing = min(math.dist(a, b) for a, b in itertools.combinations(last, 2))
    near_mm, far_mm = FOLLOW_NEAR * spacing, FOLLOW_FAR * spacing
    near: list[tuple[int, ...]] = []
    for slots in close:
        moved: list[float] = []
        contradicted = False  # a point where another slot's marker was
        for k, p in enumerate(slots):
            if p < 0:
                continue
            for j, q in previous.items():
                d = math.dist(nodes[p], q)
                if j == k:
                    moved.append(d)
                elif d < near_mm:
                    contradicted = True
        if contradicted:
            continue
        if not moved:
            return None  # a hypothesis the last labels say nothing about
        farthest = max(moved)
        if farthest < near_mm:
            near.append(slots)
        elif farthest <= far_mm:
            return None  # neither near nor clearly away: the motion is too fast to follow
    return near[0] if len(near) == 1 else None


def _distances(nodes: list[list[float]]) -> list[list[float]]:
    """The (N, N) distances of N points, each summed as ``np.linalg.norm(..., axis=...)``
    sums (x, then y, then z); the matrix is symmetric with a zero diagonal."""
    n = len(nodes)
    dist = [[0.0] * n for _ in range(n)]
    for i in range(n):
        ax, ay, az = nodes[i]
        row = dist[i]
        for j in range(i + 1, n):
            bx, by, bz = nodes[j]
            x, y, z = ax - bx, ay - by, az - bz
            row[j] = dist[j][i] = math.sqrt(x * x + y * y + z * z)
    return dist


def _labelled(slots: tuple[int, ...]) -> tuple[int, ...]:
    """The hypothesis's slots up to its first gap."""
    out = []
    for p in slots:
        if p < 0:
            break
        out.append(p)
    return tuple(out)


def _hypotheses(
    n: int,
    n_slots: int,
    nodes: list[list[float]],
    dist: list[list[float]],
    *,
    limits: BandLimits,
    cos_max_turn: float,
) -> list[tuple[tuple[int, ...], float, int]]:
    """Every plausible chain prefix that could be the longest: ``(slots, cost, count)``.

    A hypothesis is a tuple over slots of a point index or -1 (a missing marker; one
    per hypothesis), trailing slots cut, with its cost and number of points; the
    search extends it by every unused point within the next slot's band that keeps
    the chain's turn within ``max_turn_deg``, and by a gap. Node ``n`` is the RU centre.
    Hypotheses that cannot reach the most points found so far (each further slot adds
    at most one, and only unused points can) are not extended: the assignment only
    looks at those with the most points, in the order the full search lists them.
    """
    found: list[tuple[tuple[int, ...], float, int]] = []
    most = 0

    def turn_ok(before: int, last: int, j: int) -> bool:
        """Whether the chain ``before -> last -> j`` turns by at most ``max_turn_deg``."""
        a, b, c = nodes[before], nodes[last], nodes[j]
        dot = (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]) + (b[2] - a[2]) * (c[2] - b[2])
        denom = dist[before][last] * dist[last][j]
        return denom > 0.0 and dot / denom >= cos_max_turn

    def extend(  # noqa: PLR0917 (the search's state; positional in its hot recursion)
        slots: tuple[int, ...], cost: float, gap: bool, count: int, last_slot: int, last: int, before: int
    ) -> None:
        """Record hypothesis ``slots`` and extend it; ``last`` is its last point (node),
        in slot ``last_slot``, ``before`` the point before that (node ``n``: the root)."""
        nonlocal most
        found.append((slots, cost, count))
        most = max(most, count)
        s = len(slots)
        if s == n_slots or count + min(n_slots - s, n - count) < most:
            return
        band = limits.get((last_slot, s))
        if band is not None:
            low, high, centre, half_width = band
            row = dist[last]
            for j in range(n):
                if j in slots:
                    continue
                d = row[j]
                if not low <= d <= high:
                    continue
                if count and not turn_ok(before, last, j):
                    continue
                extend((*slots, j), cost + ((d - centre) / half_width) ** 2, gap, count + 1, s, j, last)
        if not gap and s < n_slots - 1:
            extend((*slots, -1), cost, True, count, last_slot, last, before)

    extend((), 0.0, False, 0, -1, n, n)
    return found


__all__ = [
    "AssignmentOptions",
    "BandLimits",
    "ChainAssignment",
    "DistanceBand",
    "DistanceBandModel",
    "assign_finger",
    "assign_finger_with_limits",
    "band_limits",
    "distance_bands",
    "marker_offsets",
]
