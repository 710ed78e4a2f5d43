"""The undo history of one document, Qt-free: a list of steps (label, motion before, motion
after) with a position, and the position at which the document was last saved.

Events:
    changed()   a step was pushed, undone or redone, or the history was cleared or saved
"""

from __future__ import annotations

from dataclasses import dataclass

from app.core.document import Snapshot
from robot.events import Event

NEVER_CLEAN = -1


@dataclass(frozen=True)
class Step:
    label: str
    before: Snapshot
    after: Snapshot


class History:
    """Steps 0 .. index-1 are done; steps index .. are undone and can be redone."""

    def __init__(self, limit: int = 1000):
        self.limit = limit
        self.steps: list[Step] = []
        self.index = 0
        self._clean_index = 0
        self.changed = Event()

    def push(self, step: Step) -> None:
        del self.steps[self.index:]
        if self._clean_index > self.index:
            self._clean_index = NEVER_CLEAN  # the saved state was undone and is now unreachable
        self.steps.append(step)
        if len(self.steps) > self.limit:
            del self.steps[0]
            self._clean_index = NEVER_CLEAN if self._clean_index <= 0 else self._clean_index - 1
        self.index = len(self.steps)
        self.changed.emit()

    def undo(self) -> Step | None:
        """The step to undo (its ``before`` is to be restored), or None at the start."""
        if self.index == 0:
            return None
        self.index -= 1
        self.changed.emit()
        return self.steps[self.index]

    def redo(self) -> Step | None:
        if self.index >= len(self.steps):
            return None
        self.index += 1
        self.changed.emit()
        return self.steps[self.index - 1]

    @property
    def can_undo(self) -> bool:
        return self.index > 0

    @property
    def can_redo(self) -> bool:
        return self.index < len(self.steps)

    def undo_label(self) -> str:
        return self.steps[self.index - 1].label if self.can_undo else ""

    def redo_label(self) -> str:
        return self.steps[self.index].label if self.can_redo else ""

    def labels(self) -> list[str]:
        return [step.label for step in self.steps]

    @property
    def clean(self) -> bool:
        return self.index == self._clean_index

    def set_clean(self) -> None:
        self._clean_index = self.index
        self.changed.emit()

    def set_never_clean(self) -> None:
        """Recovered or imported work: unsaved until saved, whatever is undone."""
        self._clean_index = NEVER_CLEAN
        self.changed.emit()

    def clear(self) -> None:
        self.steps.clear()
        self.index = 0
        self._clean_index = 0
        self.changed.emit()
