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

from handle_app.core.errors import ProcessingError
from handle_app.core.hand.anatomy import FINGERS, WRIST, WRIST_JOINT
from handle_app.core.hand.angles import fingertip_distances, joint_angles
from handle_app.core.hand.limits import JOINT_DOFS
from handle_app.core.pipeline.runner import outcome_of
from handle_app.core.session import HandConfiguration, Session
from handle_app.core.session.xmlio import write_bytes_atomic

ANGLE_COLUMNS: tuple[str, ...] = tuple(d.label for d in JOINT_DOFS)
DISTANCE_COLUMNS: tuple[str, ...] = tuple(f"thumb.tip-{f.value}.tip" for f in FINGERS[1:])
JOINT_NAMES: tuple[tuple[str, str], ...] = (
    (WRIST, WRIST_JOINT),
    *((f.value, j) for f in FINGERS for j in f.marker_joints),
)
CENTRE_COLUMNS: tuple[str, ...] = tuple(f"{f}.{j}.{axis}" for f, j in JOINT_NAMES for axis in "xyz")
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


def export_row(index: int, timestamp: float | None, config: HandConfiguration | None) -> list[str]:
    """One CSV row for frame set ``index`` (``config`` None: not processed)."""
    if config is None:
        return [str(index), _cell(timestamp), "unprocessed", "", *([""] * (len(HEADER) - 4))]
    angles = joint_angles(config) if config.base_frame is not None else {}
    distances = fingertip_distances(config) if config.base_frame is not None else {}
    centres = {(j.finger, j.name): j.position for j in config.joint_centres}
    row = [
        str(index),
        _cell(config.timestamp if config.timestamp is not None else timestamp),
        outcome_of(config).value,
        "1" if config.model_complete else "0",
    ]
    row += [_cell(angles.get(label)) for label in ANGLE_COLUMNS]
    row += [_cell(distances.get(label)) for label in DISTANCE_COLUMNS]
    for name in JOINT_NAMES:
        position = centres.get(name)
        row += ["", "", ""] if position is None else [_cell(float(v)) for v in position]
    return row


def export_csv(session: Session, path: Path) -> ExportSummary:
    """Write the CSV of ``session``'s processed frame sets to ``path`` (atomically).

    Raises:
        ProcessingError: the session has not been processed (no output files).
    """
    if not session.output_folder.is_dir() or not any(session.output_folder.glob("*.xml")):
        raise ProcessingError(
            f"{session.path.name}: no output/ results to export; run `handle-app process` first"
        )
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(HEADER)
    rows = processed = 0
    for frame_set in session.frame_sets():
        config = session.read_output(frame_set.index)
        processed += config is not None
        writer.writerow(export_row(frame_set.index, frame_set.timestamp, config))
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
