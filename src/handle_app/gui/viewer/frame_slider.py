"""The frame slider: move through a session's frame sets, play them in real time.

Binds the model's current frame both ways: moving the slider sets the model's
frame; the model's ``frame_changed`` moves the slider. Playback follows the
session's timestamps at the chosen speed (0.25x-2x) with
:class:`~handle_app.core.session.playback.PlaybackClock`: when drawing falls behind,
frame sets are skipped, never slowed down; with "loop" it starts again at the end.
Keyboard scrubbing lives in :class:`~handle_app.gui.viewer.viewer_tab.ViewerTab`,
which calls :meth:`toggle_play`.
"""

from __future__ import annotations

import time

from PySide6.QtCore import QSignalBlocker, Qt, QTimer
from PySide6.QtWidgets import QCheckBox, QComboBox, QHBoxLayout, QLabel, QSlider, QStyle, QToolButton, QWidget

from handle_app.core.session.playback import SPEEDS, PlaybackClock
from handle_app.gui.session_model import SessionModel

PAGE_STEP = 10
TICK_MS = 5
"""How often playback asks the clock which frame set is due."""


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
        self.play_button.setToolTip("play in real time at the chosen speed (space)")
        self.play_button.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.speed_box = QComboBox()
        for speed in SPEEDS:
            self.speed_box.addItem(f"{speed:g}x", speed)
        self.speed_box.setCurrentIndex(SPEEDS.index(1.0))
        self.speed_box.setToolTip("playback speed")
        self.speed_box.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.loop_box = QCheckBox("loop")
        self.loop_box.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.skipped = 0
        """Frame sets playback skipped to keep real time (since it started)."""
        self._clock: PlaybackClock | None = None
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
        layout.addWidget(self.speed_box)
        layout.addWidget(self.loop_box)
        layout.addWidget(self.slider, 1)
        layout.addWidget(self.label)
        self.timer = QTimer(self)
        self.timer.setTimerType(Qt.TimerType.PreciseTimer)
        self.timer.timeout.connect(self._advance)
        self.speed_box.currentIndexChanged.connect(self._on_speed)
        self.loop_box.toggled.connect(self._on_loop)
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

    @property
    def speed(self) -> float:
        """The playback speed (session seconds per second)."""
        return float(self.speed_box.currentData())

    def set_speed(self, speed: float) -> None:
        """Choose one of :data:`SPEEDS`."""
        self.speed_box.setCurrentIndex(SPEEDS.index(speed))

    def _on_speed(self, _index: int) -> None:
        if self._clock is not None:
            self._clock.set_speed(self.speed, time.monotonic())

    def _on_loop(self, loop: bool) -> None:
        if self._clock is not None:
            self._clock.loop = loop

    def _set_playing(self, playing: bool) -> None:
        self._set_play_icon(playing)
        if playing and len(self.model.frames) > 1:
            if self.model.current_position == len(self.model.frames) - 1:
                self.model.set_position(0)
            self._clock = PlaybackClock(self.model.times, speed=self.speed, loop=self.loop_box.isChecked())
            self._clock.start(self.model.current_position or 0, time.monotonic())
            self.skipped = 0
            self.timer.start(TICK_MS)
        else:
            self._clock = None
            self.timer.stop()
            with QSignalBlocker(self.play_button):
                self.play_button.setChecked(False)
            self._set_play_icon(False)

    def _set_play_icon(self, playing: bool) -> None:
        icon = QStyle.StandardPixmap.SP_MediaPause if playing else QStyle.StandardPixmap.SP_MediaPlay
        self.play_button.setIcon(self.style().standardIcon(icon))

    def _advance(self) -> None:
        clock, current = self._clock, self.model.current_position
        target = clock.position(time.monotonic()) if clock is not None else None
        if target is None or current is None:
            self.model.set_position(len(self.model.frames) - 1)
            self._set_playing(False)
            return
        if target != current:
            self.skipped += max(0, target - current - 1)
            self.model.set_position(target)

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
