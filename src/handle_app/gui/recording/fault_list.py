"""The recorder's camera faults, one row each: camera, time, kind, duration, what to do."""

from __future__ import annotations

from PySide6.QtWidgets import QGroupBox, QHeaderView, QTableWidget, QTableWidgetItem, QVBoxLayout, QWidget

from handle_app.core.capture.faults import CameraFault

HEADERS = ("camera", "at (s)", "fault", "lasted", "what happened")


class FaultList(QGroupBox):
    """Shows a recording's faults as they come (fed from :attr:`RecorderStats.faults`)."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__("Camera faults", parent)
        self.table = QTableWidget(0, len(HEADERS))
        self.table.setHorizontalHeaderLabels(HEADERS)
        self.table.verticalHeader().setVisible(False)
        self.table.setEditTriggers(QTableWidget.EditTrigger.NoEditTriggers)
        self.table.horizontalHeader().setSectionResizeMode(len(HEADERS) - 1, QHeaderView.ResizeMode.Stretch)
        self.table.setWordWrap(True)
        layout = QVBoxLayout(self)
        layout.addWidget(self.table)
        self.faults: tuple[CameraFault, ...] = ()
        self.setTitle("Camera faults: none")

    def show_faults(self, faults: tuple[CameraFault, ...]) -> None:
        """Show ``faults`` (the rows of faults that did not change are left alone)."""
        if faults == self.faults:
            return
        self.table.setRowCount(len(faults))
        for row, fault in enumerate(faults):
            if row < len(self.faults) and self.faults[row] == fault:
                continue
            lasted = "ongoing" if fault.duration is None else f"{fault.duration:.2f} s"
            cells = (f"{fault.camera}", f"{fault.offset:.2f}", fault.kind.value, lasted, fault.message)
            for column, text in enumerate(cells):
                item = QTableWidgetItem(text)
                item.setToolTip(fault.message)
                self.table.setItem(row, column, item)
        self.faults = faults
        ongoing = sum(1 for f in faults if f.ongoing)
        self.setTitle(
            f"Camera faults: {len(faults)}" + (f", {ongoing} ongoing" if ongoing else "")
            if faults
            else "Camera faults: none"
        )
