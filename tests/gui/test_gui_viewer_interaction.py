"""Using the viewer as a person would: zoom and pan the images, labels, the plots' crosshair,
one colour per joint, the palm, a session whose results are still being read."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, QSettings, Qt
from PySide6.QtGui import QImage, QWheelEvent
from PySide6.QtWidgets import QApplication

from handle_app.core.hand.anatomy import Finger
from handle_app.core.pipeline.results_index import INDEX_FILE, ResultsIndex
from handle_app.core.pipeline.runner import ProcessingOptions, process_session
from handle_app.core.session import Session
from handle_app.gui.app import save_screenshot
from handle_app.gui.colors import Palette
from handle_app.gui.main_window import MainWindow
from handle_app.gui.placeholders import TabName
from handle_app.gui.viewer.camera_views import ImageView, LabelMode
from handle_app.gui.viewer.trajectory_plot import Curve, TrajectoryPlot, split_filled
from handle_app.gui.viewer.viewer_tab import ViewerTab
from helpers.screenshots import shoot
from helpers.truth_outputs import SAMPLE_SESSION, UNPROCESSED_FRAME, processed_sample_copy
from helpers.viewer import shown_viewer_tab


@pytest.fixture(scope="module")
def processed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return processed_sample_copy(tmp_path_factory.mktemp("interaction"))


@pytest.fixture
def tab(qtbot, processed: Path) -> ViewerTab:
    tab = shown_viewer_tab(qtbot, processed)
    tab.model.set_frame(20)
    qtbot.waitUntil(lambda: tab.camera_views.camera_views[2].painted == (20, True), timeout=10000)
    return tab


def _wheel(widget: ImageView, position: QPointF, steps: int) -> None:
    global_position = widget.mapToGlobal(position)
    event = QWheelEvent(
        position,
        QPointF(global_position),
        QPoint(0, 0),
        QPoint(0, 120 * steps),
        Qt.MouseButton.NoButton,
        Qt.KeyboardModifier.NoModifier,
        Qt.ScrollPhase.NoScrollPhase,
        False,
    )
    QApplication.sendEvent(widget, event)


def test_wheel_zooms_about_the_cursor_and_drag_pans(tab: ViewerTab, qtbot) -> None:
    view = tab.camera_views.camera_views[2]
    fit = view.fit_rect()
    anchor = QPointF(fit.left() + fit.width() * 0.25, fit.top() + fit.height() * 0.25)
    image_point = (anchor.x() - fit.left()) / fit.width()  # share of the image's width under the cursor
    _wheel(view, anchor, 3)
    assert view.zoom == pytest.approx(1.25**3)
    zoomed = view.target_rect()
    assert zoomed.width() == pytest.approx(fit.width() * view.zoom)
    assert (anchor.x() - zoomed.left()) / zoomed.width() == pytest.approx(image_point, abs=1e-6)
    before = view.target_rect().topLeft()
    centre = view.rect().center()
    qtbot.mousePress(view, Qt.MouseButton.LeftButton, pos=centre)
    qtbot.mouseMove(view, centre + QPoint(40, 25))
    qtbot.mouseRelease(view, Qt.MouseButton.LeftButton, pos=centre + QPoint(40, 25))
    moved = view.target_rect().topLeft() - before
    assert (moved.x(), moved.y()) == pytest.approx((40, 25))
    _wheel(view, anchor, -10)  # out to the whole image, never smaller
    assert view.zoom == 1.0 and view.target_rect() == view.fit_rect()


def test_double_click_enlarges_a_view_and_back(tab: ViewerTab, qtbot) -> None:
    views = tab.camera_views
    small = views.camera_views[1].width()
    qtbot.mouseDClick(views.camera_views[1], Qt.MouseButton.LeftButton)
    assert views.enlarged is views.camera_views[1]
    assert not views.camera_views[2].isVisible() and not views.frame_info.isVisible()
    qtbot.waitUntil(lambda: views.camera_views[1].width() > 1.5 * small, timeout=5000)
    qtbot.mouseDClick(views.camera_views[1], Qt.MouseButton.LeftButton)
    assert views.enlarged is None and views.camera_views[2].isVisible() and views.frame_info.isVisible()


def test_labels_off_on_and_on_hover(tab: ViewerTab, qtbot) -> None:
    view = tab.camera_views.camera_views[2]
    assert tab.labels_box.currentData() is LabelMode.HOVER and view.label_mode is LabelMode.HOVER
    index = view.overlay.labels.index("I.tip")
    fit = view.target_rect()
    scale = fit.width() / 640
    x, y = view.overlay.points[index]
    marker = QPoint(round(fit.left() + (x + 0.5) * scale), round(fit.top() + (y + 0.5) * scale))
    qtbot.mouseMove(view, marker)
    qtbot.waitUntil(lambda: view.hovered is not None, timeout=3000)
    hovered = view.hovered
    assert hovered is not None and view.overlay.labels[hovered].startswith(
        "I."
    )  # the index finger's markers are close
    tab.labels_box.setCurrentIndex(list(LabelMode).index(LabelMode.ON))
    assert all(v.label_mode is LabelMode.ON for v in tab.camera_views.views())
    tab.labels_box.setCurrentIndex(list(LabelMode).index(LabelMode.OFF))
    assert view.label_mode is LabelMode.OFF


@pytest.fixture(scope="module")
def pipeline_processed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The sample processed by the pipeline (with DH chains, so joint angles)."""
    path = tmp_path_factory.mktemp("pipeline") / "tip"
    shutil.copytree(SAMPLE_SESSION, path, ignore=shutil.ignore_patterns("output", ".output-*"))
    process_session(Session.open(path), ProcessingOptions(workers=1))
    return path


def test_one_colour_per_joint_in_plots_overlays_and_3d(qtbot, pipeline_processed: Path) -> None:
    tab = shown_viewer_tab(qtbot, pipeline_processed)
    tab.model.set_frame(2)
    palette = Palette.of_session(tab.model.session)
    pip = palette.joint("index", "pip")
    curves = {c.label: c for c in tab.trajectories.plots[Finger.INDEX].curves}
    assert curves["PIP"].color == pip
    view = tab.camera_views.camera_views[2]
    assert view.overlay.colors[view.overlay.labels.index("I.pip")] == pip
    state = tab.model.output()
    assert state.config is not None
    names = [(j.finger, j.name) for j in state.config.joint_centres]
    sphere_colours = [s.color for s in tab.gl_view.scene.spheres]
    assert pip in sphere_colours
    # the joints of one finger differ; the fingers' hues come from the session's colours
    assert len({palette.joint("index", j) for j in Finger.INDEX.marker_joints}) == 4
    assert len(names) == len(sphere_colours)


def test_palette_follows_the_thresholds_hues(tab: ViewerTab) -> None:
    session = tab.model.session
    assert session is not None
    thresholds = session.calibration.color_thresholds
    palette = Palette.of_thresholds(thresholds)
    for finger in Finger:
        ranges = thresholds.for_finger(finger).ranges
        middles = np.radians([(r.lower.hue + r.upper.hue) for r in ranges])  # OpenCV hue x 2 = degrees
        expected = np.degrees(np.angle(np.mean(np.exp(1j * middles)))) % 360.0
        assert palette.hues[finger.value] == pytest.approx(expected, abs=0.5), finger


def test_crosshair_follows_the_mouse_and_reads_out(tab: ViewerTab, qtbot) -> None:
    plot = tab.trajectories.plots["distance"]
    seconds = float(tab.model.times[30])
    value = float(np.nanmean(plot.curves[0].values))
    point = plot.widget.mapFromScene(plot.scene_position_of(seconds, value))
    qtbot.mouseMove(plot.widget.viewport(), point)
    qtbot.waitUntil(plot.crosshair_x.isVisible, timeout=3000)
    assert plot.crosshair_x.value() == pytest.approx(seconds, abs=0.02)
    assert "frame set 30" in plot.readout.toPlainText() and " s, " in plot.readout.toPlainText()


def test_filled_samples_are_drawn_dashed(qtbot) -> None:
    values = np.arange(10, dtype=float)
    filled = np.zeros(10, dtype=bool)
    filled[4:6] = True
    measured, dashed = split_filled(values, filled)
    assert np.isnan(measured[4:6]).all() and np.isfinite(measured[[3, 6]]).all()
    assert dashed is not None and np.isfinite(dashed[3:7]).all() and np.isnan(dashed[[2, 7]]).all()
    plot = TrajectoryPlot("test", "deg")
    qtbot.addWidget(plot)
    plot.set_data(np.arange(10), [Curve("A", values, (1.0, 0.0, 0.0), filled)], times=np.arange(10) / 60)
    assert plot.pen_styles() == [Qt.PenStyle.SolidLine, Qt.PenStyle.DashLine]
    plot.set_data(np.arange(10), [Curve("A", values, (1.0, 0.0, 0.0))], times=np.arange(10) / 60)
    assert plot.pen_styles() == [Qt.PenStyle.SolidLine]


def test_palm_and_legend_in_the_3d_view(tab: ViewerTab, qtbot) -> None:
    assert tab.gl_view.scene.palm.shape == (6, 3)  # RU, thumb CMC, four MCPs
    tab.gl_view.update()
    qtbot.waitUntil(lambda: tab.gl_view.painted_frame == 20, timeout=5000)
    picture = tab.gl_view.grab()
    assert not picture.isNull()


def test_a_session_without_its_index_opens_at_once_and_fills_in(
    qtbot, processed: Path, tmp_path: Path
) -> None:
    copy = tmp_path / "no-index"
    shutil.copytree(processed, copy)
    (copy / "output" / INDEX_FILE).unlink()
    tab = shown_viewer_tab(qtbot, copy)
    model = tab.model
    assert model.current_frame == 0 and model.processed_count < 59
    qtbot.waitUntil(lambda: not model.loading_results, timeout=60000)
    assert model.processed_count == 59
    assert not model.trajectories.processed[model.frames.index(UNPROCESSED_FRAME)]
    distance = tab.trajectories.plots["distance"].curves[0].values
    assert np.count_nonzero(np.isfinite(distance)) == 58  # the plots filled in (frame 30 lacks its tip)
    written = ResultsIndex.load(copy / "output")
    assert written is not None and len(written) == 59  # and the index is back for next time


@pytest.mark.screenshot
def test_viewer_screenshot(qtbot, pipeline_processed: Path, tmp_path: Path) -> None:
    """The README's picture, as a user sees the viewer: ``--screenshot``'s rendering of the window
    (the 3D view included), and with ``HANDLE_APP_SCREENSHOTS`` set, ``viewer.png`` there."""
    window = MainWindow(settings=QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat))
    qtbot.addWidget(window)
    window.resize(1500, 950)
    window.show()
    assert window.open_session(pipeline_processed)
    window.show_tab(TabName.VIEWER)
    tab = window.viewer
    tab.model.set_frame(40)
    views = tab.camera_views
    qtbot.waitUntil(lambda: all(v.painted == (40, True) for v in views.views()), timeout=10000)
    view = views.camera_views[2]
    tip = view.overlay.labels.index("T.tip")
    target = view.target_rect()
    scale = target.width() / 640
    x, y = view.overlay.points[tip]
    qtbot.mouseMove(
        view, QPoint(round(target.left() + (x + 0.5) * scale), round(target.top() + (y + 0.5) * scale))
    )
    qtbot.waitUntil(lambda: view.hovered is not None, timeout=3000)
    qtbot.waitUntil(lambda: tab.gl_view.painted_frame == 40, timeout=5000)
    path = tmp_path / "viewer.png"
    save_screenshot(window, path)
    shoot(window, "viewer")
    window.close()
    image = QImage(str(path))
    assert (image.width(), image.height()) == (1500, 950)
