"""A set of calibration files: what a session's ``calibration.xml`` names.

A calibration folder such as ``calibration_data/thesis_rig`` holds the files a new
session copies (the thesis copied them by hand): ``hand_dimensions.xml``,
``color_thresholds.xml``, ``p1_stereo.xml``, ``p2_stereo.xml`` and optionally a
``calibration.xml`` naming them (with the merge thresholds).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from handle_app.core.session.calibration_index import (
    FILE_NAME as CALIBRATION_FILE,
)
from handle_app.core.session.calibration_index import (
    CalibrationIndex,
    read_calibration_index,
    write_calibration_index,
)
from handle_app.core.session.color_thresholds import (
    ColorThresholds,
    read_color_thresholds,
    write_color_thresholds,
)
from handle_app.core.session.hand_dimensions import (
    HandDimensions,
    read_hand_dimensions,
    write_hand_dimensions,
)
from handle_app.core.session.stereo import StereoCalibration, read_stereo, write_stereo


@dataclass
class CalibrationSet:
    """Everything calibration.xml names, read and checked.

    Attributes:
        stereo: pair id (1, 2) -> its calibration.
    """

    hand_dimensions: HandDimensions
    color_thresholds: ColorThresholds
    stereo: dict[int, StereoCalibration]
    index: CalibrationIndex = field(default_factory=CalibrationIndex)

    @classmethod
    def load(cls, directory: Path, *, prefix: str = "") -> CalibrationSet:
        """Read the calibration files of ``directory``.

        ``prefix`` is put before file names in error messages (a session's folder
        name, say). Where there is no calibration.xml the contract's file names are
        used.
        """
        directory = Path(directory)
        index_path = directory / CALIBRATION_FILE
        index = (
            read_calibration_index(index_path, prefix + CALIBRATION_FILE)
            if index_path.exists()
            else CalibrationIndex()
        )
        named_by = prefix + CALIBRATION_FILE
        hand = read_hand_dimensions(
            directory / index.hand_dimensions_file,
            prefix + index.hand_dimensions_file,
            named_by=named_by,
        )
        colors = read_color_thresholds(
            directory / index.color_thresholds_file,
            prefix + index.color_thresholds_file,
            named_by=named_by,
        )
        stereo = {
            pair.id: read_stereo(directory / pair.file, prefix + pair.file, named_by=named_by)
            for pair in index.stereo_pairs
        }
        return cls(hand_dimensions=hand, color_thresholds=colors, stereo=stereo, index=index)

    def save(self, directory: Path) -> None:
        """Write every file (atomically each) into ``directory``."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        write_hand_dimensions(directory / self.index.hand_dimensions_file, self.hand_dimensions)
        write_color_thresholds(directory / self.index.color_thresholds_file, self.color_thresholds)
        for pair in self.index.stereo_pairs:
            write_stereo(directory / pair.file, self.stereo[pair.id])
        write_calibration_index(directory / CALIBRATION_FILE, self.index)
