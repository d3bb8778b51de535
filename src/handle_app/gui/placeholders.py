"""Tabs of phase 2, shown as what they will hold (no functionality is faked)."""

from __future__ import annotations

from enum import StrEnum

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QLabel, QVBoxLayout, QWidget


class TabName(StrEnum):
    """The main window's four modules (thesis figure 5.6), in order."""

    CALIBRATION = "calibration"
    THRESHOLDS = "thresholds"
    RECORDING = "recording"
    VIEWER = "viewer"


PLANNED_TABS: dict[TabName, tuple[str, str]] = {
    TabName.CALIBRATION: (
        "Camera calibration",
        "Record checkerboard views for both stereo pairs (live or synthetic cameras), calibrate each "
        "pair and write p1_stereo.xml and p2_stereo.xml (thesis 5.2.3). Until then: "
        "handle-app calibrate-pair / calibrate-rig.",
    ),
    TabName.THRESHOLDS: (
        "Threshold calibration",
        "Compute initial HSV thresholds from five views of each colour sample plate, then adjust them "
        "against a live, segmented camera feed and write color_thresholds.xml (thesis 5.2.4). Until "
        "then: handle-app calibrate-thresholds.",
    ),
    TabName.RECORDING: (
        "Recording",
        "Record all three cameras into a new session with their live feeds shown, the cameras' V4L2 "
        "settings, frame drops and snapshots (thesis 5.2.5). Until then: handle-app record.",
    ),
}


class PlannedTab(QWidget):
    """A tab that says what it will hold."""

    def __init__(self, name: TabName, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        title, text = PLANNED_TABS[name]
        self.name = name
        heading = QLabel(f"<h2>{title}</h2>")
        body = QLabel(text + "<br><br><i>This module is not in this build yet.</i>")
        body.setWordWrap(True)
        body.setMaximumWidth(640)
        layout = QVBoxLayout(self)
        layout.addStretch(1)
        for label in (heading, body):
            label.setAlignment(Qt.AlignmentFlag.AlignCenter)
            layout.addWidget(label, 0, Qt.AlignmentFlag.AlignHCenter)
        layout.addStretch(2)
