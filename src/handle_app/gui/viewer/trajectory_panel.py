"""The session's trajectories (thesis figures 6.9-6.13), bound to the model.

Thumb flexion, index flexion (from ``handle_app.core.hand.angles.joint_angles``,
where it is in the build) and the thumb-index fingertip centre distance. Clicking
a plot makes that frame set current.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtWidgets import QVBoxLayout, QWidget

from handle_app.core.hand.anatomy import Finger
from handle_app.gui.session_model import SessionModel
from handle_app.gui.viewer.trajectory_plot import Curve, TrajectoryPlot

CURVE_COLORS = ((0.85, 0.33, 0.10), (0.00, 0.45, 0.74), (0.47, 0.67, 0.19), (0.49, 0.18, 0.56))
DISTANCE_COLOR = (0.2, 0.2, 0.2)


class TrajectoryPanel(QWidget):
    """Three stacked plots over the session."""

    def __init__(self, model: SessionModel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.model = model
        self.plots = {
            Finger.THUMB: TrajectoryPlot("thumb flexion/extension", "deg"),
            Finger.INDEX: TrajectoryPlot("index finger flexion/extension", "deg"),
            "distance": TrajectoryPlot("thumb-index fingertip centre distance", "mm"),
        }
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(2)
        for plot in self.plots.values():
            layout.addWidget(plot)
            plot.frame_clicked.connect(self.model.set_frame)
        model.session_changed.connect(self.refresh)
        model.outputs_changed.connect(self.refresh)
        model.frame_changed.connect(self._on_frame)
        self.refresh()

    def refresh(self) -> None:
        """Re-plot from the model's trajectories."""
        trajectories = self.model.trajectories
        if trajectories is None:
            for plot in self.plots.values():
                plot.set_data(np.zeros(0), [], note="no session is open")
            return
        unprocessed = "" if trajectories.processed_count else "the session is not processed"
        for finger in (Finger.THUMB, Finger.INDEX):
            curves = [
                Curve(joint.upper(), trajectories.angles[label], CURVE_COLORS[i % len(CURVE_COLORS)])
                for i, joint in enumerate(finger.joints)
                if (label := f"{finger.value}.{joint}.flexion") in trajectories.angles
            ]
            note = unprocessed or trajectories.angles_note or "no flexion angles in the outputs"
            self.plots[finger].set_data(trajectories.frames, curves, note=note)
        distance = Curve(
            "distance", trajectories.fingertip_distance(Finger.THUMB, Finger.INDEX), DISTANCE_COLOR
        )
        self.plots["distance"].set_data(
            trajectories.frames, [distance], note=unprocessed or "no fingertip centres in the outputs"
        )
        self._on_frame(self.model.current_frame)

    def _on_frame(self, frame: int | None) -> None:
        for plot in self.plots.values():
            plot.set_current(frame)
