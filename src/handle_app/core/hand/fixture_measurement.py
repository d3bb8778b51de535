"""The wrist fixture's triangle measured from a short static recording.

Each frame set whose three fixture markers were labelled gives the markers in its own
base frame with the origin at the fixture's reference point ``P``
(``../shared/session-format.md``): ``w1 = (0, y1, 0)``, ``w2 = (0, y2, 0)``,
``w3 = (0, 0, z3)`` (by the base frame's construction ``x`` is 0 and ``w3`` lies on
Z exactly). The measurement is the per-coordinate median over the frame sets, and it
is only given when it can be trusted:

- **enough frames**: at least ``min_frames`` labelled frame sets, and at least
  ``min_fraction`` of the frame sets seen (else the recording shows the fixture too
  rarely: markers hidden or merged);
- **rigid**: a frame set whose side lengths differ from the median sides by more than
  ``rigidity_tolerance`` is an outlier; at most ``max_outlier_fraction`` of them (a
  loose fixture, or a marker merged with another in some views);
- **repeatable**: the standard deviation of each coordinate over the other frame sets
  is at most ``max_spread`` mm;
- **a triangle of markers**: every side and the apex height at least one wrist marker
  diameter (the markers' centres cannot be closer).

A failure is a value with the reason and what to do.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from handle_app.core.hand.anatomy import WRIST_MARKERS
from handle_app.core.session.hand_dimensions import MeasuredFixture

Coordinates = tuple[float, float, float]
"""``(y1, y2, z3)``: w1 and w2 on the base frame's Y, w3 on its Z, origin ``P``, mm."""


@dataclass(frozen=True)
class FixtureMeasurementOptions:
    """The checks of a measurement (module doc)."""

    min_frames: int = 10
    min_fraction: float = 0.5
    rigidity_tolerance: float = 1.5
    max_outlier_fraction: float = 0.1
    max_spread: float = 0.75


@dataclass(frozen=True)
class FixtureMeasurement:
    """A measured fixture, or why the recording does not give one.

    Attributes:
        ok: whether every check passed.
        reason: which check failed and what to do (empty when ``ok``).
        fixture: the measured triangle (also given, for the record, where a check
            failed after enough frames; never to be written then).
        frames_seen: frame sets looked at.
        frames_used: frame sets with the three markers labelled, outliers excluded.
        outliers: labelled frame sets whose sides were off the median.
        sides: median ``|w1 w2|, |w2 w3|, |w3 w1|``, mm.
        spread: standard deviation of ``(y1, y2, z3)`` over the frames used, mm.
    """

    ok: bool
    reason: str = ""
    fixture: MeasuredFixture | None = None
    frames_seen: int = 0
    frames_used: int = 0
    outliers: int = 0
    sides: tuple[float, float, float] | None = None
    spread: tuple[float, float, float] | None = None

    def __bool__(self) -> bool:
        return self.ok


def fixture_coordinates(markers: Mapping[str, np.ndarray]) -> Coordinates:
    """The ``(y1, y2, z3)`` of labelled ``w1 w2 w3`` (each (3,), any frame), module doc."""
    w1, w2, w3 = (np.asarray(markers[n], dtype=np.float64) for n in WRIST_MARKERS)
    base = (w1 - w2) / np.linalg.norm(w1 - w2)  # Y: from w2 towards w1
    foot = w2 + base * float(np.dot(w3 - w2, base))
    return (float(np.dot(w1 - foot, base)), float(np.dot(w2 - foot, base)), float(np.linalg.norm(w3 - foot)))


def _sides(c: Coordinates) -> tuple[float, float, float]:
    y1, y2, z3 = c
    return (y1 - y2, math.hypot(y2, z3), math.hypot(y1, z3))


def measure_fixture(
    labelled: Sequence[Mapping[str, np.ndarray] | None],
    *,
    marker_diameter: float,
    options: FixtureMeasurementOptions = FixtureMeasurementOptions(),
) -> FixtureMeasurement:
    """Measure the fixture from each frame set's labelled markers (None: not labelled).

    Args:
        labelled: per frame set, ``w1 w2 w3`` -> (3,) marker centre (mm), or None.
        marker_diameter: the wrist markers' diameter, mm (hand_dimensions.xml).
        options: the checks.
    """
    seen = len(labelled)
    coords = [fixture_coordinates(m) for m in labelled if m is not None]
    again = "record a few seconds with the hand still and all three fixture markers in view of the cameras"
    if len(coords) < options.min_frames or len(coords) < options.min_fraction * seen:
        return FixtureMeasurement(
            False,
            f"the fixture's three markers were identified in {len(coords)} of {seen} frame sets "
            f"(at least {options.min_frames} and {options.min_fraction:.0%} are needed): {again}",
            frames_seen=seen,
            frames_used=len(coords),
        )
    median_sides = tuple(statistics.median(s[k] for s in map(_sides, coords)) for k in range(3))
    inliers = [
        c
        for c in coords
        if max(abs(a - b) for a, b in zip(_sides(c), median_sides, strict=True)) <= options.rigidity_tolerance
    ]
    outliers = len(coords) - len(inliers)
    y1, y2, z3 = (statistics.median(c[k] for c in inliers) for k in range(3)) if inliers else (0.0, 0.0, 0.0)
    spread: tuple[float, float, float] | None = None
    if inliers:
        sy1, sy2, sz3 = (statistics.pstdev(c[k] for c in inliers) for k in range(3))
        spread = (sy1, sy2, sz3)
    fixture = MeasuredFixture(markers={"w1": (0.0, y1, 0.0), "w2": (0.0, y2, 0.0), "w3": (0.0, 0.0, z3)})
    result = FixtureMeasurement(
        True,
        fixture=fixture,
        frames_seen=seen,
        frames_used=len(inliers),
        outliers=outliers,
        sides=_sides((y1, y2, z3)),
        spread=spread,
    )
    shortest = min(*_sides((y1, y2, z3)), z3)
    if shortest < marker_diameter:
        return replace(
            result,
            ok=False,
            reason=f"the measured triangle has a side or height of {shortest:.1f} mm, less than the wrist "
            f"markers' diameter of {marker_diameter:.1f} mm: two markers were taken for one; {again}",
        )
    if outliers > options.max_outlier_fraction * len(coords):
        return replace(
            result,
            ok=False,
            reason=f"the triangle is not rigid over the recording: in {outliers} of {len(coords)} frame "
            f"sets a side differs from the median by more than {options.rigidity_tolerance:.1f} mm (a "
            f"loose fixture, or a marker merged with another or half hidden): fasten the fixture and {again}",
        )
    assert spread is not None
    if max(spread) > options.max_spread:
        return replace(
            result,
            ok=False,
            reason=f"the measurement scatters by up to {max(spread):.2f} mm (at most "
            f"{options.max_spread:.2f} mm): check the calibration (handle-app check) and {again}",
        )
    return result


__all__ = [
    "Coordinates",
    "FixtureMeasurement",
    "FixtureMeasurementOptions",
    "fixture_coordinates",
    "measure_fixture",
]
