"""Per-camera counters of the recorder (fps, frames, drops, discards) and the session's progress."""

from __future__ import annotations

from PySide6.QtWidgets import QGridLayout, QGroupBox, QLabel, QWidget

from handle_app.core.capture.stats import RecorderStats
from handle_app.gui.live.live_cameras import CAMERAS

COLUMNS = ("fps", "frames", "written", "dropped", "discarded")


class RecordingStats(QGroupBox):
    """Shows a :class:`RecorderStats` snapshot (polled by the tab's timer)."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__("Cameras", parent)
        grid = QGridLayout(self)
        self.cells: dict[tuple[int, str], QLabel] = {}
        for column, name in enumerate(COLUMNS, start=1):
            grid.addWidget(QLabel(f"<b>{name}</b>"), 0, column)
        for row, camera in enumerate(CAMERAS, start=1):
            grid.addWidget(QLabel(f"camera {camera}"), row, 0)
            for column, name in enumerate(COLUMNS, start=1):
                cell = QLabel("–")
                self.cells[(camera, name)] = cell
                grid.addWidget(cell, row, column)
        self.summary = QLabel("not recording")
        self.summary.setWordWrap(True)
        grid.addWidget(self.summary, len(CAMERAS) + 1, 0, 1, len(COLUMNS) + 1)

    def show_stats(self, stats: RecorderStats | None) -> None:
        """Fill the cells from ``stats`` (None: cameras off)."""
        for camera in CAMERAS:
            cam = stats.cameras.get(camera) if stats is not None else None
            values = (
                ("–",) * len(COLUMNS)
                if cam is None
                else (
                    f"{cam.measured_fps:.1f}",
                    str(cam.frames),
                    str(cam.written),
                    str(cam.dropped),
                    str(cam.discarded),
                )
            )
            for name, value in zip(COLUMNS, values, strict=True):
                self.cells[(camera, name)].setText(value)
        if stats is None:
            self.summary.setText("cameras off")
        elif stats.fault:
            self.summary.setText(f"<span style='color:#d33'>{stats.fault}</span>")
        elif stats.recording:
            behind = " — falling behind, frames discarded" if stats.falling_behind else ""
            self.summary.setText(f"recording {stats.seconds:.1f} s, {stats.frame_sets} frame sets{behind}")
        else:
            self.summary.setText("not recording")
