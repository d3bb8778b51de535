"""The processing and visualisation module (thesis 5.2.6): images, 3D hand, trajectories.

Keyboard scrubbing: ← → one frame set, Page Up/Down ten, Home/End first/last,
space plays at the session's rate. The tab's actions (process, export) are
signals; the main window runs them in workers.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QKeyEvent
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSpinBox,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from handle_app.gui.session_actions import ExportKind
from handle_app.gui.session_model import SessionModel
from handle_app.gui.viewer.camera_views import CameraViews, LabelMode
from handle_app.gui.viewer.frame_slider import PAGE_STEP, FrameSlider

if TYPE_CHECKING:
    from handle_app.gui.viewer.hand_gl_view import HandGLView
    from handle_app.gui.viewer.trajectory_panel import TrajectoryPanel

MAX_FILL_GAP = 100
"""The longest gap (frame sets) the viewer offers to fill."""
SHARES = (0.44, 0.5)
"""The share of the camera images beside the 3D view and of the images and 3D view above
the plots, when those are made after the window shows (as the splitters lay them out when
made at once)."""
VIEW_PRELOAD = ("handle_app.gui.viewer.opengl",)
"""What the 3D view imports that knows no Qt (PyOpenGL, as the views set it up: half a second
of a start): it can be imported in the background before :meth:`ViewerTab.build_next_view`
(:mod:`handle_app.gui.preload`)."""


class ViewerTab(QWidget):
    """Camera images and rectified pairs, the 3D hand, the trajectories, the frame slider.

    With ``views_later`` the 3D view and the plots are made by :meth:`build_views` when
    called (the main window does once the window shows, their modules imported in the
    background); until then their places say they are loading.
    """

    gl_view: HandGLView
    trajectories: TrajectoryPanel

    process_requested = Signal()
    export_requested = Signal(object)  # ExportKind

    def __init__(
        self, model: SessionModel, parent: QWidget | None = None, *, views_later: bool = False
    ) -> None:
        super().__init__(parent)
        self.model = model
        self.views_built = False
        """The 3D view and the plots are made (:meth:`build_views`)."""
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        self.process_button = QPushButton("Process session")
        self.process_button.setToolTip("reconstruct the hand in every frame set (writes output/)")
        self.export_csv_button = QPushButton("Export joint angles (CSV)…")
        self.export_xml_button = QPushButton("Export configurations (XML)…")
        self.markers_box = QCheckBox("marker cloud")
        self.markers_box.setToolTip("show the reconstructed markers, labelled and unassigned")
        self.labels_box = QComboBox()
        for mode in LabelMode:
            self.labels_box.addItem(f"labels {mode.value}", mode)
        self.labels_box.setCurrentIndex(list(LabelMode).index(LabelMode.HOVER))
        self.labels_box.setToolTip(
            "marker labels over the images: off, on, or for the marker under the cursor"
        )
        self.fill_gaps_box = QSpinBox()
        self.fill_gaps_box.setRange(0, MAX_FILL_GAP)
        self.fill_gaps_box.setPrefix("fill gaps up to ")
        self.fill_gaps_box.setSuffix(" frames")
        self.fill_gaps_box.setSpecialValueText("fill gaps: off")
        self.fill_gaps_box.setToolTip(
            "fill a joint missing for at most this many frame sets from its neighbours "
            "(as the export's gap filling); filled values are drawn dashed"
        )
        self.frame_status = QLabel()
        self.frame_status.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        for button in (
            self.process_button,
            self.export_csv_button,
            self.export_xml_button,
            self.markers_box,
            self.labels_box,
            self.fill_gaps_box,
        ):
            button.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        tools = QHBoxLayout()
        tools.addWidget(self.process_button)
        tools.addWidget(self.export_csv_button)
        tools.addWidget(self.export_xml_button)
        tools.addWidget(self.markers_box)
        tools.addWidget(self.labels_box)
        tools.addWidget(self.fill_gaps_box)
        tools.addWidget(self.frame_status, 1)

        self.camera_views = CameraViews(model)
        self.slider = FrameSlider(model)
        self._top = QSplitter(Qt.Orientation.Horizontal)
        self._top.addWidget(self.camera_views)
        main = QSplitter(Qt.Orientation.Vertical)
        main.addWidget(self._top)
        self._main = main
        if views_later:
            self._top.addWidget(_loading("the 3D hand"))
            main.addWidget(_loading("the trajectories"))
        else:
            self.build_views()
        for splitter in (self._top, main):
            splitter.setStretchFactor(0, 3)
            splitter.setStretchFactor(1, 2)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addLayout(tools)
        layout.addWidget(main, 1)
        layout.addWidget(self.slider)

        self.process_button.clicked.connect(self.process_requested)
        self.export_csv_button.clicked.connect(lambda: self.export_requested.emit(ExportKind.CSV))
        self.export_xml_button.clicked.connect(lambda: self.export_requested.emit(ExportKind.XML))
        self.labels_box.currentIndexChanged.connect(
            lambda _i: self.camera_views.set_label_mode(self.labels_box.currentData())
        )
        self.fill_gaps_box.valueChanged.connect(model.set_fill_gaps)
        model.session_changed.connect(self._update_status)
        model.frame_changed.connect(lambda _f: self._update_status())
        model.outputs_changed.connect(self._update_status)
        self._update_status()

    def build_views(self) -> None:
        """Make the 3D view and the trajectory plots in their places (once)."""
        while self.build_next_view():
            pass

    def build_next_view(self) -> bool:
        """Make the first of the 3D view and the plots not made yet; whether one is still left.

        The main window makes each in a turn of its event loop of its own (the 3D view
        once :data:`VIEW_PRELOAD` is imported; pyqtgraph's import and the three plots take
        a few tenths of a second), so the window answers between them.
        """
        if self.views_built:
            return False
        if not hasattr(self, "gl_view"):
            from handle_app.gui.viewer.hand_gl_view import HandGLView  # noqa: PLC0415 (PyOpenGL: after the window shows)

            self.gl_view = HandGLView(self.model)
            self.gl_view.set_show_markers(self.markers_box.isChecked())
            self.markers_box.toggled.connect(self.gl_view.set_show_markers)
            _place(self._top, self.gl_view, SHARES[0])
            return True
        from handle_app.gui.viewer.trajectory_panel import TrajectoryPanel  # noqa: PLC0415 (pyqtgraph: the same)

        self.trajectories = TrajectoryPanel(self.model)
        _place(self._main, self.trajectories, SHARES[1])
        self.views_built = True
        return False

    def shows(self, frame: int) -> bool:
        """Every visible part's last paint showed frame set ``frame`` in full: each image view
        its picture (or why there is none), the 3D view its scene, each plot its marker."""
        views = self.camera_views.views()
        return (
            self.views_built
            and all(view.painted == (frame, True) for view in views)
            and all(view.image_frame == frame for view in views if view.image is not None)
            and self.gl_view.painted_frame == frame
            and all(plot.painted_current == frame for plot in self.trajectories.plots.values())
        )

    def _update_status(self) -> None:
        has_session = self.model.session is not None
        for widget in (self.process_button, self.export_csv_button, self.export_xml_button):
            widget.setEnabled(has_session)
        if not has_session:
            self.frame_status.setText("no session is open")
            return
        state = self.model.output()
        if state.config is not None:
            complete = "complete" if state.config.model_complete else "degraded"
            self.frame_status.setText(f"frame set {state.frame}: {complete} hand model")
            self._set_status_style("")
        else:
            hint = " — press “Process session”" if self.model.processed_count == 0 else ""
            self.frame_status.setText((state.problem or "") + hint)
            self._set_status_style("color: #b35c00;")

    def _set_status_style(self, style: str) -> None:
        """Only when it changes: setting a style sheet re-polishes the label (each frame change)."""
        if self.frame_status.styleSheet() != style:
            self.frame_status.setStyleSheet(style)

    def keyPressEvent(self, event: QKeyEvent) -> None:
        key = Qt.Key(event.key())
        steps: dict[Qt.Key, int] = {
            Qt.Key.Key_Left: -1,
            Qt.Key.Key_Right: 1,
            Qt.Key.Key_PageUp: -PAGE_STEP,
            Qt.Key.Key_PageDown: PAGE_STEP,
        }
        if key in steps:
            self.model.step(steps[key])
        elif key == Qt.Key.Key_Home:
            self.model.set_position(0)
        elif key == Qt.Key.Key_End:
            self.model.set_position(len(self.model.frames) - 1)
        elif key == Qt.Key.Key_Space:
            self.slider.toggle_play()
        else:
            super().keyPressEvent(event)
            return
        event.accept()


def _place(splitter: QSplitter, view: QWidget, share: float) -> None:
    """``view`` at ``splitter``'s second place, in place of the loading note if there is one
    (then the first place gets ``share`` of the length)."""
    if splitter.count() < 2:
        splitter.addWidget(view)
        return
    note = splitter.replaceWidget(1, view)
    if note is not None:
        note.deleteLater()
    total = sum(splitter.sizes())
    splitter.setSizes([round(total * share), total - round(total * share)])


def _loading(what: str) -> QLabel:
    """The place of a view still being made."""
    label = QLabel(f"loading {what}…")
    label.setAlignment(Qt.AlignmentFlag.AlignCenter)
    label.setStyleSheet("color: #888;")
    return label
