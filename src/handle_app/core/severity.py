"""How much a finding matters: the one scale of a session's check and a calibration's findings."""

from __future__ import annotations

from enum import StrEnum


class Severity(StrEnum):
    """How much a finding matters."""

    WARNING = "warning"  # usable, but the user should know
    ERROR = "error"  # not usable as it is (a calibration that fails its checks is not written)
