"""Rig evaluation with the 100 mm test object (thesis 6.2.2, tables 6.9-6.11, figure 6.4).

Input (:class:`RodFrame`): per frame set, the two sphere centres as each stereo pair
reconstructed them and, where known, after merging; mm in the reference frame. The
spheres are named by their position: sphere ``a`` is the one with the smaller X
(left as the cameras see it), ``b`` the other; pair 2's spheres are matched to
pair 1's by proximity.

Output (:class:`RodEvaluation`):

- the object length per source (pair 1, pair 2, both pairs merged): mean deviation
  from the nominal length and its standard deviation (table 6.9), and the largest;
- per sphere and axis the coordinate difference between the pairs (pair 1 minus
  pair 2): mean, standard deviation, mean and largest absolute value (tables 6.10,
  6.11);
- merge thresholds suggested from them: per axis ``MERGE_MARGIN`` times the largest
  absolute difference of either sphere, rounded up to 0.5 mm and at least 1 mm (the thesis chose its
  6 / 3 / 7 mm "higher than the maximum values", 6.2.2);
- the lengths against depth (Z of the rod's midpoint) for figure 6.4 (:mod:`.rod_plot`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from handle_app.core.errors import CalibrationError

NOMINAL_LENGTH = 100.0
"""mm between the sphere centres of the thesis's test object."""
MERGE_MARGIN = 1.25
MERGE_ROUNDING = 0.5
MERGE_FLOOR = 1.0
"""mm: no suggested merge threshold is below this (image noise of real recordings)."""
AXES = ("x", "y", "z")


class LengthSource(StrEnum):
    """Whose points a length was measured from."""

    PAIR_1 = "first pair"
    PAIR_2 = "second pair"
    MERGED = "both pairs"


@dataclass(frozen=True, eq=False)
class RodFrame:
    """One frame set's sphere centres.

    Attributes:
        index: frame index.
        pairs: pair id (1, 2) -> (2, 3) the two sphere centres that pair found, mm;
            a pair that did not find both spheres is left out.
        merged: (2, 3) the centres after merging, or None to average the pairs'
            (or take the one pair's).
    """

    index: int
    pairs: dict[int, np.ndarray] = field(default_factory=dict)
    merged: np.ndarray | None = None


@dataclass(frozen=True)
class LengthStats:
    """Table 6.9's row for one source: deviations from the nominal length, mm."""

    source: LengthSource
    frames: int
    mean_deviation: float
    std_deviation: float
    max_abs_deviation: float


@dataclass(frozen=True)
class AxisDifference:
    """Tables 6.10/6.11: one sphere's coordinate difference between the pairs on one axis, mm."""

    sphere: str
    axis: str
    mean: float
    std: float
    mean_abs: float
    max_abs: float


@dataclass(eq=False)
class RodEvaluation:
    """The evaluation of a rod recording (module docstring).

    Attributes:
        nominal_length: mm.
        depth: source -> (F,) depth (Z of the midpoint) of each frame it measured, mm.
        length: source -> (F,) the measured lengths, mm (same frames as ``depth``).
        lengths: table 6.9, one row per source that measured any frame.
        differences: tables 6.10/6.11, per sphere and axis (frames both pairs measured).
        suggested_merge_thresholds: (x, y, z) mm, None without frames of both pairs.
        frames: frame sets given; frames_used: those with at least one measurement.
    """

    nominal_length: float
    depth: dict[LengthSource, np.ndarray]
    length: dict[LengthSource, np.ndarray]
    lengths: list[LengthStats]
    differences: list[AxisDifference]
    suggested_merge_thresholds: tuple[float, float, float] | None
    frames: int
    frames_used: int


def _ordered(spheres: np.ndarray) -> np.ndarray:
    """(2, 3) with sphere a (the smaller X) first."""
    return spheres if spheres[0, 0] <= spheres[1, 0] else spheres[::-1]


def _matched(reference: np.ndarray, other: np.ndarray) -> np.ndarray:
    """``other`` (2, 3) ordered to match ``reference`` (2, 3) by proximity."""
    straight = np.linalg.norm(reference - other, axis=1).sum()
    crossed = np.linalg.norm(reference - other[::-1], axis=1).sum()
    return other if straight <= crossed else other[::-1]


def _check(frame: RodFrame) -> None:
    for pair, spheres in frame.pairs.items():
        if pair not in (1, 2):
            raise CalibrationError(f"frame {frame.index}: there is no stereo pair {pair}")
        array = np.asarray(spheres, dtype=np.float64)
        if array.shape != (2, 3) or not np.all(np.isfinite(array)):
            raise CalibrationError(
                f"frame {frame.index}, pair {pair}: expected the two sphere centres as finite (2, 3) mm"
            )
    if frame.merged is not None:
        merged = np.asarray(frame.merged, dtype=np.float64)
        if merged.shape != (2, 3) or not np.all(np.isfinite(merged)):
            raise CalibrationError(f"frame {frame.index}: merged centres must be finite (2, 3) mm")


def _round_up(value: float, step: float) -> float:
    return math.ceil(value / step - 1e-9) * step


def evaluate_rod(frames: list[RodFrame], *, nominal_length: float = NOMINAL_LENGTH) -> RodEvaluation:
    """Evaluate the rod recording (module docstring).

    Raises:
        CalibrationError: malformed input, or no frame in which any pair measured
            both spheres.
    """
    if not nominal_length > 0.0:
        raise CalibrationError(f"the nominal rod length must be positive, is {nominal_length}")
    series: dict[LengthSource, tuple[list[float], list[float]]] = {s: ([], []) for s in LengthSource}
    differences: dict[str, list[np.ndarray]] = {"a": [], "b": []}
    used = 0
    for frame in frames:
        _check(frame)
        pairs = {p: np.asarray(s, dtype=np.float64) for p, s in frame.pairs.items()}
        if 1 in pairs:
            pairs[1] = _ordered(pairs[1])
            if 2 in pairs:
                pairs[2] = _matched(pairs[1], pairs[2])
        elif 2 in pairs:
            pairs[2] = _ordered(pairs[2])
        merged = None
        if frame.merged is not None:
            merged = np.asarray(frame.merged, dtype=np.float64)
            merged = _matched(pairs[1], merged) if 1 in pairs else _ordered(merged)
        elif pairs:
            merged = np.mean(list(pairs.values()), axis=0)
        if merged is None:
            continue
        used += 1
        for source, spheres in (
            (LengthSource.PAIR_1, pairs.get(1)),
            (LengthSource.PAIR_2, pairs.get(2)),
            (LengthSource.MERGED, merged),
        ):
            if spheres is not None:
                series[source][0].append(float(spheres.mean(axis=0)[2]))
                series[source][1].append(float(np.linalg.norm(spheres[1] - spheres[0])))
        if 1 in pairs and 2 in pairs:
            differences["a"].append(pairs[1][0] - pairs[2][0])
            differences["b"].append(pairs[1][1] - pairs[2][1])
    if used == 0:
        raise CalibrationError(
            f"none of the {len(frames)} frame sets shows both rod spheres in a stereo pair; "
            "nothing to evaluate (is this a recording of the test object?)"
        )
    depth = {s: np.asarray(d) for s, (d, _) in series.items() if d}
    length = {s: np.asarray(v) for s, (_, v) in series.items() if v}
    stats = []
    for source, values in length.items():
        deviation = values - nominal_length
        stats.append(
            LengthStats(
                source=source,
                frames=len(values),
                mean_deviation=float(deviation.mean()),
                std_deviation=float(deviation.std(ddof=1)) if len(values) > 1 else 0.0,
                max_abs_deviation=float(np.abs(deviation).max()),
            )
        )
    axis_rows = []
    suggestion = None
    if differences["a"]:
        largest = np.zeros(3)
        for sphere, rows in differences.items():
            d = np.asarray(rows)  # (F, 3)
            largest = np.maximum(largest, np.abs(d).max(axis=0))
            for k, axis in enumerate(AXES):
                axis_rows.append(
                    AxisDifference(
                        sphere=sphere,
                        axis=axis,
                        mean=float(d[:, k].mean()),
                        std=float(d[:, k].std(ddof=1)) if len(d) > 1 else 0.0,
                        mean_abs=float(np.abs(d[:, k]).mean()),
                        max_abs=float(np.abs(d[:, k]).max()),
                    )
                )
        rounded = [max(MERGE_FLOOR, _round_up(MERGE_MARGIN * v, MERGE_ROUNDING)) for v in largest]
        suggestion = (rounded[0], rounded[1], rounded[2])
    return RodEvaluation(
        nominal_length=nominal_length,
        depth=depth,
        length=length,
        lengths=stats,
        differences=axis_rows,
        suggested_merge_thresholds=suggestion,
        frames=len(frames),
        frames_used=used,
    )


def rod_report(evaluation: RodEvaluation) -> str:
    """Tables 6.9-6.11 and the suggested merge thresholds as text."""
    lines = [
        f"rod evaluation: {evaluation.frames_used} of {evaluation.frames} frame sets measured, "
        f"nominal length {evaluation.nominal_length:g} mm",
        "",
        "length deviation (table 6.9)       frames   mean (mm)   std (mm)   max |dev| (mm)",
    ]
    for row in evaluation.lengths:
        lines.append(
            f"  {row.source.value:<32} {row.frames:6d}   {row.mean_deviation:+9.4f}   "
            f"{row.std_deviation:8.4f}"
            f"   {row.max_abs_deviation:9.4f}"
        )
    if evaluation.differences:
        for sphere in ("a", "b"):
            lines += [
                "",
                f"sphere {sphere}: coordinate difference pair 1 - pair 2 (tables 6.10/6.11)",
                "  axis   mean (mm)   std (mm)   mean |d| (mm)   max |d| (mm)",
            ]
            for diff in evaluation.differences:
                if diff.sphere == sphere:
                    lines.append(
                        f"  {diff.axis.upper():>4}   {diff.mean:+9.4f}   {diff.std:8.4f}   "
                        f"{diff.mean_abs:11.4f}   {diff.max_abs:10.4f}"
                    )
    if evaluation.suggested_merge_thresholds is not None:
        x, y, z = evaluation.suggested_merge_thresholds
        lines += [
            "",
            f"suggested merge thresholds: x {x:g} mm, y {y:g} mm, z {z:g} mm "
            f"({MERGE_MARGIN:g} x the largest difference, rounded up to {MERGE_ROUNDING:g} mm, "
            f"at least {MERGE_FLOOR:g} mm)",
        ]
    else:
        lines += ["", "no frame set was measured by both pairs: no merge thresholds can be suggested"]
    return "\n".join(lines)
