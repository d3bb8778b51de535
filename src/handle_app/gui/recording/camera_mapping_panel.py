"""Which physical camera is camera 1, 2 and 3: a row under the live views, with swaps.

Each camera's column (:attr:`CameraMappingPanel.columns`, placed by the tab in the grid
of the live views, under its camera's view) names the device it shows (its
``/dev/v4l/by-path`` name, USB bus and driver); a swap button at a column's right
exchanges the camera with the next one (the tab reopens the cameras in the new order, so the views
show the result at once), USB buses the cameras overload are warned of, and *Save with
the calibration* stores the mapping in the calibration folder
(:func:`~handle_app.core.capture.camera_mapping.save_camera_mapping`), where the CLI
finds it and *Open the cameras of the saved mapping* opens them again.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QGridLayout, QHBoxLayout, QLabel, QPushButton, QWidget

from handle_app.core.capture.camera_mapping import CameraMapping, read_camera_mapping, save_camera_mapping
from handle_app.core.capture.identity import bus_warnings, usb_location
from handle_app.core.capture.source import SourceInfo
from handle_app.core.errors import HandleError
from handle_app.gui.live.live_cameras import CAMERAS, LiveCameras, SourceChoice, SourceKind


class CameraMappingPanel(QWidget):
    """The cameras' identities side by side, a swap between neighbours, and a save.

    The panel itself holds the save and open buttons and the status line; each camera's
    identity and swap button are in :attr:`columns`, which the tab lays out under that
    camera's view (in the same grid column, so they stay aligned however wide the views are).

    Signals:
        swap_requested(object): the :class:`CameraMapping` the user asked for.
    """

    swap_requested = Signal(object)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.mapping: CameraMapping | None = None
        self.labels = {c: QLabel("–") for c in CAMERAS}
        self.swaps = {(a, a + 1): QPushButton(f"⇄ swap {a} and {a + 1}") for a in CAMERAS[:-1]}
        self.save_button = QPushButton("Save camera mapping with the calibration")
        self.open_saved_button = QPushButton("Open the cameras of the saved mapping")
        self.status = QLabel("")
        self.status.setWordWrap(True)
        self.columns: dict[int, QWidget] = {}
        """Camera -> its identity (and the swap with the next camera), to sit under its view."""
        for camera in CAMERAS:
            label = self.labels[camera]
            label.setWordWrap(True)
            column = QWidget()
            row = QHBoxLayout(column)
            row.setContentsMargins(0, 0, 0, 0)
            row.addWidget(label, 1)
            if (camera, camera + 1) in self.swaps:
                row.addWidget(self.swaps[(camera, camera + 1)])
            self.columns[camera] = column
        grid = QGridLayout(self)
        grid.setContentsMargins(0, 0, 0, 0)
        grid.addWidget(self.save_button, 0, 0)
        grid.addWidget(self.open_saved_button, 0, 1)
        grid.addWidget(self.status, 0, 2)
        grid.setColumnStretch(2, 1)
        for (a, b), button in self.swaps.items():
            button.clicked.connect(lambda _checked=False, a=a, b=b: self.swap(a, b))
        self.show_sources(None)

    def show_sources(self, infos: dict[int, SourceInfo] | None, *, swappable: bool = False) -> None:
        """Name each camera's source (None: cameras off); swaps only for real cameras."""
        if infos is None:
            self.mapping = None
            for label in self.labels.values():
                label.setText("–")
        else:
            for camera, info in infos.items():
                identity = info.stable_name or info.device
                extra = ", ".join(x for x in (info.bus, info.driver) if x)
                self.labels[camera].setText(
                    f"<b>camera {camera}</b>: {identity}" + (f" ({extra})" if extra else "")
                )
                self.labels[camera].setToolTip(info.description)
            names = {c: i.stable_name or i.device for c, i in infos.items()}
            self.mapping = CameraMapping(names) if swappable and len(set(names.values())) == 3 else None
            if self.mapping is not None:
                locations = {c: usb_location(i.device) for c, i in infos.items()}
                info = infos[CAMERAS[0]]
                warnings = bus_warnings(locations, width=info.width, height=info.height, fps=info.fps)
                self.status.setText("<br>".join(f"<span style='color:#d33'>{w}</span>" for w in warnings))
        for button in (*self.swaps.values(), self.save_button):
            button.setEnabled(self.mapping is not None)

    def swap(self, a: int, b: int) -> CameraMapping | None:
        """Ask for cameras ``a`` and ``b`` exchanged; the mapping asked for."""
        if self.mapping is None:
            return None
        swapped = self.mapping.swapped(a, b)
        self.swap_requested.emit(swapped)
        return swapped

    def saved_mapping(self, calibration_folder: Path) -> CameraMapping | None:
        """The mapping saved with the calibration in ``calibration_folder``, its cameras plugged in.

        None (and the reason shown) if there is none or a camera is missing.
        """
        try:
            mapping = read_camera_mapping(calibration_folder)
            if mapping is None:
                self.status.setText(f"no camera mapping is saved with {calibration_folder}")
                return None
            mapping.resolved()
        except (HandleError, OSError) as error:
            self.status.setText(f"<span style='color:#d33'>{error}</span>")
            return None
        return mapping

    def save(self, calibration_folder: Path) -> Path | None:
        """Save the current mapping into ``calibration_folder``; the file, None if nothing to save."""
        if self.mapping is None:
            return None
        try:
            path = save_camera_mapping(calibration_folder, self.mapping)
        except (HandleError, OSError) as error:
            self.status.setText(f"<span style='color:#d33'>not saved: {error}</span>")
            return None
        self.status.setText(f"saved in {path}")
        return path


def bind_camera_mapping(
    panel: CameraMappingPanel, cameras: LiveCameras, calibration_folder: Callable[[], Path]
) -> None:
    """Keep ``panel`` showing ``cameras``' sources; a swap reopens the V4L2 cameras in the new order."""

    def opened() -> None:
        choice = cameras.choice
        swappable = choice is not None and choice.kind is SourceKind.V4L2
        panel.show_sources({c: s.info for c, s in cameras.sources.items()}, swappable=swappable)

    def swap(mapping: CameraMapping) -> None:
        devices = tuple(mapping.devices[c] for c in CAMERAS)
        cameras.open(SourceChoice(SourceKind.V4L2, f"V4L2 cameras {', '.join(devices)}", devices=devices))

    def open_saved() -> None:
        mapping = panel.saved_mapping(calibration_folder())
        if mapping is not None:
            swap(mapping)

    cameras.opened.connect(opened)
    cameras.closed.connect(lambda: panel.show_sources(None))
    panel.swap_requested.connect(swap)
    panel.save_button.clicked.connect(lambda: panel.save(calibration_folder()))
    panel.open_saved_button.clicked.connect(open_saved)
