"""The Shadow hand's joint angles as CSV and as a JSON joint trajectory for ROS.

CSV: ``frame, time`` (s from the first sample), one column per driven joint of
:data:`~handle_app.core.export.shadow_hand.SHADOW_JOINTS` in radians (``WRJ2`` ...),
the coupled ``FFJ0`` ... ``LFJ0``, then ``clamped`` and ``filled``: the joints of the
row whose value was clamped into its limits or gap-filled, space-separated. A missing
angle is an empty cell.

JSON (``handle-shadow-trajectory`` version 1), the fields of a
``trajectory_msgs/JointTrajectory``::

    {"format": "handle-shadow-trajectory", "version": 1, "source": "...",
     "joint_names": ["rh_WRJ2", "rh_WRJ1", "rh_FFJ4", ...],
     "points": [{"positions": [...], "time_from_start": {"sec": 0, "nanosec": 0},
                 "frame": 1, "clamped": ["rh_FFJ3"], "filled": []}, ...],
     "coupled": {"rh_FFJ0": ["rh_FFJ1", "rh_FFJ2"], ...},
     "not_driven": {"rh_LFJ5": "...", ...}, "not_in_robot": ["...", ...]}

A sample where any driven joint is missing is left out of ``points`` (the controller
interpolates between the points either side), never padded with a made-up position.
"""

from __future__ import annotations

import csv
import io
import json

import numpy as np

from handle_app.core.export.shadow_hand import (
    COUPLED_FINGERS,
    LACKING_IN_ROBOT,
    ROS_PREFIX,
    SHADOW_JOINTS,
    SOURCE,
    ShadowAngles,
)
from handle_app.core.export.text_table import number_cells

FORMAT_NAME = "handle-shadow-trajectory"
FORMAT_VERSION = 1
NANOSECONDS = 1_000_000_000


def shadow_csv_bytes(angles: ShadowAngles, frames: np.ndarray, times: np.ndarray) -> bytes:
    """The CSV (module doc); ``frames`` (n,) frame numbers, ``times`` (n,) seconds."""
    names = [j.name for j in angles.joints]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["frame", "time", *names, *(f"{f}J0" for f in COUPLED_FINGERS), "clamped", "filled"])
    for k in range(len(frames)):
        writer.writerow(
            [
                str(int(frames[k])),
                f"{times[k]:.6f}",
                *number_cells(angles.positions[k]),
                *number_cells(angles.coupled[k]),
                " ".join(n for n, c in zip(names, angles.clamped[k], strict=True) if c),
                " ".join(n for n, c in zip(names, angles.filled[k], strict=True) if c),
            ]
        )
    return buffer.getvalue().encode("utf-8")


def shadow_trajectory(angles: ShadowAngles, frames: np.ndarray, times: np.ndarray) -> dict[str, object]:
    """The JSON trajectory (module doc) as a dictionary; its points skip incomplete samples."""
    names = [ROS_PREFIX + j.name for j in angles.joints]
    points = []
    complete = np.isfinite(angles.positions).all(axis=1)
    for k in np.flatnonzero(complete).tolist():
        nanoseconds = round(float(times[k] - times[0]) * NANOSECONDS)
        points.append(
            {
                "positions": [round(v, 9) for v in angles.positions[k].tolist()],
                "time_from_start": {"sec": nanoseconds // NANOSECONDS, "nanosec": nanoseconds % NANOSECONDS},
                "frame": int(frames[k]),
                "clamped": [n for n, c in zip(names, angles.clamped[k], strict=True) if c],
                "filled": [n for n, c in zip(names, angles.filled[k], strict=True) if c],
            }
        )
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "source": SOURCE,
        "joint_names": names,
        "points": points,
        "coupled": {
            f"{ROS_PREFIX}{f}J0": [f"{ROS_PREFIX}{f}J1", f"{ROS_PREFIX}{f}J2"] for f in COUPLED_FINGERS
        },
        "not_driven": {ROS_PREFIX + j.name: j.description for j in SHADOW_JOINTS if not j.driven},
        "not_in_robot": list(LACKING_IN_ROBOT),
    }


def shadow_json_bytes(angles: ShadowAngles, frames: np.ndarray, times: np.ndarray) -> bytes:
    """The JSON trajectory document."""
    return (json.dumps(shadow_trajectory(angles, frames, times), indent=1) + "\n").encode("utf-8")
