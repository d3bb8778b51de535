"""The session's trajectories (thesis figures 6.9-6.13), bound to the model.

Thumb flexion, index flexion (from the results index's joint angles) and the
thumb-index fingertip centre distance, over the session's time in seconds; the
three plots share their time axis (zoom one, all follow). Each joint has its
colour of the application's palette. Clicking a plot makes that frame set current.
While a session's output files are still being read the plots fill in. Values the
model's gap filling set (:attr:`SessionModel.fill_gaps`) are drawn dashed.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtWidgets import QVBoxLayout, QWidget

from handle_app.core.hand.anatomy import Finger
from handle_app.gui.colors import DISTANCE_RGB, Palette
from handle_app.gui.session_model import SessionModel
from handle_app.gui.viewer.trajectory_plot import Curve, TrajectoryPlot

DISTANCE = "distance"


class TrajectoryPanel(QWidget):
    """Three stacked plots over the session."""

    def __init__(self, model: SessionModel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.model = model
        self.plots = {
            Finger.THUMB: TrajectoryPlot("thumb flexion/extension", "deg"),
            Finger.INDEX: TrajectoryPlot("index finger flexion/extension", "deg"),
            DISTANCE: TrajectoryPlot("thumb-index fingertip centre distance", "mm"),
        }
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(2)
        first = next(iter(self.plots.values()))
        for plot in self.plots.values():
            layout.addWidget(plot)
            plot.frame_clicked.connect(self.model.set_frame)
            if plot is not first:
                plot.item.setXLink(first.item)
        model.session_changed.connect(self.refresh)
        model.outputs_changed.connect(self.refresh)
        model.fill_gaps_changed.connect(lambda _n: self.refresh())
        model.frame_changed.connect(self._on_frame)
        self.refresh()

    def refresh(self) -> None:
        """Re-plot from the model's trajectories."""
        trajectories = self.model.trajectories
        if trajectories is None:
            for plot in self.plots.values():
                plot.set_data(np.zeros(0), [], note="no session is open")
            return
        palette = Palette.of_session(self.model.session)
        times = self.model.times
        loading = " (reading the results…)" if self.model.loading_results else ""
        unprocessed = "" if trajectories.processed_count else "the session is not processed" + loading
        for finger in (Finger.THUMB, Finger.INDEX):
            curves = [
                Curve(
                    joint.upper(),
                    trajectories.angles[label],
                    palette.joint(finger.value, joint),
                    trajectories.filled.get(label),
                )
                for joint in finger.joints
                if (label := f"{finger.value}.{joint}.flexion") in trajectories.angles
                and np.isfinite(trajectories.angles[label]).any()
            ]
            note = unprocessed or trajectories.angles_note or "no flexion angles in the outputs"
            self.plots[finger].set_data(trajectories.frames, curves, times=times, note=note)
        distance = Curve(
            "distance",
            trajectories.fingertip_distance(Finger.THUMB, Finger.INDEX),
            DISTANCE_RGB,
            trajectories.filled.get(DISTANCE),
        )
        self.plots[DISTANCE].set_data(
            trajectories.frames,
            [distance],
            times=times,
            note=unprocessed or "no fingertip centres in the outputs",
        )
        self._on_frame(self.model.current_frame)

    def _on_frame(self, frame: int | None) -> None:
        for plot in self.plots.values():
            plot.set_current(frame)
