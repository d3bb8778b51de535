"""Which calibration a new recording copies: a folder of calibration files, checked complete."""

from __future__ import annotations

from pathlib import Path

from handle_app.core.errors import CaptureError
from handle_app.core.session import CalibrationSet
from handle_app.core.session.calibration_index import FILE_NAME as INDEX_FILE
from handle_app.core.session.calibration_index import CalibrationIndex, read_calibration_index

DEFAULT_CALIBRATION = Path(__file__).resolve().parents[4] / "calibration_data" / "thesis_rig"
"""``calibration_data/thesis_rig`` of the source tree."""


def missing_calibration_files(directory: Path) -> list[str]:
    """The files a complete calibration set needs that ``directory`` lacks."""
    index = CalibrationIndex()
    if (directory / INDEX_FILE).is_file():
        index = read_calibration_index(directory / INDEX_FILE, str(directory / INDEX_FILE))
    needed = [index.hand_dimensions_file, index.color_thresholds_file, *(p.file for p in index.stereo_pairs)]
    return [name for name in needed if not (directory / name).is_file()]


CLI_CHOICE = "pass --calibration DIR"
CLI_CALIBRATION = "handle-app calibrate-rig, calibrate-thresholds"


def load_recording_calibration(
    directory: Path | None = None, *, choose: str = CLI_CHOICE, calibrate: str = CLI_CALIBRATION
) -> CalibrationSet:
    """The calibration set of ``directory`` (default :data:`DEFAULT_CALIBRATION`), read and checked.

    ``choose`` (how to give another folder) and ``calibrate`` (where to calibrate) word the
    errors for the caller: the command line's by default, the application passes its own.

    Raises:
        CaptureError: the folder is missing or lacks files (named).
        SessionFormatError: a file is malformed.
    """
    directory = Path(directory) if directory is not None else DEFAULT_CALIBRATION
    if not directory.is_dir():
        raise CaptureError(f"{directory}: no such calibration folder; {choose}")
    missing = missing_calibration_files(directory)
    if missing:
        raise CaptureError(
            f"{directory}: the calibration is incomplete, {', '.join(missing)} missing; calibrate "
            f"({calibrate}) or {choose} with a complete set"
        )
    return CalibrationSet.load(directory, prefix=f"{directory}/")
