"""RobotView: the 3D robot drawn by MuJoCo's offscreen renderer into a QImage, whose faces the
user presses with the mouse (or fingers) to touch it.

Mouse: press on the robot = press that sensor (hold longer = press harder); drag elsewhere with
the left button = orbit; right or middle drag (or Shift+left) = pan; wheel = zoom.  On a
simulated robot, a part moved by a powered-off joint is dragged instead of touched: the hand
pulls it toward the mouse with a spring (``push`` / ``release`` handlers), like moving a limb of
the real robot by hand.
Camera presets come from the View menu (keys 0-5).
Renders on demand: only when the posture, the touch or the camera changes.  A frame is drawn on the
view's own drawing thread (``FrameDrawer``: MuJoCo's renderer, software GL here, takes tens of
milliseconds a frame), from what the GUI thread took for it (``FrameRequest``), so an Esc waits
for no frame; the view paints the last frame drawn meanwhile, and one frame is drawn at a time
(changes made while it is drawn go into the next).  The camera, picking and projecting stay with
``renderer`` on the GUI thread; the drawing thread has its own renderer and GL context.

Signals:
    camera_changed()   the camera moved (the window remembers it)
"""

from __future__ import annotations

import contextlib
import copy
import time
import weakref
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import NamedTuple

import numpy as np
from PySide6.QtCore import QEvent, QPointF, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QImage, QPainter
from PySide6.QtWidgets import QSizePolicy, QWidget

from sim.render import DEFAULT_CAMERA, Overlays, Pick, RobotRenderer
from widgets.models import Pushing, Shown

TOUCH_REFRESH_MS = 33
REFINE_MS = 200  # still this long after a change: the frame is drawn again, multisampled
LEGEND = [((64, 115, 217), "right side"), ((217, 89, 64), "left side"), ((255, 217, 13), "pressed"),
          ((242, 20, 13), "would collide")]
LEGEND_ROW_PX = 16
LEGEND_WIDTH_PX = 104
LEGEND_BACKGROUND = (255, 255, 255, 190)  # readable over a dark floor or sky of the robot's own scene
SPRING_N_PER_M = 60.0
MAX_PULL_N = 10.0


def legend_image(pixel_ratio: float) -> QImage:
    """The legend's panel: a swatch and a name per colour."""
    height = LEGEND_ROW_PX * len(LEGEND) + 3
    image = QImage(round(LEGEND_WIDTH_PX * pixel_ratio), round(height * pixel_ratio),
                   QImage.Format.Format_ARGB32_Premultiplied)
    image.setDevicePixelRatio(pixel_ratio)
    image.fill(QColor(*LEGEND_BACKGROUND))
    painter = QPainter(image)
    painter.setPen(QColor(40, 40, 40))
    for k, (rgb, text) in enumerate(LEGEND):
        top = 1 + k * LEGEND_ROW_PX
        painter.fillRect(4, top + 3, 10, 10, QColor(*rgb))
        painter.drawText(20, top + 12, text)
    painter.end()
    return image


class FrameRequest(NamedTuple):
    """What one frame shows, taken on the GUI thread: the drawing thread reads nothing else."""

    serial: int  # frames are shown in the order asked for: an older one arriving late is dropped
    width_px: int
    height_px: int
    pixel_ratio: float
    camera: dict  # RobotRenderer.camera_state()
    qpos: np.ndarray
    overlays: Overlays
    fast: bool


class Frame(NamedTuple):
    request: FrameRequest
    rgb: np.ndarray
    image: QImage
    seconds: float  # drawing it took


class FrameDrawer:
    """Draws frames on one thread of its own, with a renderer made and used on that thread only
    (a GL context is current on one thread), for a model copy of its own (making a renderer sets
    the model's offscreen size for a moment, which the GUI thread's picking renderer also does)."""

    def __init__(self, robot):
        self._robot = robot
        self._model = copy.copy(robot.mj_model)
        self._renderer: RobotRenderer | None = None
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="robot-view")
        self._pool.submit(self._warm_up)

    def _warm_up(self) -> None:
        """Make the renderer and its GL drawing at once, while the window is still being built: the
        first frame asked for then waits only for its own drawing (making the GL context leaves the
        GIL to the GUI thread meanwhile; a frame of each kind makes the contexts of both kinds)."""
        renderer = RobotRenderer(self._robot, 16, 16, mj_model=self._model)
        try:
            for fast in (False, True):
                renderer.render(self._model.qpos0, fast=fast)
        except Exception:  # no GL drawing here: closed now, and the first frame tries again and tells why
            renderer.close()
            raise
        self._renderer = renderer

    def submit(self, request: FrameRequest) -> Future:
        """Draw ``request`` after the frames asked for before it; the future's result is a Frame."""
        return self._pool.submit(self._draw, request)

    def _draw(self, request: FrameRequest) -> Frame:
        start = time.perf_counter()
        if self._renderer is None:  # its warm-up failed: the frame tells why
            self._renderer = RobotRenderer(self._robot, request.width_px, request.height_px, mj_model=self._model)
        renderer = self._renderer
        renderer.resize(request.width_px, request.height_px)
        renderer.set_camera_state(request.camera)
        rgb = renderer.render(request.qpos, request.overlays, fast=request.fast)
        height, width, _ = rgb.shape
        image = QImage(rgb.data, width, height, 3 * width, QImage.Format.Format_RGB888)
        image = image.convertToFormat(QImage.Format.Format_RGB32)  # painted without a conversion, and a copy
        image.setDevicePixelRatio(request.pixel_ratio)
        return Frame(request, rgb, image, time.perf_counter() - start)

    def close(self) -> None:
        """Free the renderer on its thread once the frames asked for are drawn; the thread ends."""
        self._pool.submit(self._close_renderer)
        self._pool.shutdown(wait=False)

    def _close_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


class RobotView(QWidget):
    camera_changed = Signal()
    _frame_drawn = Signal(object)  # the Future of a frame: from the drawing thread

    def __init__(self, state: Shown, robot: Pushing, clock: Callable[[], float] = time.monotonic, parent=None):
        super().__init__(parent)
        self.robot_session = robot
        self.state = state
        self.clock = clock
        self.setMinimumSize(240, 200)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        self.setMouseTracking(True)
        self.setAttribute(Qt.WidgetAttribute.WA_AcceptTouchEvents, True)
        self.renderer = RobotRenderer(state.robot, max(self.width(), 16), max(self.height(), 16))
        self.red_parts: frozenset[int] = frozenset()
        self.collisions = robot.collisions  # parts that would collide turn red
        self._image: QImage | None = None
        self._legend: QImage | None = None
        self._dirty = True
        self._frames = FrameDrawer(state.robot)
        weakref.finalize(self, self._frames.close).atexit = False  # at exit the drawing thread is ended for us
        self._serial = 0  # of the last frame asked for
        self._shown_serial = -1  # of the frame on show
        self._drawing: Future | None = None  # the frame being drawn for painting, if any
        self._frame_drawn.connect(self._on_frame_drawn, Qt.ConnectionType.QueuedConnection)
        self._drag_origin: QPointF | None = None
        self._drag_mode: str | None = None
        self._mouse_sensor: int | None = None
        self._touch_points: dict[int, int] = {}
        self._hover_part: int | None = None
        self._grab: tuple[int, np.ndarray, np.ndarray, np.ndarray] | None = None  # part, local, plane point, normal
        self.last_frame_s = 0.0
        self._refine = QTimer(self)  # progressive: fast frames while things move, a fine one when still
        self._refine.setSingleShot(True)
        self._refine.setInterval(REFINE_MS)
        self._refine.timeout.connect(self._draw_fine)
        self._fine = False
        self._following = False  # the camera follows a live robot or a recorded run
        self._refresh = QTimer(self)
        self._refresh.setInterval(TOUCH_REFRESH_MS)
        self._refresh.timeout.connect(self._on_refresh_tick)
        state.posture_changed.connect(self.schedule_redraw)
        state.touch_changed.connect(self._on_touch_changed)
        state.document_changed.connect(self.schedule_redraw)
        state.live_changed.connect(self._on_live_changed)

    # -- drawing -----------------------------------------------------------------------------

    def schedule_redraw(self) -> None:
        self._dirty = True
        self._fine = False  # the picture is not final: fast frames, then a multisampled one once still
        self._refine.start()
        self.update()

    def _draw_fine(self) -> None:
        if not self._fine:  # still since the last change: the multisampled frame
            self._dirty = True
            self.update()

    def qpos(self) -> np.ndarray:
        return self.state.display()[0]

    def _take_request(self, fast: bool) -> FrameRequest:
        """What the next frame shows, as things are now (the camera following a live robot)."""
        ratio = self.devicePixelRatioF()
        self.renderer.resize(int(self.width() * ratio), int(self.height() * ratio))
        qpos, velocity = self.state.display()
        if self.collisions is not None:
            self.red_parts = self.collisions.colliding_parts(self.state.robot.posture_from_qpos(qpos))
        self.red_parts |= self.state.document.would_collide  # what a running CPG was stopped short of
        following = self.state.live is not None or self.state.show_recording
        if following:
            self.renderer.follow(qpos[:2])  # keep a walking robot in view
        elif self._following:
            self.renderer.recentre()  # disconnected: back on the model, which stands at the origin
        self._following = following
        overlays = Overlays(
            intensities=self.state.touch_intensities(self.clock()),
            com_velocity=velocity,
            red_parts=self.red_parts,
            highlight_part=self._hover_part,
        )
        self._serial += 1
        self._dirty = False
        return FrameRequest(self._serial, self.renderer.width, self.renderer.height, ratio,
                            self.renderer.camera_state(), np.array(qpos, dtype=float), overlays, fast)

    def render_frame(self, fast: bool = False) -> np.ndarray:
        """Render the current state now, waiting for it; returns the RGB frame (also kept for
        painting).  ``fast``: without multisampling (the frames drawn while something changes)."""
        frame = self._frames.submit(self._take_request(fast)).result()
        self._show(frame)
        return frame.rgb

    def _show(self, frame: Frame) -> None:
        if frame.request.serial <= self._shown_serial:  # a later one is on show already
            return
        self._shown_serial = frame.request.serial
        self._image = frame.image
        self._fine = not frame.request.fast and not self._dirty
        self.last_frame_s = frame.seconds

    def _draw_later(self) -> None:
        """Ask the drawing thread for the frame now due; it is painted when it comes."""
        self._drawing = self._frames.submit(self._take_request(fast=self._refine.isActive()))
        self._drawing.add_done_callback(self._deliver)

    def _deliver(self, future: Future) -> None:
        """(on the drawing thread) Hand the frame to the GUI thread."""
        with contextlib.suppress(RuntimeError):  # the view was deleted meanwhile: nobody to show it to
            self._frame_drawn.emit(future)

    def _on_frame_drawn(self, future: Future) -> None:
        if future is self._drawing:
            self._drawing = None
        self._show(future.result())
        self.update()  # paints it, and asks for the next frame if things changed meanwhile

    def paintEvent(self, event) -> None:
        if self._image is None:
            self.render_frame(fast=self._refine.isActive())  # the first frame: nothing to paint before it
        elif self._dirty and self._drawing is None:
            self._draw_later()
        painter = QPainter(self)
        painter.drawImage(0, 0, self._image)
        self._draw_legend(painter)
        painter.end()

    def _draw_legend(self, painter: QPainter) -> None:
        """What the colours mean, in the view's lower left corner, on a light panel (drawn once
        for the screen's pixel ratio: laying out its text costs milliseconds every frame)."""
        ratio = self.devicePixelRatioF()
        if self._legend is None or self._legend.devicePixelRatio() != ratio:
            self._legend = legend_image(ratio)
        painter.drawImage(4, self.height() - 9 - LEGEND_ROW_PX * len(LEGEND), self._legend)

    def resizeEvent(self, event) -> None:
        self._dirty = True
        self._fine = False
        self._refine.start()
        super().resizeEvent(event)

    # -- camera ------------------------------------------------------------------------------

    def set_preset(self, name: str) -> None:
        self.renderer.set_preset(name)
        self._camera_moved()

    def reset_camera(self) -> None:
        self.set_preset(DEFAULT_CAMERA)

    def _camera_moved(self) -> None:
        self.schedule_redraw()
        self.camera_changed.emit()

    def wheelEvent(self, event) -> None:
        self.renderer.zoom(event.angleDelta().y() / 120.0)
        self._camera_moved()

    # -- picking and touch ------------------------------------------------------------------

    def pick(self, x: float, y: float) -> Pick | None:
        ratio = self.devicePixelRatioF()
        return self.renderer.pick(x * ratio, y * ratio, self.qpos())

    def sensor_at(self, x: float, y: float) -> int | None:
        """The sensor under widget point (x, y), or None."""
        hit = self.pick(x, y)
        if hit is None:
            return None
        part = self.state.robot.parts[hit.part]
        return self.state.robot.sensor_at(part.name, hit.face, hit.point_local)

    def mousePressEvent(self, event) -> None:
        pos = event.position()
        left = event.button() == Qt.MouseButton.LeftButton
        shift = bool(event.modifiers() & Qt.KeyboardModifier.ShiftModifier)
        if left and not shift and self._start_drag(pos.x(), pos.y()):
            return
        sensor = self.sensor_at(pos.x(), pos.y()) if left and not shift else None
        if sensor is not None:
            self._mouse_sensor = sensor
            self.state.press([sensor], self.clock())
            return
        self._drag_origin = pos
        self._drag_mode = "orbit" if left and not shift else "pan"

    def mouseMoveEvent(self, event) -> None:
        pos = event.position()
        if self._grab is not None:
            self._pull(pos.x(), pos.y())
            return
        if self._drag_origin is not None:
            dx, dy = pos.x() - self._drag_origin.x(), pos.y() - self._drag_origin.y()
            self._drag_origin = pos
            ratio = self.devicePixelRatioF()
            if self._drag_mode == "orbit":
                self.renderer.orbit(dx * ratio, dy * ratio)
            else:
                self.renderer.pan(dx * ratio, dy * ratio)
            self._camera_moved()
        elif event.buttons() == Qt.MouseButton.NoButton:
            hit = self.pick(pos.x(), pos.y())
            part = None if hit is None else hit.part
            if part != self._hover_part:
                self._hover_part = part
                self.schedule_redraw()

    def mouseReleaseEvent(self, event) -> None:
        if self._grab is not None:
            self._grab = None
            self.robot_session.release()
        if self._mouse_sensor is not None:
            self.state.release(self.clock(), [self._mouse_sensor])
            self._mouse_sensor = None
        self._drag_origin = None
        self._drag_mode = None

    # -- moving powered-off limbs by hand ---------------------------------------------------

    def _start_drag(self, x: float, y: float) -> bool:
        live = self.state.live
        if not self.robot_session.can("physics") or live is None or live.base_qpos is None \
                or live.powered.all():
            return False
        hit = self.pick(x, y)
        if hit is None:
            return False
        moving = self.state.robot.joints_moving_part[hit.part]
        if len(moving) == 0 or live.powered[moving].all():
            return False
        self._grab = (hit.part, hit.point_local, hit.point_world, self.renderer.forward_axis())
        self._pull(x, y)
        return True

    def _pull(self, x: float, y: float) -> None:
        """Spring force from the grabbed point toward the mouse, in the plane facing the camera."""
        part_index, local, plane_point, normal = self._grab
        ratio = self.devicePixelRatioF()
        eye, direction = self.renderer.ray(x * ratio, y * ratio)
        along = float(direction @ normal)
        if abs(along) < 1e-6:
            return
        target = eye + direction * float((plane_point - eye) @ normal) / along
        robot = self.state.robot
        part = robot.parts[part_index]
        xpos, xmat = robot.geom_poses(self.state.live.posture, self.qpos())
        current = xpos[part.geom_id] + xmat[part.geom_id] @ local
        force = SPRING_N_PER_M * (target - current)
        size = float(np.linalg.norm(force))
        if size > MAX_PULL_N:
            force *= MAX_PULL_N / size
        self.robot_session.push(part.name, current, force)

    def leaveEvent(self, event) -> None:
        if self._hover_part is not None:
            self._hover_part = None
            self.schedule_redraw()

    def event(self, event) -> bool:
        kind = event.type()
        if kind in (QEvent.Type.TouchBegin, QEvent.Type.TouchUpdate, QEvent.Type.TouchEnd):
            self._on_touch_points(event)
            event.accept()
            return True
        return super().event(event)

    def _on_touch_points(self, event) -> None:
        """Each finger presses its face at once: real multi-touch on a touch screen."""
        now = self.clock()
        for point in event.points():
            state = point.state()
            if state == point.State.Pressed:
                sensor = self.sensor_at(point.position().x(), point.position().y())
                if sensor is not None:
                    self._touch_points[point.id()] = sensor
                    self.state.press([sensor], now)
            elif state == point.State.Released and point.id() in self._touch_points:
                self.state.release(now, [self._touch_points.pop(point.id())])

    def _on_touch_changed(self) -> None:
        if self.state.touch.pressing:
            self._refresh.start()
        else:
            self._refresh.stop()
        self.schedule_redraw()

    def _on_refresh_tick(self) -> None:
        self.schedule_redraw()

    def _on_live_changed(self) -> None:
        if self._grab is not None:  # the limb moved: keep pulling toward the mouse
            cursor = self.mapFromGlobal(self.cursor().pos())
            self._pull(cursor.x(), cursor.y())
        self.schedule_redraw()
