"""The wrist fixture: which wrist point is ``w1``, ``w2``, ``w3``, and the base frame.

Thesis 4.3 and 4.6.1. The three 15 mm fixture markers form a scalene triangle
(:mod:`handle_app.core.synth.glove`: sides 60, 32.0 and 47.2 mm), so the markers are
told apart by the triangle's side lengths alone: every triple of wrist-kind points and
every labelling of it is compared with the fixture's sides, and the best one within a
tolerance of a few mm wins. Further wrist points (reflections, a marker split in two)
stay unassigned. From the labelled triangle follow the wrist reference point (the foot
of the perpendicular from the apex ``w3`` onto ``w1 w2``), the base frame of thesis
4.6.1 and the RU joint centre (:func:`handle_app.core.synth.glove.base_frame_from_fixture`).

A failure is a value: :class:`WristFixture` with ``ok`` False and a ``reason``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from itertools import combinations, permutations

import numpy as np

from handle_app.core.hand.anatomy import WRIST_MARKERS
from handle_app.core.hand.base_frame import base_frame_from_fixture
from handle_app.core.hand.vec3 import add, dot, scale, sub, unit, vec3
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.synth.glove import FIXTURE_OFFSETS_BASE

MAX_WRIST_CANDIDATES = 8
"""More wrist-kind points than this are not searched (C(8, 3) * 6 = 336 labellings)."""


def fixture_sides(offsets: dict[str, np.ndarray] | None = None) -> dict[tuple[str, str], float]:
    """Side lengths (mm) of the fixture triangle: ``("w1", "w2")`` -> 60.0, ..."""
    offsets = FIXTURE_OFFSETS_BASE if offsets is None else offsets
    return {(a, b): float(np.linalg.norm(offsets[a] - offsets[b])) for a, b in combinations(WRIST_MARKERS, 2)}


@functools.cache
def _glove_sides() -> dict[tuple[str, str], float]:
    """:func:`fixture_sides` of the glove (computed once; read, never changed)."""
    return fixture_sides()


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
        side_error: largest deviation (mm) of a measured side from the fixture's.
        unused: indices of candidate points that are not fixture markers.
    """

    ok: bool
    reason: str = ""
    indices: dict[str, int] = field(default_factory=dict)
    markers: dict[str, np.ndarray] = field(default_factory=dict)
    reference_point: np.ndarray | None = None
    base2ref: np.ndarray | None = None
    side_error: float = float("nan")
    unused: tuple[int, ...] = ()

    def __bool__(self) -> bool:
        return self.ok

    @property
    def ru_centre(self) -> np.ndarray:
        """(3,) the approximated RU (wrist) joint centre: the base frame's origin."""
        if self.base2ref is None:
            raise ValueError(f"no wrist fixture: {self.reason}")
        return self.base2ref[:3, 3].copy()


def identify_wrist_fixture(
    points: np.ndarray,
    dims: HandDimensions,
    *,
    tolerance: float = 4.0,
    sides: dict[tuple[str, str], float] | None = None,
) -> WristFixture:
    """Label the wrist fixture among the (N, 3) wrist-kind ``points`` (mm, reference frame).

    Every triple and labelling is scored by its largest side deviation from ``sides``
    (default: the glove's fixture, :func:`fixture_sides`); the best one is accepted if
    that deviation is at most ``tolerance`` mm and no differently labelled triple is
    also within the tolerance with a score less than 1 mm worse (an ambiguous fixture is
    not labelled: a wrong base frame would corrupt every joint of the frame).
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    n = len(pts)
    if n < 3:
        return WristFixture(False, f"{n} wrist marker(s) reconstructed; the base frame needs all 3")
    if n > MAX_WRIST_CANDIDATES:
        return WristFixture(
            False, f"{n} wrist-sized points reconstructed (at most {MAX_WRIST_CANDIDATES} are searched)"
        )
    expected = _glove_sides() if sides is None else sides
    # (N, N) distances once: up to 336 labellings of three sides each would otherwise
    # cost a norm call per side (plain floats, summed as np.linalg.norm sums)
    rows = pts.tolist()
    dist = [
        [math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2) for b in rows] for a in rows
    ]
    slot = {name: k for k, name in enumerate(WRIST_MARKERS)}
    side_slots = [(slot[a], slot[b], length) for (a, b), length in expected.items()]
    scored: list[tuple[float, tuple[int, int, int]]] = []
    if len(side_slots) == 3:  # the triangle's three sides, written out
        (a1, b1, length1), (a2, b2, length2), (a3, b3, length3) = side_slots
        for triple in combinations(range(n), 3):
            for order in permutations(triple):
                error = max(
                    abs(dist[order[a1]][order[b1]] - length1),
                    abs(dist[order[a2]][order[b2]] - length2),
                    abs(dist[order[a3]][order[b3]] - length3),
                )
                if error <= tolerance:
                    scored.append((error, order))  # type: ignore[arg-type]
    else:
        for triple in combinations(range(n), 3):
            for order in permutations(triple):
                error = max(abs(dist[order[a]][order[b]] - length) for a, b, length in side_slots)
                if error <= tolerance:
                    scored.append((error, order))  # type: ignore[arg-type]
    if not scored:
        return WristFixture(
            False,
            f"no three of the {n} wrist markers match the fixture triangle "
            f"(sides {', '.join(f'{v:.1f}' for v in expected.values())} mm, tolerance {tolerance:.1f} mm)",
        )
    scored.sort(key=lambda item: item[0])
    best_error, best = scored[0]
    for error, order in scored[1:]:
        if error - best_error >= 1.0:
            break
        if order != best:
            return WristFixture(
                False, f"the wrist markers fit the fixture triangle in more than one way ({n} candidates)"
            )
    indices = dict(zip(WRIST_MARKERS, best, strict=True))
    markers = {name: pts[i].copy() for name, i in indices.items()}
    w1, w2, w3 = (vec3(markers[name]) for name in WRIST_MARKERS)
    base = unit(sub(w1, w2))
    foot = np.array(add(w2, scale(base, dot(sub(w3, w2), base))))
    base2ref = base_frame_from_fixture(markers, dims)
    return WristFixture(
        ok=True,
        indices=indices,
        markers=markers,
        reference_point=foot,
        base2ref=base2ref,
        side_error=best_error,
        unused=tuple(i for i in range(n) if i not in best),
    )


__all__ = ["MAX_WRIST_CANDIDATES", "WristFixture", "fixture_sides", "identify_wrist_fixture"]
