"""Text cells of numeric tables: six decimals, empty for a missing value, and the
``filled`` side-table of the formats that cannot mark filled values themselves."""

from __future__ import annotations

import math

import numpy as np


def number_cells(values: np.ndarray) -> list[str]:
    """``f"{v:.6f}"`` of each value of the 1-D ``values``; empty for NaN; no ``-0.000000``."""
    out = []
    for value in values.tolist():
        if math.isnan(value):
            out.append("")
        else:
            text = f"{value:.6f}"
            out.append("0.000000" if text == "-0.000000" else text)
    return out


def filled_table_bytes(
    frames: np.ndarray, times: np.ndarray, labels: tuple[str, ...], filled: np.ndarray
) -> bytes:
    """CSV: ``frame,time,<label>...`` with 1 where gap filling set the value, 0 where not,
    -1 where the format had to hold a value that does not exist (BVH).

    Args:
        frames: (n,) frame numbers. times: (n,) seconds. filled: (n, len(labels)) bool or
            those integer marks.
    """
    lines = [",".join(("frame", "time", *labels))]
    marks = np.asarray(filled).astype(np.int64).astype(str)
    for frame, time, row in zip(frames.tolist(), times.tolist(), marks.tolist(), strict=True):
        lines.append(",".join((str(frame), f"{time:.6f}", *row)))
    return ("\n".join(lines) + "\n").encode("utf-8")
