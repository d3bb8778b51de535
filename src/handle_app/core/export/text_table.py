"""Text cells of numeric tables: six decimals, empty for a missing value, and the
``filled`` side-table of the formats that cannot mark filled values themselves."""

from __future__ import annotations

import functools

import numpy as np


def number_cells(values: np.ndarray) -> list[str]:
    """``f"{v:.6f}"`` of each value of the 1-D ``values``; empty for NaN; no ``-0.000000``.

    The row is formatted by one ``%`` of a template of ``%.6f`` cells (what ``f"{v:.6f}"``
    gives, in one call), then split: a cell holds ``nan`` or ``-0.000000`` only whole, so
    both are replaced in the joined text.
    """
    return number_text(values).split(",") if len(values) else []


def number_text(values: np.ndarray, separator: str = ",") -> str:
    """:func:`number_cells` of the 1-D ``values`` joined by ``separator`` (not a digit,
    ``.``, ``-``, ``n`` or ``a``), made in one go."""
    row = values.tolist()
    text = _row_template(len(row), separator) % tuple(row)
    return text.replace("nan", "").replace("-0.000000", "0.000000")


@functools.lru_cache(maxsize=64)
def _row_template(cells: int, separator: str) -> str:
    return separator.join(["%.6f"] * cells)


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
