"""Evaluate scenarios off the UI thread for the live views.

`AsyncEvaluator` runs `planner_gui.viewdata.prepare_view_data` in a worker
thread, at most one job at a time, and keeps one pending request, the latest:
requests made while a job runs replace each other, and a finished job whose
generation is no longer the newest is dropped.
"""

from __future__ import annotations

import threading

from PySide6.QtCore import QObject, Signal

from ..core.cost import BidInputs
from ..geo.located import LocatedBlock
from ..project.scenario import Scenario
from ..viewdata import (  # noqa: F401  (the views import these from here)
    DEFAULT_GRID,
    BlockImage,
    BlockView,
    ProfileData,
    StatisticsSource,
    ViewData,
    nice_ceiling,
    prepare_view_data,
    resolution_for,
)
from .worker import emit_if_alive, join_all, start_thread


class _Relay(QObject):
    """Carries a worker's result to the UI thread (a queued signal)."""

    finished = Signal(int, object)


class AsyncEvaluator(QObject):
    """Prepare `ViewData` in a worker thread; the latest request wins.

    Signals
    -------
    ready(ViewData)
        The newest request's data (stale generations are never emitted).
    failed(int, str)
        The newest request raised; generation and message.
    """

    ready = Signal(object)
    failed = Signal(int, str)

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        # A Python thread per job (`worker`): pyproj crashed in reused QThreadPool threads.
        self._thread: threading.Thread | None = None
        self._relay = _Relay(self)
        self._relay.finished.connect(self._on_finished)
        self._generation = 0
        self._pending: tuple[int, Scenario, int] | None = None
        self.bid: BidInputs | None = None
        """The project's bid inputs (the block the plan view lays the lines over); None: the defaults."""
        self.located: LocatedBlock | None = None
        """The project's located block, or None."""
        self._busy = False
        self.statistics_source: StatisticsSource | None = None
        """Where the summary statistics come from (see `prepare_view_data`)."""
        self.dropped = 0
        """How many finished results were dropped as stale (for tests and the benchmark)."""

    @property
    def generation(self) -> int:
        """The newest request's generation number."""
        return self._generation

    def request(self, scenario: Scenario, grid: int = DEFAULT_GRID) -> int:
        """Ask for ``scenario``'s view data; returns the request's generation."""
        self._generation += 1
        self._pending = (self._generation, scenario, grid)
        if not self._busy:
            self._start_pending()
        return self._generation

    def cancel(self) -> None:
        """Forget the pending request and drop whatever is running."""
        self._generation += 1
        self._pending = None

    def wait(self, msecs: int = -1) -> bool:
        """Block until the worker is idle (shutdown, tests)."""
        return join_all([self._thread], msecs)

    def _start_pending(self) -> None:
        assert self._pending is not None
        generation, scenario, grid = self._pending
        self._pending = None
        self._busy = True
        relay, bid, located = self._relay, self.bid, self.located

        def job() -> None:
            try:
                result: object = prepare_view_data(scenario, grid, generation, self.statistics_source, bid,
                                                   located)
            except Exception as exc:  # noqa: BLE001 - reported to the UI, never lost in the thread
                result = exc
            emit_if_alive(relay.finished, generation, result)  # nothing when the window is gone

        self._thread = start_thread(job, "planner-views")

    def _on_finished(self, generation: int, result: object) -> None:
        self._busy = False
        if self._pending is not None:
            self._start_pending()
        if generation != self._generation:
            self.dropped += 1
            return
        if isinstance(result, BaseException):
            self.failed.emit(generation, f"{type(result).__name__}: {result}")
        else:
            self.ready.emit(result)
