"""Export a processed session in one of the formats other tools read.

:func:`export_session` loads the results onto the time grid
(:mod:`handle_app.core.export.results`), fills gaps and low-pass filters if asked
(:mod:`handle_app.core.export.gaps`), writes the format's file(s) through the session's
atomic writer and returns what it wrote, what it filled and what is missing. A partly
processed or unprocessed session is exported as far as it exists; everything missing
is listed in :attr:`ExportReport.problems`.

The options and every file it will write are checked before anything is read, so a
bad target or cut-off fails at once however long the session. It reports
``progress(done, total)`` over the frame sets read and stops where
``stop_requested()`` says so, between chunks of frame sets and before it writes
(:class:`~handle_app.core.errors.CancelledError`); once it writes, it writes every file,
each atomically, so a cancelled export leaves no file, old or partial, changed.
"""

from __future__ import annotations

import math
import numbers
import os
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path

import numpy as np

from handle_app.core.errors import OptionError, OutputTargetError, ProcessingError
from handle_app.core.export.bvh_export import BVH_JOINTS, bvh_export
from handle_app.core.export.c3d_export import c3d_bytes
from handle_app.core.export.csv_export import csv_bytes
from handle_app.core.export.gaps import fill_gaps, lowpass
from handle_app.core.export.points import POINT_LABELS, point_arrays
from handle_app.core.export.results import (
    NO_FRAME_SET,
    UNPROCESSED,
    SessionResults,
    load_results,
    missing_summary,
)
from handle_app.core.export.shadow_export import shadow_csv_bytes, shadow_json_bytes
from handle_app.core.export.shadow_hand import shadow_angles
from handle_app.core.export.text_table import filled_table_bytes
from handle_app.core.export.trc_export import trc_bytes, trc_frame_numbers
from handle_app.core.progress import ProgressCallback, Steps, StopRequested
from handle_app.core.session import Session
from handle_app.core.session.paths import is_inside
from handle_app.core.session.trajectories import session_frame_rate
from handle_app.core.session.xmlio import check_write_target, write_bytes_atomic


class ExportFormat(StrEnum):
    """A file format of :func:`export_session`."""

    C3D = "c3d"
    TRC = "trc"
    BVH = "bvh"
    SHADOW = "shadow"
    CSV = "csv"


DEFAULT_FILE_NAMES: dict[ExportFormat, str] = {
    ExportFormat.C3D: "markers.c3d",
    ExportFormat.TRC: "markers.trc",
    ExportFormat.BVH: "hand.bvh",
    ExportFormat.SHADOW: "shadow_hand.json",
    ExportFormat.CSV: "joint_angles.csv",
}
"""File name in ``SESSION/export/`` when no path is given (Shadow: the CSV beside the JSON)."""

FILLED_TABLE_SUFFIX = ".filled.csv"
COUNTED_FILLS = ("markers", "joints", "angles")
"""The arrays whose filled values :attr:`ExportReport.filled` counts."""


def default_export_path(session: Session, fmt: ExportFormat) -> Path:
    """``SESSION/export/<default name>``."""
    return session.path / "export" / DEFAULT_FILE_NAMES[fmt]


@dataclass(frozen=True)
class ExportOptions:
    """How to export.

    Attributes:
        fill_gaps: fill gaps of at most this many samples (0: fill nothing).
        lowpass_hz: cut-off of the zero-phase Butterworth low-pass, or None.
    """

    fill_gaps: int = 0
    lowpass_hz: float | None = None

    def __post_init__(self) -> None:
        """Refuse options no export can use.

        Raises:
            OptionError: ``fill_gaps`` is not a whole number of 0 or more samples, or
                ``lowpass_hz`` not a positive finite frequency (or None).
        """
        gaps = self.fill_gaps
        if isinstance(gaps, bool) or not isinstance(gaps, numbers.Integral) or gaps < 0:
            raise OptionError(
                f"fill gaps {gaps!r}: give the longest gap to fill as a whole number of samples, "
                "0 (fill nothing) or more"
            )
        cutoff = self.lowpass_hz
        if cutoff is not None and (
            isinstance(cutoff, bool)
            or not isinstance(cutoff, numbers.Real)
            or not math.isfinite(cutoff)
            or not cutoff > 0
        ):
            raise OptionError(
                f"low-pass {cutoff!r}: give the cut-off as a positive frequency in Hz (or no low-pass)"
            )

    def check_rate(self, rate: float) -> None:
        """Refuse a low-pass cut-off a session of ``rate`` frames per second cannot take.

        Raises:
            OptionError: the cut-off is not below half the rate (the Nyquist frequency).
        """
        if self.lowpass_hz is not None and not self.lowpass_hz < rate / 2.0:
            raise OptionError(
                f"low-pass {self.lowpass_hz:g} Hz: the cut-off must lie between 0 and {rate / 2.0:g} Hz "
                f"(half the session's {rate:g} frames per second); give a lower one"
            )


@dataclass
class ExportReport:
    """What an export wrote.

    Attributes:
        files: every file written, the main one first.
        samples: rows of the time grid. frame_sets: frame sets on it. processed: of them with results.
        filled: values (points or angles) gap filling set.
        problems: what is missing or unreadable (the export finished with problems).
        notes: everything else worth knowing (occlusions, clamping, accuracy).
    """

    files: list[Path]
    samples: int
    frame_sets: int
    processed: int
    filled: int = 0
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def finished_with_problems(self) -> bool:
        """Something the session should have held is missing."""
        return bool(self.problems)


def _orthonormal(matrices: np.ndarray) -> np.ndarray:
    """(n, 3, 3) nearest rotations (SVD) of the finite matrices; NaN rows stay NaN."""
    out = matrices.copy()
    finite = np.isfinite(matrices).all(axis=(1, 2))
    if finite.any():
        u, _s, vt = np.linalg.svd(matrices[finite])
        out[finite] = u @ vt
    return out


def prepare(results: SessionResults, options: ExportOptions) -> list[str]:
    """Fill gaps and low-pass ``results`` in place as ``options`` ask; notes on what was done.

    Raises:
        OptionError: the low-pass cut-off is not below half the frame rate.
    """
    options.check_rate(results.rate)
    notes: list[str] = []
    if options.fill_gaps > 0:
        n = options.fill_gaps
        if results.has_markers:
            results.markers, results.filled["markers"] = fill_gaps(results.markers, n)
        results.joints, results.filled["joints"] = fill_gaps(results.joints, n)
        if results.angles is not None:
            results.angles, results.filled["angles"] = fill_gaps(results.angles, n)
        if results.bone_axes is not None:
            axes, results.filled["bone_axes"] = fill_gaps(results.bone_axes, n)
            results.bone_axes = axes / np.linalg.norm(axes, axis=2, keepdims=True)
        if results.root_rotation is not None:
            flat, results.filled["root_rotation"] = fill_gaps(results.root_rotation.reshape(-1, 1, 9), n)
            results.root_rotation = _orthonormal(flat.reshape(-1, 3, 3))
        counts = {name: int(mask.sum()) for name, mask in results.filled.items()}
        notes.append(
            f"gap filling (gaps of up to {n} samples): filled "
            + (f"{counts['markers']} marker and " if "markers" in counts else "")
            + f"{counts['joints']} joint-centre positions"
            + (f", {counts['angles']} angles" if "angles" in counts else "")
        )
    if options.lowpass_hz is not None:
        short = 0
        for name in ("markers", "joints", "angles"):
            values = getattr(results, name)
            if values is not None and (name != "markers" or results.has_markers):
                filtered = lowpass(values, results.rate, options.lowpass_hz)
                setattr(results, name, filtered.values)
                short += filtered.short_stretches
        notes.append(
            f"low-pass: zero-phase Butterworth, order 4, {options.lowpass_hz:g} Hz"
            + (f"; {short} stretches too short to filter were left as they are" if short else "")
        )
    return notes


def export_targets(fmt: ExportFormat, path: Path, options: ExportOptions) -> list[Path]:
    """Every file an export as ``fmt`` to ``path`` writes, the main one first: BVH adds its
    filled table, TRC too where gaps are filled; Shadow writes the JSON and a CSV beside it."""
    if fmt is ExportFormat.SHADOW:
        json_path = path.with_suffix(".json") if path.suffix.lower() == ".csv" else path
        return [json_path, json_path.with_suffix(".csv")]
    if fmt is ExportFormat.BVH or (fmt is ExportFormat.TRC and options.fill_gaps > 0):
        return [path, path.with_name(path.name + FILLED_TABLE_SUFFIX)]
    return [path]


def _bvh_files(
    results: SessionResults, session: Session, targets: list[Path]
) -> tuple[dict[Path, bytes], list[str]]:
    path, table = targets
    bvh = bvh_export(results, session.calibration.hand_dimensions)
    held = int((bvh.marks == -1).any(axis=1).sum())
    notes = []
    if np.isfinite(bvh.max_error_mm):
        notes.append(
            f"BVH rebuilds the joint centres within {bvh.max_error_mm:.3f} mm "
            f"(median {bvh.median_error_mm:.3f} mm) with the session's median bone lengths"
        )
    if held:
        notes.append(
            f"BVH: {held} of {results.samples} samples lack some joint and hold its last rotation "
            f"(marked -1 in {table.name})"
        )
    files = {
        path: bvh.text.encode("utf-8"),
        table: filled_table_bytes(trc_frame_numbers(results), results.times, BVH_JOINTS, bvh.marks),
    }
    return files, notes


def _shadow_files(results: SessionResults, targets: list[Path]) -> tuple[dict[Path, bytes], list[str]]:
    json_path, csv_path = targets
    assert results.angles is not None
    angles = shadow_angles(results.angles, results.filled_mask("angles", results.angles.shape[1]))
    frames, times = trc_frame_numbers(results), results.times
    notes = []
    for j, joint in enumerate(angles.joints):
        count = int(angles.clamped[:, j].sum())
        if count:
            notes.append(f"Shadow hand: {joint.name} clamped into its limits in {count} samples")
    incomplete = int((~np.isfinite(angles.positions).all(axis=1)).sum())
    if incomplete:
        notes.append(
            f"Shadow hand: {incomplete} of {results.samples} samples lack an angle and are left "
            "out of the JSON trajectory"
        )
    files = {
        json_path: shadow_json_bytes(angles, frames, times),
        csv_path: shadow_csv_bytes(angles, frames, times),
    }
    return files, notes


def check_export_target(session: Session, path: Path) -> None:
    """Refuse to export onto one of the session's own files or folders, into the session
    through a link out of it, or where no file can be written.

    Raises:
        OutputTargetError: ``path`` is root.xml, a calibration file, an image, a
            data.xml, in output/ and the like; its folder inside the session is a link
            out of it; a folder, device, FIFO or link is in its place, or a file in its
            folder's; nothing is written.
    """
    if session.is_own_file(path):
        raise OutputTargetError(
            f"{path}: is one of the session's own files or folders; export elsewhere "
            f"(the default is the session's export/ folder; nothing was written)"
        )
    lexically_inside = os.path.abspath(path).startswith(os.path.abspath(session.path) + os.sep)
    if lexically_inside and not is_inside(session.path, path.parent):
        raise OutputTargetError(
            f"{path}: its folder is a link out of the session; name the place outside the session "
            "itself (nothing was written)"
        )
    if path.parent.is_dir():
        check_write_target(path)  # a folder, device, FIFO or link in the file's place
        return
    made = next(p for p in path.parents if p.exists() or p == p.parent)  # the export makes the rest
    if made.exists() and not made.is_dir():
        raise OutputTargetError(
            f"{path}: {made} is a file, not a folder; name a place in a folder (nothing was written)"
        )


def export_session(
    session: Session,
    fmt: ExportFormat,
    path: Path | None = None,
    options: ExportOptions = ExportOptions(),
    *,
    progress: ProgressCallback | None = None,
    stop_requested: StopRequested | None = None,
) -> ExportReport:
    """Export ``session``'s results as ``fmt`` to ``path`` (default :func:`default_export_path`).

    Args:
        progress: called with (done, total) frame sets read.
        stop_requested: polled between chunks of frame sets and before writing.

    Raises:
        OptionError: the low-pass cut-off is not below half the session's frame rate.
        ProcessingError: the session has no timestamps to give a rate, or a file cannot
            be written (no permission, a full disk).
        OutputTargetError: a file would replace one of the session's own, a folder, a
            device, a FIFO or a link, or go through a link out of the session (checked
            before anything is read).
        CancelledError: ``stop_requested()`` said so before anything was written.
    """
    path = Path(path) if path is not None else default_export_path(session, fmt)
    targets = export_targets(fmt, path, options)
    for target in targets:  # before anything is read: a bad target fails at once
        check_export_target(session, target)
    rate = session_frame_rate(session)
    if rate is not None:  # without one, load_results says why
        options.check_rate(rate)
    steps = Steps("the export", stop_requested=stop_requested)

    def read(done: int, total: int) -> None:
        if progress is not None:
            progress(done, total)
        steps.stop_point()

    steps.stop_point()
    results = load_results(
        session,
        angles=fmt in (ExportFormat.CSV, ExportFormat.SHADOW),
        kinematics=fmt is ExportFormat.BVH,
        with_markers=fmt not in (ExportFormat.CSV, ExportFormat.SHADOW),
        progress=read,
    )
    steps.stop_point()
    notes = prepare(results, options)
    files: dict[Path, bytes]
    if fmt is ExportFormat.C3D:
        files = {path: c3d_bytes(results)}
    elif fmt is ExportFormat.TRC:
        files = {path: trc_bytes(results, path.name)}
        for table in targets[1:]:  # gaps filled: which values are filled
            files[table] = filled_table_bytes(
                trc_frame_numbers(results), results.times, POINT_LABELS, point_arrays(results)[1]
            )
    elif fmt is ExportFormat.BVH:
        files, more = _bvh_files(results, session, targets)
        notes += more
    elif fmt is ExportFormat.SHADOW:
        files, more = _shadow_files(results, targets)
        notes += more
    else:
        files = {path: csv_bytes(results)}
    assert list(files) == targets, (list(files), targets)  # what was checked is what is written
    steps.stop_point()  # the last point to stop: from here every file is written
    for target, data in files.items():
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            write_bytes_atomic(target, data)
        except OSError as error:
            reason = error.strerror or error
            raise ProcessingError(
                f"{target}: cannot write the export: {reason}; choose another path"
            ) from error
    processed = sum(o not in (UNPROCESSED, NO_FRAME_SET) for o in results.outcomes)
    problems = list(results.problems)
    if processed == 0:
        problems.insert(0, f"{session.path.name}: no frame set is processed; run `handle-app process` first")
    return ExportReport(
        files=list(files),
        samples=results.samples,
        frame_sets=int((results.frame_sets >= 0).sum()),
        processed=processed,
        filled=sum(int(results.filled[name].sum()) for name in COUNTED_FILLS if name in results.filled),
        problems=problems,
        notes=notes + missing_summary(results),
    )


def export_csv(
    session: Session,
    path: Path,
    options: ExportOptions = ExportOptions(),
    *,
    progress: ProgressCallback | None = None,
    stop_requested: StopRequested | None = None,
) -> ExportReport:
    """The joint-angle CSV of ``session`` (:mod:`handle_app.core.export.csv_export`) at ``path``
    (progress and stop as :func:`export_session`)."""
    return export_session(
        session, ExportFormat.CSV, path, options, progress=progress, stop_requested=stop_requested
    )
