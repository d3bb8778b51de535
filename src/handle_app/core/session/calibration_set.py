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
    def load(
        cls, directory: Path, *, prefix: str = "", index_file: str | None = None, named_by: str | None = None
    ) -> CalibrationSet:
        """Read the calibration files of ``directory``.

        ``prefix`` is put before file names in error messages (a session's folder
        name, say). ``index_file`` is the calibration index to read (a session's
        root.xml names it, ``named_by``); without it, calibration.xml where there is
        one, else the contract's file names.
        """
        directory = Path(directory)
        index_name = index_file or CALIBRATION_FILE
        index_path = directory / index_name
        index = (
            read_calibration_index(index_path, prefix + index_name, named_by=named_by)
            if index_file is not None or index_path.exists()
            else CalibrationIndex()
        )
        named_by = prefix + index_name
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

    def save(self, directory: Path, *, index_file: str = CALIBRATION_FILE) -> None:
        """Write every file (atomically each) into ``directory``; the index as ``index_file``."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        write_hand_dimensions(directory / self.index.hand_dimensions_file, self.hand_dimensions)
        write_color_thresholds(directory / self.index.color_thresholds_file, self.color_thresholds)
        for pair in self.index.stereo_pairs:
            write_stereo(directory / pair.file, self.stereo[pair.id])
        write_calibration_index(directory / index_file, self.index)

    def files(self, *, index_file: str = CALIBRATION_FILE) -> list[str]:
        """The index file and every file it names (relative to the folder)."""
        return [index_file, *self.index.files()]
