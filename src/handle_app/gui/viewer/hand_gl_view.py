"""The OpenGL 3D view of one frame set's hand (thesis figure 5.13).

Joints as spheres of the subject's joint diameters (one colour per joint, the
application's :class:`~handle_app.gui.colors.Palette`), bones as cylinders, the palm
as a translucent surface through RU, the thumb's CMC and the MCPs, the base frame's
axes, and the raw marker cloud (labelled and unassigned) as a toggle. A legend in
the corner shows the reference frame's axes (camera 2: x right, y down, z forward)
as the view turns them, and names the base frame's axis colours.
Legacy fixed-function OpenGL (compatibility profile), rendered offscreen
(:mod:`~handle_app.gui.viewer.offscreen_gl`) and painted as a picture, so the
window stays a raster window. A frame change places every joint and bone on the
CPU into one batch (:class:`~handle_app.gui.viewer.gl_meshes.MeshBatch`), uploaded
once and drawn with one call; the picture is re-rendered only when the scene, the
view or the size changed. Left drag orbits, right or middle drag pans, the wheel
zooms, a double click resets the view; the view is kept while scrubbing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
from PySide6.QtCore import QPoint, QPointF, QSize, Qt
from PySide6.QtGui import (
    QColor,
    QFont,
    QImage,
    QMouseEvent,
    QPainter,
    QPaintEvent,
    QPen,
    QPixmap,
    QResizeEvent,
    QStaticText,
    QWheelEvent,
)
from PySide6.QtWidgets import QLabel, QWidget

from handle_app.core.hand.hand_figure import HandFigure, hand_figure
from handle_app.core.session import HandConfiguration, HandDimensions
from handle_app.gui.colors import BONE_RGB, UNASSIGNED_RGB, Palette
from handle_app.gui.session_model import SessionModel
from handle_app.gui.viewer.gl_meshes import (
    Mesh,
    MeshBatch,
    place_instances,
    segment_transforms,
    sphere_transforms,
    unit_cylinder,
    unit_sphere,
)
from handle_app.gui.viewer.offscreen_gl import OffscreenGL
from handle_app.gui.viewer.opengl import GL, GLError, raise_gl_error
from handle_app.gui.viewer.orbit_camera import OrbitCamera

AXIS_LENGTH_MM = 60.0
AXIS_RGB = ((1.0, 0.2, 0.2), (0.2, 1.0, 0.2), (0.3, 0.5, 1.0))
"""x, y, z: the base frame's axes and the legend's."""
PALM_RGBA = (0.96, 0.78, 0.62, 0.30)
LEGEND_LENGTH_PX = 28.0
VIEW_MARGIN = 1.6
BACKGROUND = (0.13, 0.14, 0.16, 1.0)
ORBIT_DEG_PER_PX = 0.4
ZOOM_PER_WHEEL_STEP = 0.9
SPHERE_SLICES, SPHERE_STACKS = 16, 10
"""A joint is 10-25 px on screen: finer spheres look no different and cost triangles."""
CYLINDER_SLICES = 12
LIGHT_POSITION = (0.3, 0.5, 1.0, 0.0)
"""In eye space (set with an identity model-view): a headlight."""
LIGHT_DIFFUSE = (0.85, 0.85, 0.85, 1.0)
LIGHT_AMBIENT = (0.25, 0.25, 0.25, 1.0)
FLIP_Y = np.diag([1.0, -1.0, 1.0, 1.0])
"""Drawn upside down: the framebuffer's first row (OpenGL's bottom) is the picture's top, so the
read-back is a picture as it is, with no mirroring."""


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
    frame: int | None = None
    palm: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    """(P, 3) the palm's outline (a fan from its first point)."""


def scene_of(
    figure: HandFigure,
    *,
    marker_diameter: float,
    wrist_marker_diameter: float,
    frame: int | None = None,
    palette: Palette | None = None,
) -> HandScene:
    """The instances of frame set ``frame``'s ``figure``: joints, bones, markers (sized by the marker
    diameters), coloured by ``palette``."""
    palette = palette or Palette()
    joints = sphere_transforms(figure.joints, figure.joint_radii)
    spheres = tuple(
        Instance(t, palette.joint(f, n))
        for t, f, n in zip(joints, figure.joint_fingers, figure.joint_names, strict=True)
    )
    bones = figure.bones.reshape(-1, 2)
    segments = segment_transforms(figure.joints[bones[:, 0]], figure.joints[bones[:, 1]], figure.bone_radii)
    cylinders = tuple(Instance(t, BONE_RGB) for t in segments)
    wrist_radius, marker_radius = wrist_marker_diameter / 2.0, marker_diameter / 2.0
    labelled = sphere_transforms(
        figure.markers, [wrist_radius if f == "wrist" else marker_radius for f in figure.marker_fingers]
    )
    markers = [Instance(t, palette.finger(f)) for t, f in zip(labelled, figure.marker_fingers, strict=True)]
    unassigned = sphere_transforms(figure.unassigned, np.full(len(figure.unassigned), marker_radius))
    markers += [Instance(t, UNASSIGNED_RGB) for t in unassigned]
    return HandScene(spheres, cylinders, tuple(markers), figure.base2ref, frame, figure.palm)


def _placed(mesh: Mesh, instances: tuple[Instance, ...]) -> MeshBatch:
    if not instances:
        return MeshBatch.empty()
    transforms = np.stack([i.transform for i in instances])
    colors = np.array([i.color for i in instances], dtype=np.float32)
    return place_instances(mesh, transforms, colors)


def hand_batch(scene: HandScene) -> MeshBatch:
    """The scene's joints and bones as one batch."""
    sphere, cylinder = _unit_meshes()
    return MeshBatch.concatenate([_placed(sphere, scene.spheres), _placed(cylinder, scene.cylinders)])


def marker_batch(scene: HandScene) -> MeshBatch:
    """The scene's marker cloud as one batch."""
    return _placed(_unit_meshes()[0], scene.marker_spheres)


_MESHES: tuple[Mesh, Mesh] | None = None


def _unit_meshes() -> tuple[Mesh, Mesh]:
    global _MESHES  # noqa: PLW0603 (made once: every view shares the two unit meshes)
    if _MESHES is None:
        _MESHES = (
            unit_sphere(slices=SPHERE_SLICES, stacks=SPHERE_STACKS),
            unit_cylinder(slices=CYLINDER_SLICES),
        )
    return _MESHES


class _GpuBatch:
    """A :class:`MeshBatch` in three vertex buffers (positions, normals, colours) and an index buffer."""

    def __init__(self) -> None:
        self.count = 0
        self.buffers = tuple(int(b) for b in GL.glGenBuffers(4))

    def upload(self, batch: MeshBatch) -> None:
        self.count = len(batch.indices)
        targets = (GL.GL_ARRAY_BUFFER,) * 3 + (GL.GL_ELEMENT_ARRAY_BUFFER,)
        arrays = (batch.vertices, batch.normals, batch.colors, batch.indices)
        for buffer, target, data in zip(self.buffers, targets, arrays, strict=True):
            GL.glBindBuffer(target, buffer)
            GL.glBufferData(
                target,
                max(data.nbytes, 12),
                np.ascontiguousarray(data) if data.size else None,
                GL.GL_DYNAMIC_DRAW,
            )
            GL.glBindBuffer(target, 0)

    def draw(self) -> None:
        if self.count == 0:
            return
        vertex, normal, color, index = self.buffers
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vertex)
        GL.glVertexPointer(3, GL.GL_FLOAT, 0, None)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, normal)
        GL.glNormalPointer(GL.GL_FLOAT, 0, None)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, color)
        GL.glColorPointer(3, GL.GL_FLOAT, 0, None)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, index)
        GL.glDrawElements(GL.GL_TRIANGLES, self.count, GL.GL_UNSIGNED_INT, None)
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, 0)


def _read_picture(width: int, height: int) -> QImage:
    """The current framebuffer (drawn with :data:`FLIP_Y`) as a ``Format_RGB32`` picture.

    Read as RGBA (the software renderer's own order: reading BGRA cost it 0.6 ms a
    picture) and swizzled into the picture's pixels by OpenCV.
    """
    rgba = np.empty((height, width, 4), np.uint8)
    GL.glReadPixels(0, 0, width, height, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE, rgba.data)
    picture = QImage(width, height, QImage.Format.Format_RGB32)
    bgra = np.frombuffer(picture.bits(), np.uint8).reshape(height, width, 4)  # 0xffRRGGBB little-endian
    cv2.cvtColor(rgba, cv2.COLOR_RGBA2BGRA, dst=bgra)
    return picture


LEGEND_TEXT = "axes: camera 2 (reference) · thick lines: base frame (x red, y green, z blue)"
HINT = "drag: orbit · right drag: pan · wheel: zoom · double click: reset"


def _overlay_label(parent: QWidget, style: str) -> QLabel:
    label = QLabel(parent)
    label.setStyleSheet(f"background: transparent; {style}")
    label.setWordWrap(True)
    label.setAttribute(Qt.WidgetAttribute.WA_TransparentForMouseEvents)
    return label


class HandGLView(QWidget):
    """The 3D hand of the model's current frame set.

    ``painted_frame`` is the frame set of the scene the last paint showed.
    """

    def __init__(self, model: SessionModel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.model = model
        self.camera = OrbitCamera()
        self.show_markers = False
        self.joint_palette = Palette.of_session(model.session)
        self.scene = HandScene()
        self.message = ""
        self.gl_error: str | None = None
        self.painted_frame: int | None = None
        self.renders = 0
        """Pictures rendered so far (a repaint without a change reuses the last one)."""
        self._gl: OffscreenGL | None = None
        self._hand: _GpuBatch | None = None
        self._markers: _GpuBatch | None = None
        self._scene_version = 0
        self._uploaded = {"hand": -1, "markers": -1}  # scene version in each buffer
        self._picture: QImage | None = None
        self._picture_key: tuple[object, ...] | None = None
        self._ahead_key: tuple[object, ...] | None = None
        """The key of the scene drawn ahead into the framebuffer, not read back yet."""
        self._drag: tuple[QPoint, Qt.MouseButton] | None = None
        self._view_set = False
        self._legend: tuple[tuple[int, str], QStaticText] | None = None
        self._legend_picture: tuple[tuple[object, ...], QPointF, QPixmap] | None = None
        self.setMinimumSize(240, 200)
        self.setAttribute(Qt.WidgetAttribute.WA_OpaquePaintEvent)
        self.setFocusPolicy(Qt.FocusPolicy.ClickFocus)  # unhandled keys reach the viewer tab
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
        self.joint_palette = Palette.of_session(self.model.session)
        self.refresh()

    def refresh(self) -> None:
        """Rebuild the scene of the current frame set (placed and uploaded at the next render)."""
        state = self.model.output()
        session = self.model.session
        if state.config is None or session is None:
            self.show_configuration(None, None, frame=self.model.current_frame, message=state.problem or "")
        else:
            self.show_configuration(state.config, session.calibration.hand_dimensions, frame=state.frame)

    def show_configuration(
        self,
        config: HandConfiguration | None,
        dims: HandDimensions | None,
        *,
        frame: int | None,
        message: str = "",
        palette: Palette | None = None,
    ) -> None:
        """Draw ``config`` (a hand of ``dims``), or nothing with ``message`` where it is None
        (:meth:`refresh` shows the model's frame set; the live hand shows its own). Colours
        from ``palette`` (default: the model's session's)."""
        if config is None or dims is None:
            self.scene = HandScene(frame=frame)
            self.message = message
        else:
            figure = hand_figure(config, dims)
            markers = dims.markers
            self.scene = scene_of(
                figure,
                marker_diameter=markers.finger_diameter if markers else 6.0,
                wrist_marker_diameter=markers.wrist_diameter if markers else 15.0,
                frame=frame,
                palette=palette or self.joint_palette,
            )
            self.message = "" if figure.complete else "degraded: drawn as far as reconstructed"
            if figure.empty:
                self.message = f"frame set {frame}: no hand was reconstructed"
            if not self._view_set and (centre := figure.centre()) is not None:
                self.reset_view(centre)
        self._scene_version += 1
        self.message_label.setText(self.gl_error or self.message)
        self._draw_ahead()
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

    # rendering -------------------------------------------------------------------
    def _device_size(self) -> QSize:
        ratio = self.devicePixelRatioF()
        return QSize(max(1, round(self.width() * ratio)), max(1, round(self.height() * ratio)))

    def _key(self) -> tuple[object, ...]:
        c = self.camera
        view = (c.azimuth, c.elevation, c.distance, c.fov_y, *(float(v) for v in c.target))
        return (self._scene_version, self.show_markers, view, self._device_size().toTuple())

    def _opengl(self) -> OffscreenGL | None:
        if self._gl is None and self.gl_error is None:
            self._gl = OffscreenGL()
            if self._gl.error is None:
                try:
                    self._gl.run(self._make_buffers)
                except (GLError, ValueError) as exc:  # a driver without vertex buffers
                    self._gl.error = f"OpenGL cannot draw here: {exc}"
            if self._gl.error is not None:
                self.gl_error = self._gl.error
                self.message_label.setText(self.gl_error)
        return self._gl if self.gl_error is None else None

    def _make_buffers(self) -> None:
        """The vertex buffers, and the state every picture draws with (the context is this view's
        alone: set once, not per picture)."""
        self._hand, self._markers = _GpuBatch(), _GpuBatch()
        GL.glClearColor(*BACKGROUND)
        GL.glMatrixMode(GL.GL_MODELVIEW)
        GL.glLoadIdentity()
        GL.glLightfv(GL.GL_LIGHT0, GL.GL_POSITION, LIGHT_POSITION)
        GL.glLightfv(GL.GL_LIGHT0, GL.GL_DIFFUSE, LIGHT_DIFFUSE)
        GL.glLightfv(GL.GL_LIGHT0, GL.GL_AMBIENT, LIGHT_AMBIENT)
        GL.glEnable(GL.GL_LIGHT0)
        GL.glEnable(GL.GL_NORMALIZE)  # placed normals are not unit length
        GL.glEnable(GL.GL_COLOR_MATERIAL)
        GL.glColorMaterial(GL.GL_FRONT_AND_BACK, GL.GL_AMBIENT_AND_DIFFUSE)
        GL.glLineWidth(3.0)
        raise_gl_error("setting up the 3D view")

    def picture(self) -> QImage | None:
        """The picture of the current scene and view (rendered if anything changed), or None
        without OpenGL."""
        key = self._key()
        if self._picture is not None and key == self._picture_key:
            return self._picture
        gl = self._opengl()
        if gl is None:
            return None
        size = self._device_size()
        ahead, self._ahead_key = self._ahead_key == key, None
        try:
            picture = gl.read(size, lambda: self._read_back(size)) if ahead else None
            if picture is None:
                picture = gl.render(size, lambda: self._draw(size))
        except GLError as exc:
            self.gl_error = f"OpenGL cannot draw here: {exc}"
            self.message_label.setText(self.gl_error)
            return None
        if picture is None:
            self.gl_error = gl.error
            self.message_label.setText(self.gl_error or "")
            return None
        picture.setDevicePixelRatio(self.devicePixelRatioF())
        self._picture, self._picture_key = picture, key
        self.renders += 1
        return picture

    def _draw_ahead(self) -> None:
        """Draw the new scene now, in the frame change, and read it back when painting: the
        software renderer rasterises on its threads while the GUI thread paints the other views."""
        if not self.isVisible():
            return
        key = self._key()
        if key in (self._picture_key, self._ahead_key):
            return
        gl = self._opengl()
        if gl is None:
            return
        size = self._device_size()
        try:
            if gl.draw_ahead(size, lambda: self._draw_scene(size)):
                self._ahead_key = key
        except GLError as exc:
            self.gl_error = f"OpenGL cannot draw here: {exc}"
            self.message_label.setText(self.gl_error)

    def grabFramebuffer(self) -> QImage:
        """A copy of the current picture (a null image without OpenGL)."""
        picture = self.picture()
        return picture.copy() if picture is not None else QImage()

    def paintEvent(self, _event: QPaintEvent) -> None:
        picture = self.picture()
        painter = QPainter(self)
        if picture is None:
            painter.fillRect(self.rect(), QColor.fromRgbF(*BACKGROUND))
        else:
            painter.drawImage(QPointF(0, 0), picture)
        self._paint_legend(painter)
        painter.end()
        self.painted_frame = self.scene.frame

    def _paint_legend(self, painter: QPainter) -> None:
        """The reference frame's axes as the view turns them, and what the colours mean (drawn
        once per view direction and size: scrubbing turns nothing)."""
        c = self.camera
        ratio = self.devicePixelRatioF()
        width = max(self.width() - 16, 1)
        key = (c.azimuth, c.elevation, width, self.hint_label.y(), painter.font().key(), ratio)
        if self._legend_picture is None or self._legend_picture[0] != key:
            legend = self._legend_text(width, painter.font())
            text_top = self.hint_label.y() - 2 - legend.size().height()  # wrapped above the hint
            top = max(0, math.floor(text_top - 8.0 - 2 * LEGEND_LENGTH_PX - 8.0))
            bottom = self.hint_label.y()
            pixmap = QPixmap(round(self.width() * ratio), max(1, round((bottom - top) * ratio)))
            pixmap.setDevicePixelRatio(ratio)
            pixmap.fill(Qt.GlobalColor.transparent)
            legend_painter = QPainter(pixmap)
            legend_painter.setFont(painter.font())
            legend_painter.translate(0, -top)
            self._draw_legend(legend_painter, legend, text_top)
            legend_painter.end()
            self._legend_picture = (key, QPointF(0, top), pixmap)
        _key, corner, pixmap = self._legend_picture
        painter.drawPixmap(corner, pixmap)

    def _draw_legend(self, painter: QPainter, legend: QStaticText, text_top: float) -> None:
        rotation = self.camera.ref2view()[:3, :3]  # (3, 3) ref axes in view coordinates (y up)
        origin = QPointF(16.0 + LEGEND_LENGTH_PX, text_top - 8.0 - LEGEND_LENGTH_PX)
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        order = np.argsort(rotation[2])  # far axes first
        for axis in order:
            x, y = rotation[0, axis], rotation[1, axis]
            tip = QPointF(origin.x() + LEGEND_LENGTH_PX * x, origin.y() - LEGEND_LENGTH_PX * y)
            color = QColor.fromRgbF(*AXIS_RGB[axis])
            painter.setPen(QPen(color, 2.0))
            painter.drawLine(origin, tip)
            painter.drawText(QPointF(tip.x() + 3 * x - 3, tip.y() - 3 * y + 4), "xyz"[axis])
        painter.setPen(QColor(170, 170, 170))
        painter.drawStaticText(QPointF(8, text_top), legend)

    def _legend_text(self, width: int, font: QFont) -> QStaticText:
        """:data:`LEGEND_TEXT` wrapped to ``width`` (laid out once per width, not on every paint)."""
        if self._legend is None or self._legend[0] != (width, font.key()):
            text = QStaticText(LEGEND_TEXT)
            text.setTextFormat(Qt.TextFormat.PlainText)
            text.setTextWidth(width)
            text.prepare(font=font)
            self._legend = ((width, font.key()), text)
        return self._legend[1]

    def _draw(self, size: QSize) -> QImage:
        """Draw the scene into the current framebuffer of ``size`` and read it back."""
        self._draw_scene(size)
        return self._read_back(size)

    def _read_back(self, size: QSize) -> QImage:
        picture = _read_picture(size.width(), size.height())
        raise_gl_error(f"reading frame set {self.scene.frame}'s picture back")
        return picture

    def _draw_scene(self, size: QSize) -> None:
        """Draw the scene into the current framebuffer of ``size``."""
        hand, markers = self._hand, self._markers
        assert hand is not None and markers is not None
        version = self._scene_version
        if self._uploaded["hand"] != version:
            hand.upload(hand_batch(self.scene))
            self._uploaded["hand"] = version
        if self.show_markers and self._uploaded["markers"] != version:
            markers.upload(marker_batch(self.scene))
            self._uploaded["markers"] = version
        width, height = size.width(), size.height()
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        GL.glViewport(0, 0, width, height)
        GL.glMatrixMode(GL.GL_PROJECTION)
        projection = FLIP_Y @ self.camera.projection(width / max(height, 1))
        GL.glLoadMatrixd(np.ascontiguousarray(projection.T).data)
        GL.glMatrixMode(GL.GL_MODELVIEW)
        GL.glLoadMatrixd(np.ascontiguousarray(self.camera.ref2view().T).data)
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glEnable(GL.GL_LIGHTING)
        GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
        GL.glEnableClientState(GL.GL_NORMAL_ARRAY)
        GL.glEnableClientState(GL.GL_COLOR_ARRAY)
        try:
            hand.draw()
            if self.show_markers:
                markers.draw()
        finally:
            GL.glDisableClientState(GL.GL_VERTEX_ARRAY)
            GL.glDisableClientState(GL.GL_NORMAL_ARRAY)
            GL.glDisableClientState(GL.GL_COLOR_ARRAY)
        GL.glDisable(GL.GL_LIGHTING)
        GL.glDisable(GL.GL_DEPTH_TEST)  # the palm and the base frame's axes show through the bones
        self._draw_palm()
        if self.scene.base2ref is not None:
            GL.glBegin(GL.GL_LINES)
            origin = self.scene.base2ref[:3, 3]
            for axis, rgb in enumerate(AXIS_RGB):
                GL.glColor3f(*rgb)
                GL.glVertex3d(*origin.tolist())
                GL.glVertex3d(*(origin + AXIS_LENGTH_MM * self.scene.base2ref[:3, axis]).tolist())
            GL.glEnd()
        raise_gl_error(f"drawing frame set {self.scene.frame}")

    def _draw_palm(self) -> None:
        """The palm: a translucent fan over its outline, over the metacarpals that lie in it."""
        palm = self.scene.palm
        if len(palm) < 3:
            return
        GL.glEnable(GL.GL_BLEND)
        # colour blended, alpha kept at 1: the picture stays opaque (a translucent pixel whose colour
        # exceeds its alpha is no valid premultiplied colour, and Qt's painting wrapped it to cyan)
        GL.glBlendFuncSeparate(GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA, GL.GL_ZERO, GL.GL_ONE)
        GL.glColor4f(*PALM_RGBA)
        GL.glBegin(GL.GL_TRIANGLE_FAN)
        for point in palm.tolist():
            GL.glVertex3d(*point)
        GL.glEnd()
        GL.glDisable(GL.GL_BLEND)

    def resizeEvent(self, event: QResizeEvent) -> None:
        """Keep the overlay labels along the top and bottom edges."""
        super().resizeEvent(event)
        self.message_label.setGeometry(8, 4, self.width() - 16, 40)
        width = max(self.width() - 16, 1)
        hint_height = self.hint_label.heightForWidth(width)  # wrapped where the view is narrow
        self.hint_label.setGeometry(8, self.height() - hint_height - 4, width, hint_height)
        self.update()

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
