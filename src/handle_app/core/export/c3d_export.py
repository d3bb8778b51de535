"""C3D through ezc3d: the glove's markers and the joint centres as 3D points.

What a C3D reader finds:

- ``POINT:LABELS`` / ``POINT:DESCRIPTIONS``: :data:`~handle_app.core.export.points.POINT_LABELS`
  (23 markers, then 21 joint centres ``*_JC``) and what each is;
- ``POINT:RATE`` the session's frame rate from its timestamps, ``POINT:UNITS`` ``mm``,
  ``POINT:SCALE`` negative (floating-point data) with the magnitude C3D asks for
  (largest coordinate / 32000); coordinates in the reference camera's frame;
- the header's first frame and ``TRIAL:ACTUAL_START_FIELD`` / ``ACTUAL_END_FIELD``:
  the frame numbers of the first and last sample counted from the recording's first
  frame (1-based);
- residuals: ``-1`` where a point is missing (invalid, as C3D defines it), ``0`` where
  gap filling set it (C3D's mark of an interpolated, not measured point), ``1`` where
  it was reconstructed (the output files carry no residual of their own);
- no analog channels (``ANALOG:USED`` 0).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import ezc3d
import numpy as np

from handle_app import __version__
from handle_app.core.export.points import POINT_DESCRIPTIONS, POINT_LABELS, point_arrays
from handle_app.core.export.results import SessionResults

RESIDUAL_MEASURED = 1.0
RESIDUAL_FILLED = 0.0
RESIDUAL_MISSING = -1.0
C3D_INTEGER_RANGE = 32000.0


def c3d_bytes(results: SessionResults) -> bytes:
    """The C3D file of ``results`` (module doc)."""
    positions, filled = point_arrays(results)  # (n, p, 3), (n, p)
    n, count, _ = positions.shape
    valid = np.isfinite(positions).all(axis=2)
    c3d = ezc3d.c3d()
    point = c3d["parameters"]["POINT"]
    point["RATE"]["value"] = [float(results.rate)]
    point["LABELS"]["value"] = list(POINT_LABELS)
    point["DESCRIPTIONS"]["value"] = list(POINT_DESCRIPTIONS)
    point["UNITS"]["value"] = ["mm"]
    largest = float(np.nanmax(np.abs(positions))) if valid.any() else 1.0
    points = np.zeros((4, count, n))
    points[:3] = np.where(valid[..., None], positions, 0.0).transpose(2, 1, 0)
    points[3] = 1.0
    points[:3, ~valid.T] = np.nan  # ezc3d writes NaN as an invalid point
    residuals = np.where(filled, RESIDUAL_FILLED, RESIDUAL_MEASURED)
    residuals = np.where(valid, residuals, RESIDUAL_MISSING)
    c3d["data"]["points"] = points
    c3d["data"]["meta_points"] = {
        "residuals": residuals.T[None, :, :],
        "camera_masks": np.zeros((7, count, n), dtype=bool),
    }
    first, last = results.first_frame, results.first_frame + n - 1
    c3d.add_parameter("TRIAL", "ACTUAL_START_FIELD", [first & 0xFFFF, first >> 16])
    c3d.add_parameter("TRIAL", "ACTUAL_END_FIELD", [last & 0xFFFF, last >> 16])
    c3d.add_parameter("TRIAL", "CAMERA_RATE", [float(results.rate)])
    c3d.add_parameter("MANUFACTURER", "COMPANY", ["handle-app"])
    c3d.add_parameter("MANUFACTURER", "SOFTWARE", ["handle-app"])
    c3d.add_parameter("MANUFACTURER", "VERSION_LABEL", [__version__])
    c3d.add_parameter("SUBJECTS", "NAMES", [results.session_name or "hand"])
    point["SCALE"]["value"] = [-largest / C3D_INTEGER_RANGE]
    c3d["header"]["points"]["first_frame"] = results.first_frame - 1  # ezc3d counts from 0
    with tempfile.TemporaryDirectory(prefix="handle-c3d-") as folder:
        path = Path(folder) / "export.c3d"
        c3d.write(str(path))
        return path.read_bytes()
