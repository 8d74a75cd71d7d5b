"""The table's computed columns computed off the UI thread (issue 24, item 16).

A cell's `SummaryCache.summary` on a miss evaluates the scenario (21–41 ms), and a job's Bid total plans its
sorties: too long for the table's ``data()``, which the UI thread calls while painting.
`BackgroundSummaries.get` answers at once from what it computed, or None while a worker thread computes
it; each callback in ``ready`` is then called from the worker.  The worker is a plain Python thread (pyproj crashed in reused Qt pool threads).
"""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from typing import Callable, Hashable

from .table import ScenarioSummary

READY_EVERY_S = 0.1
"""While the queue is long, how often the ready callbacks are called (a repaint each, not one a row)."""


class BackgroundSummaries:
    """Summaries by key, answered at once when computed, else computed in a worker thread."""

    def __init__(self, size: int = 1024) -> None:
        self._size = size
        self._results: OrderedDict[Hashable, ScenarioSummary] = OrderedDict()
        self._queue: OrderedDict[Hashable, Callable[[], ScenarioSummary]] = OrderedDict()
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self.ready: list[Callable[[], None]] = []
        """Called (from the worker thread, no arguments) when summaries asked for have been computed."""
        self.stored = 0
        """How many summaries the worker has stored: a caller that was told None need not ask again (hash the
        key, copy the project) until it changes."""

    def get(self, key: Hashable, compute: Callable[[], ScenarioSummary]) -> ScenarioSummary | None:
        """The summary of ``key`` if computed (NaN figures where ``compute`` failed), else None: ``compute``
        is queued for the worker (``key`` must name everything ``compute`` reads)."""
        with self._lock:
            found = self._results.get(key)
            if found is not None:
                self._results.move_to_end(key)
                return found
            self._queue[key] = compute
            if self._thread is None:
                self._thread = threading.Thread(target=self._work, name="table-summaries", daemon=True)
                self._thread.start()
        return None

    @staticmethod
    def now(compute: Callable[[], ScenarioSummary]) -> ScenarioSummary:
        """``compute()`` here (not on the UI thread but for a user's copy): NaN figures where it fails."""
        try:
            return compute()
        except (ArithmeticError, ValueError):  # a model a cell cannot show
            return _failed()

    def pending(self) -> bool:
        """True while summaries asked for are still being computed."""
        with self._lock:
            return self._thread is not None

    def wait(self, timeout_s: float = 30.0) -> bool:
        """Block until the worker is idle (tests, the benchmark); False if still busy after ``timeout_s``."""
        end = time.monotonic() + timeout_s
        while True:
            with self._lock:
                thread = self._thread
            if thread is None:
                return True
            thread.join(max(0.0, end - time.monotonic()))
            if thread.is_alive():
                return False

    def clear_queue(self) -> None:
        """Forget what is waiting (another project was opened; the window is closing)."""
        with self._lock:
            self._queue.clear()

    def _work(self) -> None:
        last = time.monotonic()
        while True:
            with self._lock:
                if not self._queue:
                    self._thread = None
                    break
                key, compute = self._queue.popitem(last=False)
            try:
                found = compute()
            except Exception:  # noqa: BLE001 - the cell shows no figures; the worker must not die
                found = _failed()
            with self._lock:
                self._results[key] = found
                if len(self._results) > self._size:
                    self._results.popitem(last=False)
                self.stored += 1
            if time.monotonic() - last >= READY_EVERY_S:
                last = time.monotonic()
                self._tell()
        self._tell()

    def _tell(self) -> None:
        for callback in list(self.ready):
            callback()


def _failed() -> ScenarioSummary:
    nan = math.nan
    return ScenarioSummary(nan, nan, nan, nan, nan, nan, (), nan)
