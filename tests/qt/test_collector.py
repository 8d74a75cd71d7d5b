"""Full garbage collections at idle moments (`qt.collector`, issue 24 item 16): one inside an edit held the
UI thread 64 ms."""

from __future__ import annotations

import gc
import time
import weakref

import pytest

import planner_gui.qt  # noqa: F401  (PySide6 before pyqtgraph)
from PySide6.QtCore import QEvent, Qt
from PySide6.QtGui import QKeyEvent
from PySide6.QtWidgets import QApplication, QLineEdit

from planner_gui.qt import collector as collector_module
from planner_gui.qt.collector import IdleCollector

pytestmark = [pytest.mark.qt,
              pytest.mark.skipif(not collector_module.ACTIVE, reason="Python 3.14's incremental collector")]


class Cycle:
    def __init__(self) -> None:
        self.me = self


@pytest.fixture
def full_collections():
    """The full collections that run while a test does (generation 2, whoever runs them)."""
    seen: list[float] = []

    def note(phase: str, info: dict) -> None:
        if phase == "stop" and info["generation"] == 2:
            seen.append(time.monotonic())

    gc.callbacks.append(note)
    yield seen
    gc.callbacks.remove(note)


def _young_collections(collector: IdleCollector, count: int, activity) -> tuple[weakref.ref, float, list]:
    """Make cyclic garbage until ``count`` young collections have run since the last full one, ``activity()``
    between; a weak reference to a cycle of the old generation that became garbage first (only a full
    collection frees it), when the garbage began (after this helper's own full collection), and what it kept."""
    first = Cycle()
    gc.collect()  # it survives: the old generation
    ref = weakref.ref(first)
    del first
    began = time.monotonic()
    kept = []  # what an edit leaves alive (new results, the views' items): the interpreter's full collections
    while gc.get_count()[2] < count:  # wait for a quarter of the heap to be new (Python 3.8+)
        for i in range(1_000):
            cycle = Cycle()
            if i % 4 == 0:
                kept.append(cycle)
        activity()
    return ref, began, kept


def test_no_full_collection_while_the_user_works_and_one_once_idle(qtbot, full_collections):
    collector = IdleCollector(QApplication.instance(), idle_s=0.3)
    try:
        ref, began, _kept = _young_collections(collector, 3 * collector.interval, collector.touch)
        busy_until = time.monotonic()
        # The interpreter alone had run a full collection every `interval` young ones: three by now.
        assert [t for t in full_collections if began < t <= busy_until] == []
        assert ref() is not None  # garbage, not yet collected
        qtbot.waitUntil(lambda: collector.collections >= 1, timeout=5_000)
        ours = [t for t in full_collections if t > began]
        assert ours and ours[0] >= busy_until + 0.3 - 0.05  # after the idle time
        assert ref() is None and gc.get_count()[2] < collector.interval
    finally:
        collector.close()


def test_input_to_a_window_counts_as_work_and_a_widgets_own_events_cost_nothing(qtbot):
    """The user's input reaches a top-level window before its widgets: the collector watches each window as
    it takes the focus (one shown after the collector too), not every event of every widget."""
    from PySide6.QtTest import QTest

    collector = IdleCollector(QApplication.instance(), idle_s=0.3)
    editor = QLineEdit()
    qtbot.addWidget(editor)
    try:
        editor.show()
        editor.activateWindow()
        qtbot.waitUntil(lambda: editor.windowHandle() in collector._windows, timeout=5_000)
        window = editor.windowHandle()
        collector._last_activity = time.monotonic() - 10.0
        QApplication.sendEvent(editor, QKeyEvent(QEvent.Type.KeyPress, Qt.Key.Key_B,
                                                 Qt.KeyboardModifier.NoModifier, "b"))
        assert time.monotonic() - collector._last_activity > 5.0  # straight to the widget: not watched
        QTest.keyClick(window, Qt.Key.Key_A)  # as the window system delivers a key press
        assert editor.text() == "ba"
        assert time.monotonic() - collector._last_activity < 1.0
    finally:
        collector.close()
    collector._last_activity = time.monotonic() - 10.0
    QTest.keyClick(window, Qt.Key.Key_C)  # closed: no longer watched
    assert time.monotonic() - collector._last_activity > 5.0


def test_a_user_who_never_pauses_still_gets_the_garbage_collected(qtbot, full_collections, monkeypatch):
    monkeypatch.setattr(collector_module, "OVERDUE", 2)
    collector = IdleCollector(QApplication.instance(), idle_s=60.0)
    try:
        ref, _began, _kept = _young_collections(collector, 2 * collector.interval, collector.touch)
        collector.touch()
        qtbot.waitUntil(lambda: collector.collections >= 1, timeout=5_000)
        assert ref() is None
    finally:
        collector.close()


def test_a_collector_deleted_unclosed_gives_them_back_too(qtbot):
    before = gc.get_threshold()
    collector = IdleCollector(QApplication.instance())
    assert gc.get_threshold()[2] == collector_module.NEVER
    with qtbot.waitSignal(collector.destroyed, timeout=5_000):
        collector.deleteLater()
    assert gc.get_threshold() == before


def test_closing_gives_the_full_collections_back_to_the_interpreter():
    before = gc.get_threshold()
    collector = IdleCollector(QApplication.instance())
    assert gc.get_threshold()[2] == collector_module.NEVER
    collector.close()
    assert gc.get_threshold() == before
    collector.close()  # again: nothing
    assert gc.get_threshold() == before
