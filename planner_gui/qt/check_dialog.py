"""Scenario ▸ Check by Simulation: the Monte Carlo check of SPEC §15 in a worker thread.

The dialog runs `planner_gui.core.simulation.check_by_simulation` on a
`QThreadPool` (as `compute.AsyncEvaluator` does), shows its progress, cancels it
through the core's cancel flag, and when it is done says where simulation and
first order differ and hands the result to the profile (`checked`).
"""

from __future__ import annotations

import math
import threading

from PySide6.QtCore import QObject, QThreadPool, Signal
from PySide6.QtWidgets import (
    QDialog,
    QDialogButtonBox,
    QLabel,
    QProgressBar,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from ..core.simulation import DEFAULT_POINTS, DEFAULT_TRIALS, CheckCancelled, SimulationCheck, check_by_simulation
from ..project.scenario import Scenario
from ..textformat import metres

COLUMNS = ("G (km)", "Paper σz (m)", "Rigorous σz (m)", "Simulated σz (m)", "± s.e. (m)", "Sim./rig.")


class _Relay(QObject):
    """Carries the worker's progress and result to the UI thread (queued signals)."""

    progress = Signal(int, int)
    finished = Signal(object)


class CheckDialog(QDialog):
    """Run the Monte Carlo check of one scenario, with progress and Cancel.

    Signals
    -------
    checked(SimulationCheck, Scenario)
        The check finished (not cancelled).
    """

    checked = Signal(object, object)

    def __init__(self, scenario: Scenario, parent: QWidget | None = None, *, trials: int = DEFAULT_TRIALS,
                 points: int = DEFAULT_POINTS) -> None:
        super().__init__(parent)
        self.setWindowTitle("Check by simulation")
        self.scenario = scenario
        self.result: SimulationCheck | None = None
        self._cancel = threading.Event()
        self._pool = QThreadPool(self)
        self._pool.setMaxThreadCount(1)
        self._relay = _Relay(self)
        self._relay.progress.connect(self._on_progress)
        self._relay.finished.connect(self._on_finished)
        self.intro = QLabel(
            f"<b>{_escape(scenario.name)}</b><br>{trials:,} random error draws at each of {points} points: every "
            "image's range, across-track and vertical position perturbed by its σ, the point solved again from "
            "the exact circles of all the images used.")
        self.intro.setWordWrap(True)
        self.progress_bar = QProgressBar()
        self.progress_bar.setRange(0, points)
        self.verdict = QLabel("")
        self.verdict.setWordWrap(True)
        self.table = QTableWidget(0, len(COLUMNS))
        self.table.setHorizontalHeaderLabels(COLUMNS)
        self.table.verticalHeader().setVisible(False)
        self.table.hide()
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Cancel)
        self.buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        for widget in (self.intro, self.progress_bar, self.verdict, self.table, self.buttons):
            layout.addWidget(widget)
        self.resize(640, 220)
        self._start(trials, points)

    @property
    def running(self) -> bool:
        return self.result is None and not self._cancel.is_set() and self._pool.activeThreadCount() > 0

    def _start(self, trials: int, points: int) -> None:
        scenario, relay, cancel = self.scenario, self._relay, self._cancel

        def job() -> None:
            try:
                result: object = check_by_simulation(scenario, trials, points, progress=relay.progress.emit,
                                                     cancelled=cancel.is_set)
            except CheckCancelled as exc:
                result = exc
            except Exception as exc:  # noqa: BLE001 - reported in the dialog, never lost in the thread
                result = exc
            relay.finished.emit(result)

        self._pool.start(job)

    def cancel(self) -> None:
        """Ask the running check to stop (it stops before its next point)."""
        self._cancel.set()

    def wait(self, msecs: int = -1) -> bool:
        """Block until the worker is idle (closing, tests)."""
        return self._pool.waitForDone(msecs)

    def reject(self) -> None:
        self.cancel()
        self.wait()
        super().reject()

    def done(self, code: int) -> None:  # closing by any route stops the worker first
        self.cancel()
        self.wait()
        super().done(code)

    def _on_progress(self, done: int, total: int) -> None:
        self.progress_bar.setMaximum(total)
        self.progress_bar.setValue(done)

    def _on_finished(self, result: object) -> None:
        self.buttons.setStandardButtons(QDialogButtonBox.StandardButton.Close)
        if isinstance(result, CheckCancelled):
            self.verdict.setText("Cancelled.")
            return
        if isinstance(result, BaseException):
            self.verdict.setText(f"The check failed: {type(result).__name__}: {_escape(str(result))}")
            return
        assert isinstance(result, SimulationCheck)
        self.result = result
        self.verdict.setText(result.summary_words() + " The simulated σz is drawn over the profile "
                             "(points with ± 2 standard errors; red where they differ).")
        self._fill_table(result)
        self.checked.emit(result, self.scenario)

    def _fill_table(self, result: SimulationCheck) -> None:
        self.table.setRowCount(len(result.points))
        for row, p in enumerate(result.points):
            difference = p.relative_difference
            cells = (f"{p.ground_range_m / 1000:.2f}", metres(p.paper_sigma_z_m), metres(p.rigorous_sigma_z_m),
                     metres(p.monte_carlo_sigma_z_m), metres(p.monte_carlo_standard_error_m),
                     "—" if not math.isfinite(difference) else f"{difference:+.1%}")
            for column, text in enumerate(cells):
                self.table.setItem(row, column, QTableWidgetItem(text))
        self.table.resizeColumnsToContents()
        self.table.show()
        self.resize(self.width(), 520)


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
