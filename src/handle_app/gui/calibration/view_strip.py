"""The strip of captured views: a thumbnail per view, which cameras saw the board, its RMS after
calibrating, and Delete / Clear.

Binds to what the calibration tab hands it (core :class:`CapturedView`, :class:`ViewDetection`,
:class:`ViewError`); it computes nothing. ``delete_requested(int)`` and ``clear_requested``
ask the tab to delete (the tab asks the user and calls the core).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from PySide6.QtCore import QSize, Qt, Signal
from PySide6.QtGui import QBrush, QColor, QIcon, QImage, QPixmap
from PySide6.QtWidgets import (
    QHBoxLayout,
    QListView,
    QListWidget,
    QListWidgetItem,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from handle_app.core.calibration.captured_views import CapturedView, ViewDetection, ViewError

THUMB = QSize(128, 96)
GOOD, BAD = QColor(40, 140, 40), QColor(190, 40, 40)


def view_caption(
    view: CapturedView, detection: ViewDetection | None, errors: Mapping[int, ViewError] | None
) -> tuple[str, bool]:
    """The strip's text of a view and whether it is fine (every camera saw the board, none dropped)."""
    lines = [f"view {view.number}"]
    fine = True
    if detection is not None:
        marks = []
        for camera in sorted(view.files):
            found = detection.found.get(camera, False)
            fine = fine and found
            marks.append(f"{camera}{'✓' if found else '✗'}")
        lines.append("board: " + " ".join(marks))
    if errors:
        dropped = [e.dropped for e in errors.values() if e.dropped]
        if dropped:
            fine = False
            lines.append(f"dropped: {dropped[0]}")
        else:
            rms = [f"{errors[c].rms:.2f}" for c in sorted(errors) if errors[c].rms is not None]
            lines.append("RMS " + " / ".join(rms) + " px")
    return "\n".join(lines), fine


class ViewStrip(QWidget):
    """Thumbnails of the captured views with their board and error marks."""

    delete_requested = Signal(int)
    clear_requested = Signal()

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.list = QListWidget()
        self.list.setViewMode(QListView.ViewMode.IconMode)
        self.list.setFlow(QListView.Flow.LeftToRight)
        self.list.setWrapping(False)
        self.list.setIconSize(THUMB)
        self.list.setGridSize(QSize(THUMB.width() + 24, THUMB.height() + 64))
        self.list.setMinimumHeight(THUMB.height() + 84)
        self.list.setMovement(QListView.Movement.Static)
        self.delete_button = QPushButton("Delete view")
        self.clear_button = QPushButton("Clear all views")
        buttons = QVBoxLayout()
        buttons.addWidget(self.delete_button)
        buttons.addWidget(self.clear_button)
        buttons.addStretch(1)
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.list, 1)
        layout.addLayout(buttons)
        self.delete_button.clicked.connect(self._delete)
        self.clear_button.clicked.connect(self.clear_requested)
        self.list.currentRowChanged.connect(lambda _r: self._update_buttons())
        self._numbers: list[int] = []
        self._update_buttons()

    @property
    def numbers(self) -> list[int]:
        """The view numbers shown, in order."""
        return list(self._numbers)

    def show_views(
        self,
        views: Sequence[CapturedView],
        detections: Mapping[int, ViewDetection],
        errors: Mapping[int, Mapping[int, ViewError]],
        thumbnails: Mapping[int, QImage],
    ) -> None:
        """Show ``views`` (number -> detection, errors per camera, thumbnail)."""
        current = self.selected
        self.list.clear()
        self._numbers = []
        for view in views:
            text, fine = view_caption(view, detections.get(view.number), errors.get(view.number))
            item = QListWidgetItem(text)
            thumbnail = thumbnails.get(view.number)
            if thumbnail is not None:
                item.setIcon(QIcon(QPixmap.fromImage(thumbnail)))
            item.setForeground(QBrush(GOOD if fine else BAD))
            item.setTextAlignment(Qt.AlignmentFlag.AlignHCenter)
            item.setToolTip("\n".join(str(p) for p in view.files.values()))
            self.list.addItem(item)
            self._numbers.append(view.number)
        if current in self._numbers:
            self.list.setCurrentRow(self._numbers.index(current))
        self._update_buttons()

    @property
    def selected(self) -> int | None:
        """The selected view's number."""
        row = self.list.currentRow()
        return self._numbers[row] if 0 <= row < len(self._numbers) else None

    def select(self, number: int) -> None:
        """Select view ``number``."""
        if number in self._numbers:
            self.list.setCurrentRow(self._numbers.index(number))

    def _delete(self) -> None:
        if (number := self.selected) is not None:
            self.delete_requested.emit(number)

    def _update_buttons(self) -> None:
        self.delete_button.setEnabled(self.selected is not None)
        self.clear_button.setEnabled(bool(self._numbers))
