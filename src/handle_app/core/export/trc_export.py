"""TRC, OpenSim's marker file (``OpenSim::TRCFileAdapter``'s layout), tab-separated:

```
PathFileType  4  (X/Y/Z)  NAME.trc
DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame  OrigNumFrames
60.000000  60.000000  600  44  mm  60.000000  1  600
Frame#  Time  wrist_w1      wrist_w2 ...
            X1  Y1  Z1  X2  Y2  Z2 ...
(empty line)
1  0.000000  x  y  z ...
```

The points are those of the C3D export (23 markers, 21 joint centres ``*_JC``), mm in
the reference camera's frame; ``Frame#`` counts from the recording's first frame,
``Time`` in seconds from the first sample. A missing coordinate is an empty cell, as
OpenSim reads it (NaN). TRC has no place to mark filled values: gap filling writes
them to a side table (:func:`~handle_app.core.export.text_table.filled_table_bytes`).
"""

from __future__ import annotations

import numpy as np

from handle_app.core.export.points import POINT_LABELS, point_arrays
from handle_app.core.export.results import SessionResults
from handle_app.core.export.text_table import number_text

TAB = "\t"


def trc_frame_numbers(results: SessionResults) -> np.ndarray:
    """(n,) the TRC's ``Frame#`` column."""
    return results.first_frame + np.arange(results.samples)


def trc_bytes(results: SessionResults, file_name: str) -> bytes:
    """The TRC document of ``results``; ``file_name`` goes into its first line."""
    positions, _filled = point_arrays(results)
    n, count, _ = positions.shape
    rate = f"{results.rate:.6f}"
    lines = [
        TAB.join(("PathFileType", "4", "(X/Y/Z)", file_name)),
        TAB.join(
            (
                "DataRate",
                "CameraRate",
                "NumFrames",
                "NumMarkers",
                "Units",
                "OrigDataRate",
                "OrigDataStartFrame",
                "OrigNumFrames",
            )
        ),
        TAB.join((rate, rate, str(n), str(count), "mm", rate, str(results.first_frame), str(n))),
        TAB.join(("Frame#", "Time", *(f"{label}{TAB}{TAB}" for label in POINT_LABELS))).rstrip(TAB),
        TAB.join(("", "", *(f"{axis}{i}" for i in range(1, count + 1) for axis in "XYZ"))),
        "",
    ]
    frames = trc_frame_numbers(results).tolist()
    times = results.times.tolist()
    flat = positions.reshape(n, count * 3)
    for k in range(n):
        lines.append(TAB.join((str(frames[k]), f"{times[k]:.6f}", number_text(flat[k], TAB))))
    return ("\n".join(lines) + "\n").encode("utf-8")
