"""Export a processed session for analysis: one CSV row per frame set.

Columns, in this order:

- ``frame``, ``timestamp`` (Unix seconds), ``outcome`` (complete, degraded, failed,
  unprocessed), ``model_complete`` (1/0);
- every joint angle of the 26-DOF model in degrees, named as
  :attr:`handle_app.core.hand.limits.Dof.label` (``wrist.ru.flexion``,
  ``index.mcp.abduction``, ``index.pip.flexion``, ...; flexion positive towards the
  palm), from :func:`handle_app.core.hand.angles.joint_angles`;
- the thumb-tip distance to each fingertip in mm (``thumb.tip-index.tip`` ...);
- every joint centre's x, y, z in mm in the reference camera frame
  (``index.pip.x`` ...).

A value that was not reconstructed in a frame set is an empty cell. Nothing is
recomputed from images: the export reads the output files the processing wrote.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from handle_app.core.errors import ProcessingError
from handle_app.core.pipeline.results_index import (
    ANGLE_LABELS,
    DISTANCE_LABELS,
    JOINT_KEYS,
    ResultsIndex,
    refresh_results_index,
)
from handle_app.core.session import Session
from handle_app.core.session.xmlio import write_bytes_atomic

ANGLE_COLUMNS = ANGLE_LABELS
DISTANCE_COLUMNS = DISTANCE_LABELS
CENTRE_COLUMNS: tuple[str, ...] = tuple(f"{key}.{axis}" for key in JOINT_KEYS for axis in "xyz")
HEADER: tuple[str, ...] = (
    "frame",
    "timestamp",
    "outcome",
    "model_complete",
    *ANGLE_COLUMNS,
    *DISTANCE_COLUMNS,
    *CENTRE_COLUMNS,
)


@dataclass(frozen=True)
class ExportSummary:
    """What was exported."""

    path: Path
    rows: int
    processed: int


def _cell(value: float | None) -> str:
    if value is None or not math.isfinite(value):
        return ""
    text = f"{value:.6f}"
    return "0.000000" if text == "-0.000000" else text


_VALUES_FORMAT = ",".join(["%.6f"] * (len(HEADER) - 4))
"""Every value cell of a processed row, formatted in one operation (as :func:`_cell` does)."""


def _values_text(values: list[float]) -> str:
    """The value cells of a row: six decimals, empty where not finite, never ``-0.000000``."""
    text = _VALUES_FORMAT % tuple(values)
    # the cells hold exactly six decimals, so these are whole cells only
    return text.replace("-0.000000", "0.000000").replace("nan", "").replace("-inf", "").replace("inf", "")


def export_row(index: int, timestamp: float | None, results: ResultsIndex, row: int | None) -> str:
    """One CSV line (no line end) for frame set ``index`` from ``results``' ``row`` (None: not
    processed). No cell needs quoting: numbers, and the outcome's word."""
    if row is None:
        return ",".join([str(index), _cell(timestamp), "unprocessed", "", *([""] * (len(HEADER) - 4))])
    outcome = results.outcome(row)
    assert outcome is not None, "unreadable rows are refused before"
    written = float(results.timestamps[row])
    values = np.concatenate((results.angles[row], results.distances[row], results.joint_centres[row].ravel()))
    head = [
        str(index),
        _cell(written if math.isfinite(written) else timestamp),
        outcome.value,
        "1" if results.model_complete[row] else "0",
    ]
    return ",".join(head) + "," + _values_text(values.tolist())


def export_csv(session: Session, path: Path) -> ExportSummary:
    """Write the CSV of ``session``'s processed frame sets to ``path`` (atomically).

    Values come from the session's results index (:mod:`~handle_app.core.pipeline.results_index`),
    brought up to date with the output files first.

    Raises:
        ProcessingError: the session has not been processed (no output files).
        SessionFormatError: an output file cannot be read (it names the file).
    """
    results = refresh_results_index(session)
    if not len(results):
        raise ProcessingError(
            f"{session.path.name}: no output/ results to export; run `handle-app process` first"
        )
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(HEADER)
    rows = processed = 0
    for frame_set in session.frame_sets():
        row = results.row(frame_set.index)
        if row is not None and results.outcome(row) is None:
            session.read_output(frame_set.index)  # raises the reader's error, naming the file
            row = None  # it became readable meanwhile: not in this export
        processed += row is not None
        buffer.write(export_row(frame_set.index, frame_set.timestamp, results, row) + "\n")
        rows += 1
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_bytes_atomic(path, buffer.getvalue().encode("utf-8"))
    return ExportSummary(path=path, rows=rows, processed=processed)


def export_configurations(session: Session, folder: Path) -> int:
    """Copy ``session``'s per-frame-set outputs (``output/NNNNNN.xml``) into ``folder``; how many.

    Each file is written atomically under its own name; nothing in ``folder`` is
    overwritten (the check runs before anything is copied).

    Raises:
        ProcessingError: the session has no output files, ``folder`` already holds a
            file of the same name, or a file cannot be read or written.
    """
    sources = sorted(session.output_folder.glob("*.xml")) if session.output_folder.is_dir() else []
    if not sources:
        raise ProcessingError(
            f"{session.path.name}: no output/ results to export; run `handle-app process` first"
        )
    folder = Path(folder)
    if folder.resolve() == session.output_folder.resolve():
        raise ProcessingError(f"{folder}: is the session's own output folder; choose another folder")
    clashes = [p.name for p in sources if (folder / p.name).exists()]
    if clashes:
        raise ProcessingError(
            f"{folder}: holds {clashes[0]} already ({len(clashes)} of the {len(sources)} files); "
            "choose an empty folder (nothing was copied)"
        )
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for source in sources:
            write_bytes_atomic(folder / source.name, source.read_bytes())
    except OSError as error:
        reason = error.strerror or error
        raise ProcessingError(f"{folder}: cannot export the configurations: {reason}") from error
    return len(sources)
