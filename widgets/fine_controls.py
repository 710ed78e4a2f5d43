"""Controls precise enough to show a meaning: a slider that moves ten times finer while Shift is
held (the arrow keys step 0.1°, Page Up/Down 1°), and number boxes (joint angles, playback speed)
that take Return for themselves (applying the typed value) but let letter shortcuts (T: teach)
through."""

from __future__ import annotations

from PySide6.QtCore import QEvent, Qt
from PySide6.QtWidgets import QDoubleSpinBox, QSlider, QStyle

FINE_FACTOR = 10


class FineSlider(QSlider):
    """A horizontal QSlider: a drag with Shift held moves the value FINE_FACTOR times slower."""

    def __init__(self, parent=None):
        super().__init__(Qt.Orientation.Horizontal, parent)
        self._fine_origin: tuple[float, int] | None = None  # (x of the pointer, value) when Shift went down

    def _value_per_pixel(self) -> float:
        span = self.width() - self.style().pixelMetric(QStyle.PixelMetric.PM_SliderLength, None, self)
        return (self.maximum() - self.minimum()) / max(span, 1)

    def mouseMoveEvent(self, event) -> None:
        if self.isSliderDown() and event.modifiers() & Qt.KeyboardModifier.ShiftModifier:
            x = event.position().x()
            if self._fine_origin is None:
                self._fine_origin = (x, self.sliderPosition())
            start_x, start_value = self._fine_origin
            value = round(start_value + (x - start_x) * self._value_per_pixel() / FINE_FACTOR)
            self.setSliderPosition(max(self.minimum(), min(self.maximum(), value)))
            event.accept()
            return
        if self._fine_origin is not None:  # Shift let go: carry on coarse from here
            self._fine_origin = None
        super().mouseMoveEvent(event)

    def mouseReleaseEvent(self, event) -> None:
        self._fine_origin = None
        super().mouseReleaseEvent(event)


class NumberBox(QDoubleSpinBox):
    """A number box whose Return applies the typed value (the window's Return shortcut, "apply the
    touch", does not take it) and whose letters stay the window's shortcuts (T, K, M, …)."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setKeyboardTracking(False)

    def event(self, event) -> bool:
        if event.type() == QEvent.Type.ShortcutOverride:
            key = event.key()
            if key in (Qt.Key.Key_Return, Qt.Key.Key_Enter):
                event.accept()  # ours: apply the value, not "apply the touch"
                return True
            if Qt.Key.Key_A <= key <= Qt.Key.Key_Z and not event.modifiers() & ~Qt.KeyboardModifier.ShiftModifier:
                event.ignore()  # not a number: the window's shortcut (T, K, M, …)
                return False
        return super().event(event)


class AngleSpinBox(NumberBox):
    """A joint angle in degrees with one decimal."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setDecimals(1)
        self.setSingleStep(0.1)
        self.setSuffix(" °")
