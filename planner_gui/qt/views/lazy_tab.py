"""A tab that draws nothing while hidden (issue 24, item 16): what changes meanwhile is marked, and drawn
when the tab is shown (`catch_up`, from its `showEvent` and from the window when the tab becomes current)."""

from __future__ import annotations

from PySide6.QtWidgets import QWidget


class LazyTab(QWidget):
    """Subclasses draw in `catch_up` what changed while they were hidden."""

    def shown(self) -> bool:
        """The tab is on screen, or will be when its window is shown (the current tab of a dock not closed)."""
        return self.isVisibleTo(self.window())

    def showEvent(self, event) -> None:  # noqa: N802
        super().showEvent(event)
        self.catch_up()

    def catch_up(self) -> None:
        """Draw what was marked while the tab was hidden (nothing when it is not shown)."""
        raise NotImplementedError
