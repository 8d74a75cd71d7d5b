"""Full garbage collections while the window is idle, not in the middle of an edit (issue 24, item 16).

Python's cyclic collector walks the whole heap in a full (generation 2) collection. In the window that took
24–87 ms (three in one run of `benchmarks/window_latency.py`, measured with `gc.callbacks`), and it comes
whenever an allocation tips the count: the one inside an edit held the UI thread 64 ms, when the edit's own
passes take a few each. The young generations cost 1–3 ms and stay with the interpreter; `IdleCollector`
takes the full collections and runs them from a timer of the UI thread once no input or edit has come for
`IDLE_S`, or, for one who never pauses, after `OVERDUE` times the interpreter's own interval.
"""

from __future__ import annotations

import functools
import gc
import sys
import time

from PySide6.QtCore import QEvent, QObject, QTimer
from PySide6.QtGui import QWindow
from PySide6.QtWidgets import QApplication

IDLE_S = 1.0
"""No input or edit for this long: a full collection may run."""
CHECK_MS = 250
OVERDUE = 10
"""A full collection runs anyway after this many times the young collections between two of the
interpreter's own (`gc.get_threshold()[2]`): garbage cycles never wait for good."""
NEVER = 1 << 30
"""A full-collection threshold the young collections never reach (the interpreter's full collections off)."""
ACTIVE = sys.version_info < (3, 14)
"""Python 3.14's collector is incremental (no whole-heap pause to move, and other thresholds): there the
collector leaves the interpreter alone."""

_ACTIVITY = frozenset({
    QEvent.Type.KeyPress, QEvent.Type.MouseButtonPress, QEvent.Type.MouseButtonRelease, QEvent.Type.MouseMove,
    QEvent.Type.Wheel, QEvent.Type.MouseButtonDblClick, QEvent.Type.ShortcutOverride,
})


class IdleCollector(QObject):
    """While it lives, the interpreter's full collections are its own: run when the app is idle."""

    def __init__(self, app: QApplication, idle_s: float = IDLE_S) -> None:
        super().__init__(app)
        self.idle_s = idle_s
        self._threshold = gc.get_threshold()
        self.interval = max(1, self._threshold[2])
        """Young (generation 1) collections between two full ones, as the interpreter had it."""
        self.collections = 0
        """Full collections this collector has run."""
        self._last_activity = time.monotonic()
        self._windows: set[QWindow] = set()
        self._timer = QTimer(self)
        self._timer.setInterval(CHECK_MS)
        self._timer.timeout.connect(self._check)
        if not ACTIVE:
            return
        gc.set_threshold(self._threshold[0], self._threshold[1], NEVER)
        self.destroyed.connect(functools.partial(gc.set_threshold, *self._threshold))  # never left off
        # The user's input reaches a top-level window (QWindow) before its widgets: a filter on each window
        # sees it, where one on the app would be a Python call for every event of every widget.
        self._watch_windows()
        app.focusWindowChanged.connect(self._watch)
        self._timer.start()

    def touch(self) -> None:
        """Something happened that the user waits on (an edit made without an input event: a test, a script)."""
        self._last_activity = time.monotonic()

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt's name
        if event.type() in _ACTIVITY:
            self._last_activity = time.monotonic()
        return False

    def close(self) -> None:
        """Give the full collections back to the interpreter (again: nothing)."""
        if not self._timer.isActive():
            return
        self._timer.stop()
        app = QApplication.instance()
        if app is not None:
            app.focusWindowChanged.disconnect(self._watch)
        for window in self._windows:
            try:
                window.removeEventFilter(self)
            except RuntimeError:  # its Qt object already deleted
                pass
        self._windows.clear()
        gc.set_threshold(*self._threshold)

    def _watch(self, window: QWindow | None) -> None:
        if window is not None and window not in self._windows:
            self._windows.add(window)
            window.installEventFilter(self)
            window.destroyed.connect(lambda *_args, w=window: self._windows.discard(w))

    def _watch_windows(self) -> None:
        app = QApplication.instance()
        if isinstance(app, QApplication):
            for window in app.topLevelWindows():  # a floating dock or a popup need not take the focus
                self._watch(window)

    def _check(self) -> None:
        self._watch_windows()
        due = gc.get_count()[2]  # young collections since the last full one
        idle = time.monotonic() - self._last_activity >= self.idle_s
        if (idle and due >= self.interval) or due >= OVERDUE * self.interval:
            gc.collect(2)
            self.collections += 1
