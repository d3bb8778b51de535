"""The Session menu's "Export…" dialog: format, file, gap filling and low-pass.

:class:`ExportDialog` asks what :func:`handle_app.core.export.export_session` needs
(:class:`ExportRequest`). Given a ``start`` function (the main window's, which runs the
export in a worker), Export starts it and the dialog stays open with the export's
progress, the time left and Cancel (the core stops before it writes anything: no file,
old or partial, is changed); it closes when the export succeeds, and the main window
shows :func:`report_text` of the core's report: what was written, what is missing.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from PySide6.QtWidgets import (
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QSpinBox,
    QWidget,
)

from handle_app.core.export import ExportFormat, ExportOptions, ExportReport, default_export_path
from handle_app.core.session import Session
from handle_app.gui.work_progress import WorkProgress
from handle_app.gui.workers import Worker

FORMAT_NAMES: dict[ExportFormat, str] = {
    ExportFormat.C3D: "C3D markers and joint centres (Vicon, Visual3D, ezc3d)",
    ExportFormat.TRC: "TRC markers and joint centres (OpenSim, Pose2Sim)",
    ExportFormat.BVH: "BVH skeleton (Blender, MotionBuilder)",
    ExportFormat.SHADOW: "Shadow Dexterous Hand joint trajectory (JSON + CSV, ROS)",
    ExportFormat.CSV: "joint angles and joint centres (CSV)",
}
MAX_FILL_GAP = 1000
MAX_LOWPASS_HZ = 1000.0
CLI_HINTS = {
    "run `handle-app process` first": "process the session first (Session ▸ Process session)",
    "run `handle-app process`": "process the session (Session ▸ Process session)",
}
"""The core's command-line advice, as the GUI says it."""


@dataclass(frozen=True)
class ExportRequest:
    """What the dialog asked for."""

    fmt: ExportFormat
    path: Path
    options: ExportOptions


def gui_wording(text: str) -> str:
    """``text`` of the core with its command-line advice in the GUI's words."""
    for cli, gui in CLI_HINTS.items():
        text = text.replace(cli, gui)
    return text


def report_text(report: ExportReport) -> str:
    """What an export wrote, what it filled, what is missing and what else is worth knowing."""
    lines = ["Written:", *(f"  {path}" for path in report.files)]
    lines.append(
        f"{report.frame_sets} frame sets on {report.samples} samples, {report.processed} processed"
        + (f"; {report.filled} values filled in" if report.filled else "")
    )
    if report.problems:
        lines += ["", "Missing:", *(f"  • {gui_wording(p)}" for p in report.problems)]
    if report.notes:
        lines += ["", "Notes:", *(f"  • {gui_wording(n)}" for n in report.notes)]
    return "\n".join(lines)


StartExport = Callable[[ExportRequest], Worker | None]
"""Runs an export in a worker (None where it cannot start now)."""


class ExportDialog(QDialog):
    """Format, output path (Browse…), fill gaps up to N frames, low-pass Hz; with ``start``,
    the running export's progress and Cancel."""

    def __init__(
        self,
        session: Session,
        parent: QWidget | None = None,
        *,
        fill_gaps: int = 0,
        start: StartExport | None = None,
    ) -> None:
        super().__init__(parent)
        self.session = session
        self._start = start
        self.running: Worker | None = None
        """The export that runs (its progress shows; Cancel stops it)."""
        self._close_when_stopped = False
        self.work_progress = WorkProgress()
        self.status_label = QLabel()
        self.status_label.setWordWrap(True)
        self.setWindowTitle(f"Export {session.description.name}")
        self.format_box = QComboBox()
        for fmt, name in FORMAT_NAMES.items():
            self.format_box.addItem(name, fmt)
        self.path_edit = QLineEdit()
        self.browse_button = QPushButton("Browse…")
        self.fill_gaps_box = QSpinBox()
        self.fill_gaps_box.setRange(0, MAX_FILL_GAP)
        self.fill_gaps_box.setSuffix(" frames")
        self.fill_gaps_box.setSpecialValueText("off")
        self.fill_gaps_box.setValue(fill_gaps)
        self.fill_gaps_box.setToolTip("fill a marker or joint missing for at most this many frames")
        self.lowpass_box = QDoubleSpinBox()
        self.lowpass_box.setRange(0.0, MAX_LOWPASS_HZ)
        self.lowpass_box.setDecimals(1)
        self.lowpass_box.setSuffix(" Hz")
        self.lowpass_box.setSpecialValueText("off")
        self.lowpass_box.setToolTip("zero-phase Butterworth low-pass cut-off (below half the frame rate)")
        path_row = QHBoxLayout()
        path_row.addWidget(self.path_edit, 1)
        path_row.addWidget(self.browse_button)
        self.buttons = QDialogButtonBox(
            QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel
        )
        self.buttons.button(QDialogButtonBox.StandardButton.Ok).setText("Export")
        form = QFormLayout(self)
        form.addRow("Format", self.format_box)
        form.addRow("Save to", path_row)
        form.addRow("Fill gaps up to", self.fill_gaps_box)
        form.addRow("Low-pass", self.lowpass_box)
        form.addRow(self.work_progress)
        form.addRow(self.status_label)
        form.addRow(self.buttons)
        self._default = self._default_path()
        self.path_edit.setText(str(self._default))
        self.format_box.currentIndexChanged.connect(lambda _i: self._on_format())
        self.path_edit.textChanged.connect(lambda _t: self._update_ok())
        self.browse_button.clicked.connect(self.browse)
        self.buttons.accepted.connect(self.export if start is not None else self.accept)
        self.buttons.rejected.connect(self.reject)

    @property
    def fmt(self) -> ExportFormat:
        """The format chosen."""
        return ExportFormat(self.format_box.currentData())

    def _default_path(self) -> Path:
        return default_export_path(self.session, self.fmt)

    def _on_format(self) -> None:
        """A path the user did not change follows the format's default name."""
        if Path(self.path_edit.text()) == self._default:
            self._default = self._default_path()
            self.path_edit.setText(str(self._default))
        else:
            self._default = self._default_path()

    def _update_ok(self) -> None:
        self.buttons.button(QDialogButtonBox.StandardButton.Ok).setEnabled(
            bool(self.path_edit.text().strip())
        )

    def browse(self) -> None:
        """Ask for the output file (the current path as the start)."""
        suffix = Path(self._default).suffix
        path, _ = QFileDialog.getSaveFileName(
            self, "Export to", self.path_edit.text(), f"{self.fmt.value.upper()} (*{suffix})"
        )
        if path:
            self.path_edit.setText(path)

    def request(self) -> ExportRequest:
        """What the dialog's widgets say."""
        lowpass = self.lowpass_box.value()
        return ExportRequest(
            fmt=self.fmt,
            path=Path(self.path_edit.text().strip()),
            options=ExportOptions(
                fill_gaps=self.fill_gaps_box.value(), lowpass_hz=lowpass if lowpass > 0 else None
            ),
        )

    def export(self) -> Worker | None:
        """Start the export the widgets say (with ``start``) and show its progress until it ends."""
        if self._start is None or self.running is not None:
            return None
        worker = self._start(self.request())
        if worker is None:
            return None
        self.running = worker
        self._close_when_stopped = False
        self.status_label.setText("")
        self._set_editable(False)
        self.work_progress.follow(worker)
        worker.signals.cancelled.connect(self._on_cancelled)
        worker.signals.finished.connect(self._on_finished)
        return worker

    def _set_editable(self, editable: bool) -> None:
        for widget in (
            self.format_box,
            self.path_edit,
            self.browse_button,
            self.fill_gaps_box,
            self.lowpass_box,
        ):
            widget.setEnabled(editable)
        self.buttons.button(QDialogButtonBox.StandardButton.Ok).setEnabled(editable)

    def _on_cancelled(self) -> None:
        self.status_label.setText("export cancelled; nothing was written")

    def _on_finished(self) -> None:
        self.running = None
        self._set_editable(True)
        self._update_ok()
        if self._close_when_stopped:
            super().reject()

    def reject(self) -> None:
        """Close; an export that runs is cancelled first (the dialog closes when it stopped)."""
        if self.running is not None:
            self._close_when_stopped = True
            self.work_progress.cancel()
            return
        super().reject()

    def ask(self) -> ExportRequest | None:
        """Show the dialog; the request, or None when cancelled."""
        return self.request() if self.exec() == QDialog.DialogCode.Accepted else None
