"""The OpenGL 3D view of one frame set's hand (thesis figure 5.13).

Joints as spheres of the subject's joint diameters, bones as cylinders, the base
frame's axes, and the raw marker cloud (labelled and unassigned) as a toggle.
Legacy fixed-function OpenGL (compatibility profile). The sphere and cylinder
meshes are uploaded once into vertex buffers in ``initializeGL``; a frame change
only replaces the list of per-instance transforms (pyqtgraph's GL items' idea:
re-upload only what changed). Left drag orbits, right or middle drag pans, the
wheel zooms, a double click resets the view; the view is kept while scrubbing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from OpenGL import GL
from OpenGL.error import Error as GLError
from PySide6.QtCore import QPoint, Qt
from PySide6.QtGui import QMouseEvent, QResizeEvent, QWheelEvent
from PySide6.QtOpenGLWidgets import QOpenGLWidget
from PySide6.QtWidgets import QLabel, QWidget

from handle_app.core.hand.hand_figure import HandFigure, hand_figure
from handle_app.gui.colors import BONE_RGB, UNASSIGNED_RGB, finger_rgb
from handle_app.gui.session_model import SessionModel
from handle_app.gui.viewer.gl_meshes import (
    Mesh,
    segment_transform,
    sphere_transform,
    unit_cylinder,
    unit_sphere,
)
from handle_app.gui.viewer.orbit_camera import OrbitCamera

AXIS_LENGTH_MM = 60.0
VIEW_MARGIN = 1.6
BACKGROUND = (0.13, 0.14, 0.16, 1.0)
ORBIT_DEG_PER_PX = 0.4
ZOOM_PER_WHEEL_STEP = 0.9


@dataclass(frozen=True, eq=False)
class Instance:
    """One mesh drawn once: (4, 4) object2ref and an (r, g, b) colour."""

    transform: np.ndarray
    color: tuple[float, float, float]


@dataclass(frozen=True, eq=False)
class HandScene:
    """What the view draws for one frame set (per frame: transforms only)."""

    spheres: tuple[Instance, ...] = ()
    cylinders: tuple[Instance, ...] = ()
    marker_spheres: tuple[Instance, ...] = ()
    base2ref: np.ndarray | None = None


def scene_of(figure: HandFigure, *, marker_diameter: float, wrist_marker_diameter: float) -> HandScene:
    """The instances of ``figure``: joints, bones, markers (sized by the marker diameters)."""
    spheres = tuple(
        Instance(sphere_transform(p, r), finger_rgb(f))
        for p, r, f in zip(figure.joints, figure.joint_radii, figure.joint_fingers, strict=True)
    )
    cylinders = tuple(
        Instance(segment_transform(figure.joints[a], figure.joints[b], r), BONE_RGB)
        for (a, b), r in zip(figure.bones, figure.bone_radii, strict=True)
    )
    markers = [
        Instance(
            sphere_transform(p, (wrist_marker_diameter if f == "wrist" else marker_diameter) / 2.0),
            finger_rgb(f),
        )
        for p, f in zip(figure.markers, figure.marker_fingers, strict=True)
    ]
    markers += [
        Instance(sphere_transform(p, marker_diameter / 2.0), UNASSIGNED_RGB) for p in figure.unassigned
    ]
    return HandScene(spheres, cylinders, tuple(markers), figure.base2ref)


class _GpuMesh:
    """A :class:`Mesh` in two vertex buffers."""

    def __init__(self, mesh: Mesh) -> None:
        self.count = mesh.count
        self.vertex_buffer, self.normal_buffer = (int(b) for b in GL.glGenBuffers(2))
        for buffer, data in ((self.vertex_buffer, mesh.vertices), (self.normal_buffer, mesh.normals)):
            GL.glBindBuffer(GL.GL_ARRAY_BUFFER, buffer)
            GL.glBufferData(GL.GL_ARRAY_BUFFER, data.nbytes, np.ascontiguousarray(data), GL.GL_STATIC_DRAW)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)

    def bind(self) -> None:
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.vertex_buffer)
        GL.glVertexPointer(3, GL.GL_FLOAT, 0, None)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self.normal_buffer)
        GL.glNormalPointer(GL.GL_FLOAT, 0, None)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)

    def draw(self, instances: tuple[Instance, ...]) -> None:
        if not instances:
            return
        self.bind()
        for instance in instances:
            GL.glColor3f(*instance.color)
            GL.glPushMatrix()
            GL.glMultMatrixd(np.ascontiguousarray(instance.transform.T))
            GL.glDrawArrays(GL.GL_TRIANGLES, 0, self.count)
            GL.glPopMatrix()


HINT = "drag: orbit · right drag: pan · wheel: zoom · double click: reset"


def _overlay_label(parent: QWidget, style: str) -> QLabel:
    label = QLabel(parent)
    label.setStyleSheet(f"background: transparent; {style}")
    label.setWordWrap(True)
    label.setAttribute(Qt.WidgetAttribute.WA_TransparentForMouseEvents)
    return label


class HandGLView(QOpenGLWidget):
    """The 3D hand of the model's current frame set."""

    def __init__(self, model: SessionModel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.model = model
        self.camera = OrbitCamera()
        self.show_markers = False
        self.scene = HandScene()
        self.message = ""
        self.gl_error: str | None = None
        self._sphere: _GpuMesh | None = None
        self._cylinder: _GpuMesh | None = None
        self._drag: tuple[QPoint, Qt.MouseButton] | None = None
        self._view_set = False
        self.setMinimumSize(240, 200)
        self.setFocusPolicy(Qt.FocusPolicy.ClickFocus)  # unhandled keys reach the viewer tab
        # Text over the GL picture lives in child labels: painting it with QPainter after
        # raw GL calls in paintGL does not show (the paint engine's state is clobbered).
        self.message_label = _overlay_label(self, "color: rgb(230, 230, 230);")
        self.hint_label = _overlay_label(self, "color: rgb(150, 150, 150);")
        self.hint_label.setText(HINT)
        model.session_changed.connect(self._on_session)
        model.frame_changed.connect(lambda _f: self.refresh())
        model.outputs_changed.connect(self.refresh)
        self.refresh()

    # model -> scene ---------------------------------------------------------------
    def _on_session(self) -> None:
        self._view_set = False
        self.refresh()

    def refresh(self) -> None:
        """Rebuild the instance transforms for the current frame set (no GL upload)."""
        state = self.model.output()
        session = self.model.session
        if state.config is None or session is None:
            self.scene = HandScene()
            self.message = state.problem or ""
        else:
            dims = session.calibration.hand_dimensions
            figure = hand_figure(state.config, dims)
            markers = dims.markers
            self.scene = scene_of(
                figure,
                marker_diameter=markers.finger_diameter if markers else 6.0,
                wrist_marker_diameter=markers.wrist_diameter if markers else 15.0,
            )
            self.message = "" if figure.complete else "degraded: drawn as far as reconstructed"
            if figure.empty:
                self.message = f"frame set {state.frame}: no hand was reconstructed"
            if not self._view_set and (centre := figure.centre()) is not None:
                self.reset_view(centre)
        self.message_label.setText(self.gl_error or self.message)
        self.update()

    def set_show_markers(self, show: bool) -> None:
        """Draw the raw marker cloud (labelled and unassigned markers)."""
        self.show_markers = show
        self.update()

    def reset_view(self, target: np.ndarray | None = None) -> None:
        """Look at ``target`` (default: the current hand) from camera 2's side."""
        if target is None:
            state = self.model.output()
            session = self.model.session
            if state.config is not None and session is not None:
                target = hand_figure(state.config, session.calibration.hand_dimensions).centre()
        self.camera = OrbitCamera()
        if target is not None:
            self.camera.target = np.asarray(target, dtype=np.float64)
            self.camera.distance = 450.0
            self.camera.azimuth, self.camera.elevation = -25.0, 20.0
            self._view_set = True
        self.update()

    # GL ----------------------------------------------------------------------------
    def initializeGL(self) -> None:
        try:
            self._sphere = _GpuMesh(unit_sphere())
            self._cylinder = _GpuMesh(unit_cylinder())
        except (GLError, ValueError) as exc:  # a driver without vertex buffers: say so in the view
            self.gl_error = f"OpenGL cannot draw here: {exc}"
            self.message_label.setText(self.gl_error)

    def paintGL(self) -> None:
        GL.glClearColor(*BACKGROUND)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        if self._sphere is not None and self._cylinder is not None:
            self._draw_scene(self._sphere, self._cylinder)

    def _draw_scene(self, sphere: _GpuMesh, cylinder: _GpuMesh) -> None:
        ratio = self.devicePixelRatioF()
        width, height = int(self.width() * ratio), int(self.height() * ratio)
        GL.glViewport(0, 0, width, height)
        GL.glMatrixMode(GL.GL_PROJECTION)
        GL.glLoadMatrixd(np.ascontiguousarray(self.camera.projection(width / max(height, 1)).T))
        GL.glMatrixMode(GL.GL_MODELVIEW)
        GL.glLoadIdentity()
        GL.glLightfv(GL.GL_LIGHT0, GL.GL_POSITION, (0.3, 0.5, 1.0, 0.0))  # eye space: a headlight
        GL.glLightfv(GL.GL_LIGHT0, GL.GL_DIFFUSE, (0.85, 0.85, 0.85, 1.0))
        GL.glLightfv(GL.GL_LIGHT0, GL.GL_AMBIENT, (0.25, 0.25, 0.25, 1.0))
        GL.glLoadMatrixd(np.ascontiguousarray(self.camera.ref2view().T))
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glEnable(GL.GL_LIGHTING)
        GL.glEnable(GL.GL_LIGHT0)
        GL.glEnable(GL.GL_NORMALIZE)
        GL.glEnable(GL.GL_COLOR_MATERIAL)
        GL.glColorMaterial(GL.GL_FRONT_AND_BACK, GL.GL_AMBIENT_AND_DIFFUSE)
        GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
        GL.glEnableClientState(GL.GL_NORMAL_ARRAY)
        try:
            sphere.draw(self.scene.spheres)
            cylinder.draw(self.scene.cylinders)
            if self.show_markers:
                sphere.draw(self.scene.marker_spheres)
        finally:
            GL.glDisableClientState(GL.GL_VERTEX_ARRAY)
            GL.glDisableClientState(GL.GL_NORMAL_ARRAY)
        GL.glDisable(GL.GL_LIGHTING)
        GL.glDisable(GL.GL_DEPTH_TEST)  # the base frame's axes stay visible through the wrist
        if self.scene.base2ref is not None:
            GL.glLineWidth(3.0)
            GL.glBegin(GL.GL_LINES)
            origin = self.scene.base2ref[:3, 3]
            for axis, rgb in ((0, (1.0, 0.2, 0.2)), (1, (0.2, 1.0, 0.2)), (2, (0.3, 0.5, 1.0))):
                GL.glColor3f(*rgb)
                GL.glVertex3d(*origin)
                GL.glVertex3d(*(origin + AXIS_LENGTH_MM * self.scene.base2ref[:3, axis]))
            GL.glEnd()
        GL.glDisable(GL.GL_DEPTH_TEST)

    def resizeEvent(self, event: QResizeEvent) -> None:
        """Keep the overlay labels along the top and bottom edges."""
        super().resizeEvent(event)
        self.message_label.setGeometry(8, 4, self.width() - 16, 40)
        self.hint_label.setGeometry(8, self.height() - 22, self.width() - 16, 18)

    # mouse ------------------------------------------------------------------------
    def mousePressEvent(self, event: QMouseEvent) -> None:
        self._drag = (event.position().toPoint(), event.button())

    def mouseMoveEvent(self, event: QMouseEvent) -> None:
        if self._drag is None:
            return
        start, button = self._drag
        position = event.position().toPoint()
        dx, dy = position.x() - start.x(), position.y() - start.y()
        if button == Qt.MouseButton.LeftButton:
            self.camera.orbit(-dx * ORBIT_DEG_PER_PX, dy * ORBIT_DEG_PER_PX)
        else:
            self.camera.pan(dx, dy, self.height())
        self._drag = (position, button)
        self.update()

    def mouseReleaseEvent(self, _event: QMouseEvent) -> None:
        self._drag = None

    def mouseDoubleClickEvent(self, _event: QMouseEvent) -> None:
        self.reset_view()

    def wheelEvent(self, event: QWheelEvent) -> None:
        steps = event.angleDelta().y() / 120.0
        self.camera.zoom(ZOOM_PER_WHEEL_STEP**steps)
        self.update()
