"""Sliders for the selected colour's HSV ranges: lower/upper hue, saturation, value per range.

Binds to a :class:`ThresholdModel` both ways: a slider sets the model's bound; a
model change rebuilds (ranges added or removed) or re-reads the sliders.
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QGridLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSlider,
    QVBoxLayout,
    QWidget,
)

from handle_app.gui.thresholds.threshold_model import Channel, Side, ThresholdModel


class RangeEditor(QWidget):
    """One group of six sliders per range of the selected colour, and add/remove buttons."""

    def __init__(self, model: ThresholdModel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.model = model
        self.sliders: list[dict[tuple[Side, Channel], QSlider]] = []
        self._layout = QVBoxLayout(self)
        self._layout.setContentsMargins(0, 0, 0, 0)
        self._groups = QVBoxLayout()
        self._layout.addLayout(self._groups)
        self.add_button = QPushButton("Add range")
        self._layout.addWidget(self.add_button)
        self._layout.addStretch(1)
        self.add_button.clicked.connect(model.add_range)
        model.thresholds_changed.connect(self.sync)
        model.current_changed.connect(lambda _n: self.rebuild())
        self._updating = False
        self.rebuild()

    def rebuild(self) -> None:
        """One slider group per range of the selected colour."""
        while self._groups.count():
            item = self._groups.takeAt(0)
            if item is not None and item.widget() is not None:
                item.widget().deleteLater()  # type: ignore[union-attr]
        self.sliders = []
        if not self.model.current:
            return
        for index in range(len(self.model.color.ranges)):
            self._groups.addWidget(self._group(index))
        self.sync()

    def _group(self, index: int) -> QGroupBox:
        box = QGroupBox(f"{self.model.current}: range {index + 1}")
        grid = QGridLayout(box)
        sliders: dict[tuple[Side, Channel], QSlider] = {}
        for row, channel in enumerate(Channel):
            for column, side in enumerate(Side):
                slider = QSlider(Qt.Orientation.Horizontal)
                slider.setRange(0, channel.maximum)
                value = QLabel()
                value.setMinimumWidth(28)
                slider.valueChanged.connect(lambda v, label=value: label.setText(str(v)))
                slider.valueChanged.connect(lambda v, i=index, s=side, c=channel: self._moved(i, s, c, v))
                sliders[(side, channel)] = slider
                grid.addWidget(QLabel(f"{channel.value[0].upper()} {side.value}"), row, 3 * column)
                grid.addWidget(slider, row, 3 * column + 1)
                grid.addWidget(value, row, 3 * column + 2)
        remove = QPushButton("Remove range")
        remove.clicked.connect(lambda _c=False, i=index: self.model.remove_range(i))
        row_layout = QHBoxLayout()
        row_layout.addStretch(1)
        row_layout.addWidget(remove)
        grid.addLayout(row_layout, len(Channel), 0, 1, 6)
        self.sliders.append(sliders)
        return box

    def _moved(self, index: int, side: Side, channel: Channel, value: int) -> None:
        if (
            not self._updating
            and index < len(self.model.color.ranges)
            and self.model.bound(index, side, channel) != value
        ):
            self.model.set_bound(index, side, channel, value)

    def sync(self) -> None:
        """Sliders follow the model (rebuilt where the number of ranges changed)."""
        if not self.model.current:
            return
        if len(self.sliders) != len(self.model.color.ranges):
            self.rebuild()
            return
        self._updating = True
        try:
            for index, sliders in enumerate(self.sliders):
                for (side, channel), slider in sliders.items():
                    slider.setValue(round(self.model.bound(index, side, channel)))
        finally:
            self._updating = False
