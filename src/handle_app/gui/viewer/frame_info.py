"""What the current frame set's output says: completeness, markers, the problems it lists.

The images' problems (a missing or corrupt file) come from whoever prepares the
images (:meth:`FrameInfo.set_image_problems`), once they are decoded.
"""

from __future__ import annotations

from datetime import UTC, datetime
from html import escape

from PySide6.QtCore import Qt
from PySide6.QtGui import QColor, QPalette
from PySide6.QtWidgets import QLabel, QSizePolicy, QWidget

from handle_app.gui.session_model import SessionModel


class FrameInfo(QLabel):
    """A text panel bound to the model's current frame set."""

    def __init__(self, model: SessionModel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.model = model
        self.setAlignment(Qt.AlignmentFlag.AlignTop | Qt.AlignmentFlag.AlignLeft)
        self.setWordWrap(True)
        self.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        # a palette, not a style sheet: style-sheet painting cost about a millisecond per frame change
        palette = self.palette()
        palette.setColor(QPalette.ColorRole.Window, QColor("#f4f4f4"))
        self.setPalette(palette)
        self.setAutoFillBackground(True)
        self.setMargin(6)
        # the text never resizes the image grid (a relayout per frame change costs time)
        self.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Ignored)
        self._image_problems: tuple[int | None, list[str]] = (None, [])
        model.session_changed.connect(self.refresh)
        model.frame_changed.connect(lambda _f: self.refresh())
        model.outputs_changed.connect(self.refresh)
        self.refresh()

    def refresh(self) -> None:
        """Describe the current frame set."""
        frame = self.model.current_frame
        if self.model.session is None or frame is None:
            self.setText("no frame set")
            return
        lines = [f"<b>frame set {frame}</b>"]
        frame_set = self.model.frame_set(frame)
        timestamp = frame_set.timestamp if frame_set is not None else None
        if timestamp is not None:
            lines.append(datetime.fromtimestamp(timestamp, UTC).strftime("%Y-%m-%d %H:%M:%S.%f UTC"))
        state = self.model.output(frame)
        if state.config is None:
            lines.append(f"<span style='color:#b35c00'>{escape(state.problem or '')}</span>")
        else:
            config = state.config
            lines.append("complete hand model" if config.model_complete else "<b>degraded</b> hand model")
            lines.append(f"{len(config.markers)} labelled markers, {len(config.unassigned)} unassigned")
            lines.append(f"{len(config.joint_centres)} joint centres")
            for problem in config.problems:
                where = f" ({problem.file})" if problem.file else ""
                lines.append(
                    f"<span style='color:#b00'>{escape(problem.stage)}: "
                    f"{escape(problem.message)}{where}</span>"
                )
        problems_frame, problems = self._image_problems
        if problems_frame == frame:
            lines += [f"<span style='color:#b00'>{escape(problem)}</span>" for problem in problems]
        self.setText("<br>".join(lines))

    def set_image_problems(self, frame: int | None, problems: list[str]) -> None:
        """What went wrong with frame set ``frame``'s images (shown while it is current)."""
        if self._image_problems == (frame, problems):
            return
        shown_before = self._shown_problems()
        self._image_problems = (frame, list(problems))
        if self._shown_problems() != shown_before:  # a new frame set's (no) problems: its text is set
            self.refresh()

    def _shown_problems(self) -> list[str]:
        frame, problems = self._image_problems
        return problems if frame == self.model.current_frame else []
