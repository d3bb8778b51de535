"""The thresholds being calibrated: the colours' HSV ranges, the selected colour, its samples.

A ``QObject`` around a :class:`~handle_app.core.session.ColorThresholds`; the core
computes (``calibrate_color_samples``, ``ColorThresholds.overlaps``,
``write_color_thresholds``; ``check_sample``, ``ThresholdHistory`` and ``segment_colors``
of :mod:`~handle_app.core.calibration.threshold_editing`). Every change is undoable
(:meth:`ThresholdModel.undo`, :meth:`~ThresholdModel.redo`, :meth:`~ThresholdModel.revert`
to the saved file). Signals: ``thresholds_changed`` (a range changed, was added or
removed), ``current_changed(str)`` (another colour selected), ``samples_changed`` (a
sample was taken or the samples cleared).
"""

from __future__ import annotations

import copy
import dataclasses
from enum import StrEnum
from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, Signal

from handle_app.core.calibration.threshold_editing import (
    SampleCheck,
    ThresholdHistory,
    all_colors_image,
    check_sample,
    one_color_image,
    swatch_bgr,
)
from handle_app.core.calibration.thresholds import (
    SAMPLES_PER_COLOR,
    ThresholdOptions,
    calibrate_color_samples,
    centre_region,
)
from handle_app.core.errors import CalibrationError
from handle_app.core.session import ColorThresholds, HsvRange, MarkerColor
from handle_app.core.session.color_thresholds import HUE_MAX, SV_MAX, HsvBound, write_color_thresholds


class Channel(StrEnum):
    """An HSV channel."""

    HUE = "hue"
    SATURATION = "saturation"
    VALUE = "value"

    @property
    def maximum(self) -> int:
        """Its bounds' largest value (hue 180, saturation and value 256: upper bounds exclusive)."""
        return int(HUE_MAX) if self is Channel.HUE else int(SV_MAX)


class Side(StrEnum):
    """Lower (inclusive) or upper (exclusive) bound."""

    LOWER = "lower"
    UPPER = "upper"


class ThresholdModel(QObject):
    """Editable colour thresholds (see the module docstring)."""

    thresholds_changed = Signal()
    current_changed = Signal(str)
    samples_changed = Signal()

    def __init__(self, thresholds: ColorThresholds, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.options = ThresholdOptions()
        self._thresholds = copy.deepcopy(thresholds)
        self._current = thresholds.colors[0].name if thresholds.colors else ""
        self._samples: dict[str, list[np.ndarray]] = {}
        self.history = ThresholdHistory(thresholds)

    # state ------------------------------------------------------------------------------
    @property
    def thresholds(self) -> ColorThresholds:
        """The thresholds as edited (do not mutate: use the setters)."""
        return self._thresholds

    def set_thresholds(self, thresholds: ColorThresholds) -> None:
        """Start over from ``thresholds`` (samples are dropped)."""
        self._thresholds = copy.deepcopy(thresholds)
        self.history.reset(thresholds)
        names = [c.name for c in self._thresholds.colors]
        self._samples.clear()
        self.thresholds_changed.emit()
        self.samples_changed.emit()
        if self._current not in names:
            self.select(names[0] if names else "")

    @property
    def current(self) -> str:
        """The selected colour's name."""
        return self._current

    @property
    def color(self) -> MarkerColor:
        """The selected colour."""
        return self._thresholds.by_name(self._current)

    def select(self, name: str) -> None:
        """Select colour ``name``."""
        if name != self._current:
            self._current = name
            self.current_changed.emit(name)
            self.samples_changed.emit()

    # ranges -------------------------------------------------------------------------------
    def bound(self, index: int, side: Side, channel: Channel) -> float:
        """The selected colour's range ``index``: its ``side`` bound of ``channel``."""
        hsv_range = self.color.ranges[index]
        return float(getattr(getattr(hsv_range, side.value), channel.value))

    def set_bound(self, index: int, side: Side, channel: Channel, value: float) -> None:
        """Set one bound of the selected colour's range ``index`` (clamped to the channel)."""
        value = min(max(float(value), 0.0), float(channel.maximum))
        if value == self.bound(index, side, channel):
            return
        self.history.record(self._thresholds, key=(self._current, index, side, channel))
        color = self.color
        old = color.ranges[index]
        bound = dataclasses.replace(getattr(old, side.value), **{channel.value: value})
        color.ranges[index] = dataclasses.replace(old, **{side.value: bound})
        self.thresholds_changed.emit()

    def add_range(self) -> None:
        """Give the selected colour one more range (all of saturation and value, hue 0-10)."""
        self.history.record(self._thresholds)
        self.color.ranges.append(HsvRange(HsvBound(0.0, 0.0, 0.0), HsvBound(10.0, SV_MAX, SV_MAX)))
        self.thresholds_changed.emit()

    def remove_range(self, index: int) -> None:
        """Remove the selected colour's range ``index``."""
        self.history.record(self._thresholds)
        del self.color.ranges[index]
        self.thresholds_changed.emit()

    # undo ---------------------------------------------------------------------------------
    def _restore(self, thresholds: ColorThresholds | None) -> bool:
        if thresholds is None:
            return False
        self._thresholds = thresholds
        self.thresholds_changed.emit()
        return True

    def undo(self) -> bool:
        """Undo the last change (False: nothing to undo)."""
        return self._restore(self.history.undo(self._thresholds))

    def redo(self) -> bool:
        """Redo the last change undone (False: nothing to redo)."""
        return self._restore(self.history.redo(self._thresholds))

    def revert(self) -> None:
        """Back to the thresholds last saved (or loaded); undoable."""
        self.history.record(self._thresholds)
        self._restore(self.history.saved)

    # views --------------------------------------------------------------------------------
    def swatches(self) -> dict[str, tuple[int, int, int]]:
        """Colour name -> its (b, g, r) display swatch (from its ranges)."""
        return {c.name: swatch_bgr(c) for c in self._thresholds.colors}

    def segmented(self, image: np.ndarray) -> np.ndarray:
        """The (H, W, 3) BGR ``image`` with every colour's pixels in its swatch, overlaps white."""
        return all_colors_image(image, self._thresholds)[0]

    def selected_segmented(self, image: np.ndarray) -> np.ndarray:
        """The (H, W, 3) BGR ``image`` where the selected colour's ranges hold it, black elsewhere."""
        return one_color_image(image, self.color)

    def overlaps(self) -> list[tuple[str, str]]:
        """Colour pairs whose ranges overlap."""
        return self._thresholds.overlaps()

    # samples ------------------------------------------------------------------------------
    @property
    def samples(self) -> list[np.ndarray]:
        """The selected colour's samples, (roi, roi, 3) uint8 BGR each."""
        return list(self._samples.get(self._current, []))

    def sample_count(self, name: str) -> int:
        """Samples taken of colour ``name``."""
        return len(self._samples.get(name, []))

    def check_sample(self, image: np.ndarray) -> SampleCheck:
        """Whether the centre region of the (H, W, 3) BGR ``image`` looks like the selected colour
        (against every colour's ranges and the colour's earlier samples).

        Raises:
            CalibrationError: the image is smaller than the region.
        """
        region = centre_region(np.asarray(image), self.options.roi_size)
        return check_sample(region, self._thresholds, self._current, self.samples)

    def add_sample(self, image: np.ndarray) -> int:
        """Take the centre region of the (H, W, 3) BGR ``image`` as a sample of the selected colour.

        When it is the fifth, the colour's ranges are computed from the samples (the
        core's method) and replace the old ones. Returns the samples taken.

        Raises:
            CalibrationError: the image is smaller than the region, or (at the fifth)
                a sample's region is not a plate of one colour (the samples are kept).
        """
        samples = self._samples.setdefault(self._current, [])
        samples.append(centre_region(np.asarray(image), self.options.roi_size).copy())
        self.samples_changed.emit()
        if len(samples) >= SAMPLES_PER_COLOR:
            self.compute_from_samples()
        return len(samples)

    def clear_samples(self) -> None:
        """Forget the selected colour's samples."""
        self._samples.pop(self._current, None)
        self.samples_changed.emit()

    def compute_from_samples(self) -> None:
        """The selected colour's ranges from its samples (core ``calibrate_color_samples``).

        Raises:
            CalibrationError: no samples, or one is not a plate of one colour.
        """
        color = self.color
        if color.finger is None:
            raise CalibrationError(f"colour '{color.name}' has no finger; it cannot be calibrated")
        result = calibrate_color_samples(
            color.name, color.finger, self.samples, wrist=color.wrist, options=self.options
        )
        self.history.record(self._thresholds)
        color.ranges[:] = result.ranges()
        self.thresholds_changed.emit()

    # saving --------------------------------------------------------------------------------
    def save(self, path: Path) -> None:
        """Write ``color_thresholds.xml`` atomically.

        Raises:
            CalibrationError: a colour has no range, or the file could not serve a session.
        """
        for color in self._thresholds.colors:
            if not color.ranges:
                raise CalibrationError(f"colour '{color.name}' has no range; nothing was written")
        problems = self._thresholds.problems_for_session()
        if problems:
            raise CalibrationError(f"{Path(path).name}: {problems[0]}; nothing was written")
        write_color_thresholds(Path(path), self._thresholds)
        self.history.mark_saved(self._thresholds)
