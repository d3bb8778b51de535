"""The frame slider: move through a session's frame sets, play at the session's rate.

Binds the model's current frame both ways: moving the slider sets the model's
frame; the model's ``frame_changed`` moves the slider. Keyboard scrubbing lives in
:class:`~handle_app.gui.viewer.viewer_tab.ViewerTab`, which calls :meth:`toggle_play`.
"""

from __future__ import annotations

from PySide6.QtCore import QSignalBlocker, Qt, QTimer
from PySide6.QtWidgets import QHBoxLayout, QLabel, QSlider, QStyle, QToolButton, QWidget

from handle_app.gui.session_model import SessionModel

PAGE_STEP = 10


class FrameSlider(QWidget):
    """Slider, step buttons, play/pause and the frame label."""

    def __init__(self, model: SessionModel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.model = model
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setPageStep(PAGE_STEP)
        self.slider.setFocusPolicy(Qt.FocusPolicy.NoFocus)  # the viewer tab scrubs
        self.label = QLabel()
        self.label.setMinimumWidth(190)
        self.play_button = QToolButton()
        self.play_button.setCheckable(True)
        self.play_button.setToolTip("play at the session's frame rate (space)")
        self.play_button.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        pixmap = QStyle.StandardPixmap
        buttons = [
            (pixmap.SP_MediaSkipBackward, "first frame set (Home)", lambda: self.model.set_position(0)),
            (pixmap.SP_MediaSeekBackward, "previous frame set (←)", lambda: self.model.step(-1)),
            (pixmap.SP_MediaSeekForward, "next frame set (→)", lambda: self.model.step(1)),
            (
                pixmap.SP_MediaSkipForward,
                "last frame set (End)",
                lambda: self.model.set_position(len(self.model.frames) - 1),
            ),
        ]
        layout = QHBoxLayout(self)
        layout.setContentsMargins(4, 2, 4, 2)
        for text, tip, slot in buttons[:2]:
            layout.addWidget(self._button(text, tip, slot))
        layout.addWidget(self.play_button)
        for text, tip, slot in buttons[2:]:
            layout.addWidget(self._button(text, tip, slot))
        layout.addWidget(self.slider, 1)
        layout.addWidget(self.label)
        self.timer = QTimer(self)
        self.timer.timeout.connect(self._advance)
        self.play_button.toggled.connect(self._set_playing)
        self.slider.valueChanged.connect(self.model.set_position)
        self.model.session_changed.connect(self._on_session)
        self.model.frame_changed.connect(self._on_frame)
        self._set_playing(False)
        self._on_session()

    def _button(self, icon: QStyle.StandardPixmap, tip: str, slot: object) -> QToolButton:
        button = QToolButton()
        button.setIcon(self.style().standardIcon(icon))
        button.setToolTip(tip)
        button.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        button.clicked.connect(slot)
        return button

    @property
    def playing(self) -> bool:
        """Playback is running."""
        return self.timer.isActive()

    def toggle_play(self) -> None:
        """Start or stop playback."""
        self.play_button.setChecked(not self.play_button.isChecked())

    def _set_playing(self, playing: bool) -> None:
        self._set_play_icon(playing)
        if playing and len(self.model.frames) > 1:
            if self.model.current_position == len(self.model.frames) - 1:
                self.model.set_position(0)
            self.timer.start(max(1, round(1000.0 / self.model.fps)))
        else:
            self.timer.stop()
            with QSignalBlocker(self.play_button):
                self.play_button.setChecked(False)
            self._set_play_icon(False)

    def _set_play_icon(self, playing: bool) -> None:
        icon = QStyle.StandardPixmap.SP_MediaPause if playing else QStyle.StandardPixmap.SP_MediaPlay
        self.play_button.setIcon(self.style().standardIcon(icon))

    def _advance(self) -> None:
        position = self.model.current_position
        if position is None or position >= len(self.model.frames) - 1:
            self._set_playing(False)
            return
        self.model.step(1)

    def _on_session(self) -> None:
        self._set_playing(False)
        count = len(self.model.frames)
        with QSignalBlocker(self.slider):
            self.slider.setRange(0, max(0, count - 1))
            self.slider.setValue(self.model.current_position or 0)
        self.setEnabled(count > 0)
        self._update_label()

    def _on_frame(self, _frame: int) -> None:
        with QSignalBlocker(self.slider):
            self.slider.setValue(self.model.current_position or 0)
        self._update_label()

    def _update_label(self) -> None:
        frame, position = self.model.current_frame, self.model.current_position
        if frame is None or position is None:
            self.label.setText("no frame sets")
        else:
            self.label.setText(f"frame set {frame}  ({position + 1} of {len(self.model.frames)})")
