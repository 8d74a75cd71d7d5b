"""An export written in a worker behind a progress box with Cancel (File ▸ Export Bid to Excel / as PDF).

The box counts the export's own steps (``progress(done, total)`` of `planner_gui.export.excel` and
`planner_gui.export.pdf`: one a scenario, then the pages, then the save) and names the step; Cancel raises
the export's flag, which it looks at between the steps, and the file is left as it was (the exports replace
it atomically, only once complete): issue 24, item 8.
"""

from __future__ import annotations

import threading
from typing import Callable

from PySide6.QtCore import QObject, Qt, Signal
from PySide6.QtWidgets import QProgressDialog, QWidget

from ..export.cancel import ExportCancelled
from .worker import emit_if_alive, failure_text, start_thread

CANCELLED = "\x00cancelled"
"""What `ExportJob.finished` carries when Cancel stopped the export (no reason a person would read)."""

Work = Callable[[Callable[[int, int], None], Callable[[], bool]], None]
"""The export: ``work(progress, cancelled)``, raising `ExportCancelled` once ``cancelled()`` is True."""


def step_words(done: int, total: int, scenarios: int, what: str) -> str:
    """The progress box's line for step ``done`` of ``total`` of an export of ``scenarios`` scenarios: the
    scenario being written, then the pages, then the save (the steps of the exports' ``progress``)."""
    if done < scenarios:
        return f"Writing the {what}… scenario {done + 1} of {scenarios}"
    if done < total - 1:
        return f"Writing the {what}… the summary and the comparison"
    return f"Saving the {what}…"


class ExportJob(QObject):
    """One export's worker thread and its progress box; ``finished`` carries "" (written), `CANCELLED` or
    the reason it failed, on the UI thread.  `start` runs it (connect to ``finished`` first)."""

    progressed = Signal(int, int)
    finished = Signal(str)

    def __init__(self, parent: QWidget, title: str, words: Callable[[int, int], str], work: Work,
                 thread_name: str) -> None:
        super().__init__(parent)
        self.cancel = threading.Event()
        self.box = QProgressDialog(words(0, 1), "Cancel", 0, 1, parent)
        self.box.setWindowTitle(title)
        self.box.setWindowModality(Qt.WindowModality.WindowModal)
        self.box.setMinimumDuration(300)
        self.box.setAutoReset(False)
        self.box.setAutoClose(False)
        self.box.canceled.connect(self._cancel_pressed)
        self._words = words
        self.progressed.connect(self._show_step)
        self.finished.connect(self._close_box)
        self.steps: list[tuple[int, int]] = []
        """Every step shown, in order (read by the tests)."""
        self.labels: list[str] = []
        """The box's line at each step."""

        def report(done: int, total: int) -> None:
            if self.cancel.is_set():
                raise ExportCancelled()  # between two steps, before the file is replaced
            emit_if_alive(self.progressed, done, total)

        def run() -> None:
            try:
                work(report, self.cancel.is_set)
            except ExportCancelled:
                outcome = CANCELLED
            except Exception as error:  # noqa: BLE001 - the worker must always report back
                outcome = failure_text(error)
            else:
                outcome = ""
            emit_if_alive(self.finished, outcome)

        self._run, self._thread_name = run, thread_name
        self.thread: threading.Thread | None = None

    def start(self) -> None:
        """Start the worker (once)."""
        assert self.thread is None
        self.thread = start_thread(self._run, self._thread_name)

    @property
    def running(self) -> bool:
        return self.thread is not None and self.thread.is_alive()

    def _cancel_pressed(self) -> None:
        self.cancel.set()  # the box hides itself; the worker stops at its next step

    def _show_step(self, done: int, total: int) -> None:
        if self.cancel.is_set():  # a step queued before Cancel: the hidden box must not show again
            return
        self.steps.append((done, total))
        self.labels.append(self._words(done, total))
        self.box.setLabelText(self.labels[-1])
        self.box.setMaximum(max(total, 1))
        # Last: a modal box's setValue runs the event loop, which may show the next steps first.
        self.box.setValue(min(done, total))

    def _close_box(self, _outcome: str) -> None:
        self.box.reset()
        self.box.hide()
        self.box.deleteLater()
