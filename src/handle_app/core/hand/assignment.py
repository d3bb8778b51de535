"""Assignment of one finger's markers to its joints (thesis 4.3, made robust).

The thesis labels a complete set (four markers of a finger's colour) by a closest-point
rule and an "m1/m2/m3" rule for the last three, and an incomplete set by walking from
the wrist reference point to the next closest marker while its distance is within
5 mm of the bone length. Both fail quietly: the m1/m2/m3 rule mislabels a curled finger
(the tip can be closer to the MCP than the DIP is), a spurious point of the colour is
taken as a joint, and with the joints flexed the marker distances exceed the bone
lengths by more than 5 mm (the markers ride ``joint radius + marker radius`` above the
joint centres on the bisector normal, :mod:`handle_app.core.hand.skeleton`).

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

from dataclasses import dataclass

import numpy as np

from handle_app.core.hand.anatomy import FINGERTIP, Finger
from handle_app.core.hand.limits import THESIS_LIMITS, DofKind, JointLimits, dof
from handle_app.core.session.hand_dimensions import HandDimensions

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
    """

    finger: Finger
    indices: tuple[int, ...]
    reason: str = ""
    ambiguous: bool = False
    cost: float = 0.0

    @property
    def complete(self) -> bool:
        """All four markers (joints and tip) labelled."""
        return len(self.indices) == len(self.finger.marker_joints)

    @property
    def joints(self) -> tuple[str, ...]:
        """Marker names of the labelled prefix (``mcp pip ...``)."""
        return self.finger.marker_joints[: len(self.indices)]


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
        self._last: tuple[tuple[float, ...], dict[tuple[int, int], DistanceBand]] | None = None

    def bands(self, lengths: np.ndarray) -> dict[tuple[int, int], DistanceBand]:
        """The finger's bands for its (4,) bone ``lengths``, mm (see :func:`distance_bands`)."""
        key = tuple(float(v) for v in np.asarray(lengths, dtype=np.float64).reshape(-1))
        if self._last is not None and self._last[0] == key:
            return dict(self._last[1])
        padded = np.array((*key, 0.0))
        l1, l2 = padded[self._first], padded[self._second]
        mx = (l1 + l2 * self._cos_p) + self._marker2_x
        mz = (-l2 * self._sin_p) + self._marker2_z
        d = np.hypot(mx + self._marker1_x, mz - self._marker1_z)
        low = np.minimum.reduceat(d, self._starts) - self.tolerance
        high = np.maximum.reduceat(d, self._starts) + self.tolerance
        out = {
            k: DistanceBand(lo, hi) for k, lo, hi in zip(self._keys, low.tolist(), high.tolist(), strict=True)
        }
        self._last = (key, out)
        return dict(out)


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
    hypothesis with a gap is never labelled beyond the gap, and one that disagrees with
    the best always counts as a close competitor: a marker shifted into the slot of a
    missing one is the typical wrong label, and it fits the bands as well as the truth.

    Args:
        finger: the finger.
        points: (N, 3) mm, reference frame: every reconstructed point of the colour.
        ru_centre: (3,) the RU joint centre (the chain's root).
        bands: :func:`distance_bands`.
        options: the search's thresholds.

    Returns:
        The labelled chain prefix (possibly empty, with the reason).
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    n = len(pts)
    if n == 0:
        return ChainAssignment(finger, (), reason="no marker of its colour was reconstructed")
    if n > options.max_candidates:
        return ChainAssignment(
            finger, (), reason=f"{n} points of its colour (at most {options.max_candidates} are searched)"
        )
    root = np.asarray(ru_centre, dtype=np.float64).reshape(3)
    cos_max_turn = float(np.cos(np.radians(options.max_turn_deg)))
    n_slots = len(finger.marker_joints)
    nodes_array = np.vstack([pts, root[None, :]])  # row n is the RU centre
    # the search visits a few dozen hypotheses of at most nine 3-vectors: plain floats
    # (lists) are several times faster here than numpy calls on 3-vectors
    nodes: list[list[float]] = nodes_array.tolist()
    dist: list[list[float]] = np.linalg.norm(
        nodes_array[:, None, :] - nodes_array[None, :, :], axis=2
    ).tolist()
    # band key -> (low, high, centre, half width)
    limits = {key: (b.low, b.high, b.centre, b.half_width) for key, b in bands.items()}

    def turn_ok(before: int, last: int, j: int) -> bool:
        """Whether the chain ``before -> last -> j`` turns by at most ``max_turn_deg``."""
        a, b, c = nodes[before], nodes[last], nodes[j]
        dot = (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]) + (b[2] - a[2]) * (c[2] - b[2])
        denom = dist[before][last] * dist[last][j]
        return denom > 0.0 and dot / denom >= cos_max_turn

    # a hypothesis: tuple over slots of point index or -1 (missing), trailing slots cut
    found: list[tuple[tuple[int, ...], float]] = []

    def extend(slots: tuple[int, ...], cost: float, gap: bool) -> None:
        found.append((slots, cost))
        s = len(slots)
        if s == n_slots:
            return
        assigned = [(k, p) for k, p in enumerate(slots) if p >= 0]
        last_slot, last = assigned[-1] if assigned else (-1, n)
        band = limits.get((last_slot, s))
        if band is not None:
            low, high, centre, half_width = band
            used = {p for _, p in assigned}
            before = assigned[-2][1] if len(assigned) >= 2 else n
            for j in range(n):
                if j in used:
                    continue
                d = dist[last][j]
                if not low <= d <= high:
                    continue
                if assigned and not turn_ok(before, last, j):
                    continue
                extend((*slots, j), cost + ((d - centre) / half_width) ** 2, gap)
        if not gap and s < n_slots - 1:
            extend((*slots, -1), cost, True)

    extend((), 0.0, False)

    def count(slots: tuple[int, ...]) -> int:
        return sum(1 for p in slots if p >= 0)

    def labelled(slots: tuple[int, ...]) -> tuple[int, ...]:
        out = []
        for p in slots:
            if p < 0:
                break
            out.append(p)
        return tuple(out)

    most = max(count(s) for s, _ in found)
    if most == 0:
        return ChainAssignment(
            finger, (), reason=f"none of its {n} point(s) is at a plausible distance from the wrist joint"
        )
    candidates = sorted(((s, c) for s, c in found if count(s) == most and s[-1] >= 0), key=lambda x: x[1])
    best, best_cost = candidates[0]
    close = [s for s, c in candidates if c - best_cost < options.ambiguity_margin or -1 in s or -1 in best]
    chosen = labelled(best)
    ambiguous = any(s != best for s in close)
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
    if len(chosen) < n_slots:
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
    return ChainAssignment(finger, chosen, reason=reason, ambiguous=ambiguous, cost=best_cost)


__all__ = [
    "AssignmentOptions",
    "ChainAssignment",
    "DistanceBand",
    "DistanceBandModel",
    "assign_finger",
    "distance_bands",
    "marker_offsets",
]
