"""CSV for analysis: one row per frame set.

Columns, in this order:

- ``frame``, ``timestamp`` (Unix seconds), ``outcome`` (complete, degraded, failed,
  unprocessed), ``model_complete`` (1/0);
- every joint angle of the 26-DOF model in degrees, named as
  :attr:`handle_app.core.hand.limits.Dof.label` (``wrist.ru.flexion``,
  ``index.mcp.abduction``, ``index.pip.flexion``, ...; flexion positive towards the
  palm), from :func:`handle_app.core.hand.angles.joint_angles`;
- the thumb-tip distance to each fingertip in mm (``thumb.tip-index.tip`` ...), from
  the fingertip centres;
- every joint centre's x, y, z in mm in the reference camera frame
  (``index.pip.x`` ...);
- ``filled``: the joint centres and angles of this row that gap filling set
  (``index.dip index.dip.flexion``), space-separated; empty where none.

A value that was not reconstructed in a frame set is an empty cell. Nothing is
recomputed from images: the export reads the output files the processing wrote.
"""

from __future__ import annotations

import csv
import io

import numpy as np

from handle_app.core.export.results import ANGLE_LABELS, SessionResults
from handle_app.core.export.text_table import number_cells, number_text
from handle_app.core.hand.anatomy import FINGERS
from handle_app.core.session.trajectories import JOINT_KEYS

ANGLE_COLUMNS: tuple[str, ...] = ANGLE_LABELS
DISTANCE_COLUMNS: tuple[str, ...] = tuple(f"thumb.tip-{f.value}.tip" for f in FINGERS[1:])
CENTRE_COLUMNS: tuple[str, ...] = tuple(f"{key}.{axis}" for key in JOINT_KEYS for axis in "xyz")
FILLED_COLUMN = "filled"
HEADER: tuple[str, ...] = (
    "frame",
    "timestamp",
    "outcome",
    "model_complete",
    *ANGLE_COLUMNS,
    *DISTANCE_COLUMNS,
    *CENTRE_COLUMNS,
    FILLED_COLUMN,
)


_QUOTED = frozenset(',"\r\n')
"""What makes the CSV writer quote a cell (its delimiter, quote character, line ends)."""


def fingertip_distances(joints: np.ndarray) -> np.ndarray:
    """(n, 4) mm: thumb tip to the index, middle, ring and little tips; NaN where one is missing.

    ``joints`` is (n, 21, 3) in :data:`JOINT_KEYS` order.
    """
    thumb = joints[:, JOINT_KEYS.index("thumb.tip")]
    tips = np.stack([joints[:, JOINT_KEYS.index(f"{f.value}.tip")] for f in FINGERS[1:]], axis=1)
    return np.linalg.norm(tips - thumb[:, None, :], axis=2)


def csv_bytes(results: SessionResults) -> bytes:
    """The CSV document of ``results`` (module doc), one row per frame set on the grid."""
    if results.angles is None:
        raise ValueError("the CSV export needs the joint angles; load the results with angles=True")
    distances = fingertip_distances(results.joints)
    joints_filled = results.filled_mask("joints", len(JOINT_KEYS))
    angles_filled = results.filled_mask("angles", len(ANGLE_LABELS))
    joints = results.joints.reshape(len(results.joints), -1)
    numbers = np.concatenate([results.angles, distances, joints], axis=1)  # (n, A + D + 3J)
    any_filled = (np.any(joints_filled, axis=1) | np.any(angles_filled, axis=1)).tolist()  # (n,)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(HEADER)
    for sample in np.flatnonzero(results.frame_sets >= 0).tolist():
        outcome = str(results.outcomes[sample])
        processed = outcome != "unprocessed"
        filled = (
            " ".join(
                [JOINT_KEYS[i] for i in np.flatnonzero(joints_filled[sample])]
                + [ANGLE_LABELS[i] for i in np.flatnonzero(angles_filled[sample])]
            )
            if any_filled[sample]
            else ""
        )
        frame = str(int(results.frame_sets[sample]))
        timestamp = f"{results.timestamps[sample]:.6f}"
        complete = ("1" if results.model_complete[sample] else "0") if processed else ""
        if _QUOTED.isdisjoint(
            outcome + filled
        ):  # nothing the CSV writer would quote: the row as it writes it
            buffer.write(
                f"{frame},{timestamp},{outcome},{complete},{number_text(numbers[sample])},{filled}\n"
            )
        else:
            writer.writerow([frame, timestamp, outcome, complete, *number_cells(numbers[sample]), filled])
    return buffer.getvalue().encode("utf-8")
