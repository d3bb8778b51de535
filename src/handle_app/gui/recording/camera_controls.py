"""The camera control panel: the source's controls as sliders, checkboxes and spin boxes.

Binds to the sources of a :class:`LiveCameras`: it lists ``controls()`` of the
chosen camera and calls ``set_control(name, value)`` on it (or on all three). When
the cameras open, the automatic modes (``*_automatic``, ``auto_*``) are switched
off on every camera, as the measurement needs (thesis 5.2.5).
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QSlider,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from handle_app.core.capture.source import ControlInfo, ControlKind
from handle_app.core.errors import HandleError
from handle_app.gui.live.live_cameras import CAMERAS, LiveCameras
from handle_app.gui.workers import ErrorSink


def is_automatic(control: ControlInfo) -> bool:
    """An automatic mode (gain, exposure, white balance chosen by the camera)."""
    return control.kind in (ControlKind.BOOLEAN, ControlKind.MENU) and (
        control.name.endswith("_automatic") or control.name.startswith("auto_")
    )


class CameraControls(QGroupBox):
    """The controls of one camera, or of all three at once."""

    def __init__(self, cameras: LiveCameras, errors: ErrorSink, parent: QWidget | None = None) -> None:
        super().__init__("Camera controls", parent)
        self.cameras = cameras
        self.errors = errors
        self.target = QComboBox()
        self.target.addItems(["all cameras", *(f"camera {c}" for c in CAMERAS)])
        self.form = QFormLayout()
        self.editors: dict[str, QWidget] = {}
        layout = QVBoxLayout(self)
        row = QHBoxLayout()
        row.addWidget(QLabel("Apply to:"))
        row.addWidget(self.target, 1)
        layout.addLayout(row)
        layout.addLayout(self.form)
        layout.addStretch(1)
        self.target.currentIndexChanged.connect(lambda _i: self.rebuild())
        cameras.opened.connect(self._on_opened)
        cameras.closed.connect(self.rebuild)
        self.rebuild()

    def targets(self) -> list[int]:
        """The cameras a change goes to."""
        index = self.target.currentIndex()
        return list(CAMERAS) if index <= 0 else [CAMERAS[index - 1]]

    def _on_opened(self) -> None:
        for camera, source in self.cameras.sources.items():
            for control in source.controls().values():
                if is_automatic(control) and control.value != 0:
                    self._apply(control.name, 0, cameras=[camera])
        self.rebuild()

    def _apply(self, name: str, value: int, *, cameras: list[int] | None = None) -> None:
        for camera in cameras or self.targets():
            source = self.cameras.sources.get(camera)
            if source is None:
                continue
            try:
                source.set_control(name, int(value))
            except HandleError as error:
                self.errors.report(error, title=f"Camera {camera}: {name}")
                return

    def rebuild(self) -> None:
        """List the controls of the first target camera with their current values."""
        while self.form.rowCount():
            self.form.removeRow(0)
        self.editors.clear()
        source = self.cameras.sources.get(self.targets()[0])
        controls = source.controls() if source is not None else {}
        if not controls:
            self.form.addRow(QLabel("no controls" if source is not None else "cameras off"))
            return
        for control in controls.values():
            editor = self._editor(control)
            if editor is not None:
                self.editors[control.name] = editor
                self.form.addRow(control.label, editor)

    def _editor(self, control: ControlInfo) -> QWidget | None:
        name = control.name
        if control.kind is ControlKind.BOOLEAN:
            box = QCheckBox()
            box.setChecked(bool(control.value))
            box.toggled.connect(lambda checked, n=name: self._apply(n, int(checked)))
            return box
        if control.kind is ControlKind.MENU:
            spin = QSpinBox()
            spin.setRange(control.minimum, control.maximum)
            spin.setValue(control.value)
            spin.valueChanged.connect(lambda v, n=name: self._apply(n, v))
            return spin
        if control.kind is ControlKind.INTEGER:
            slider = QSlider(Qt.Orientation.Horizontal)
            slider.setRange(control.minimum, control.maximum)
            slider.setSingleStep(max(control.step, 1))
            slider.setValue(control.value)
            value = QLabel(str(control.value))
            value.setMinimumWidth(32)
            slider.valueChanged.connect(lambda v, label=value: label.setText(str(v)))
            slider.valueChanged.connect(lambda v, n=name: self._apply(n, v))
            holder = QWidget()
            row = QHBoxLayout(holder)
            row.setContentsMargins(0, 0, 0, 0)
            row.addWidget(slider, 1)
            row.addWidget(value)
            holder.setProperty("slider", slider)
            self._sliders = getattr(self, "_sliders", {})
            self._sliders[name] = slider
            return holder
        return None

    def slider(self, name: str) -> QSlider:
        """The slider of integer control ``name`` (for tests and keyboard users)."""
        return self._sliders[name]
