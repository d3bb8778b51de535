"""Argument types that refuse what no run could use (argparse then exits with 2 and says why)."""

from __future__ import annotations

import argparse
import math


def jpeg_quality(text: str) -> int:
    """A JPEG quality, 1 to 100."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number from 1 to 100") from None
    if not 1 <= value <= 100:
        raise argparse.ArgumentTypeError(f"{value} is not from 1 to 100 (JPEG quality)")
    return value


def positive_seconds(text: str) -> float:
    """A finite, positive number of seconds (``inf`` would record until the disk is full)."""
    return _finite(text, "seconds", minimum_exclusive=0.0)


def positive_number(text: str) -> float:
    """A finite, positive number (a frame rate, say)."""
    return _finite(text, "number", minimum_exclusive=0.0)


def non_negative_number(text: str) -> float:
    """A finite number >= 0 (a noise sigma, say)."""
    value = _finite(text, "number", minimum_exclusive=None)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value:g} is negative")
    return value


def positive_int(text: str) -> int:
    """A whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be positive, is {value}")
    return value


def _finite(text: str, what: str, *, minimum_exclusive: float | None) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number of {what}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"'{text}' is not a finite number of {what}")
    if minimum_exclusive is not None and not value > minimum_exclusive:
        raise argparse.ArgumentTypeError(f"must be positive, is {value:g}")
    return value
