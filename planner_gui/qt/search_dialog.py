"""Scenario ▸ Find Cheapest Plan…: the search of SPEC §13 with its bounds, run in a worker thread.

The dialog only gathers the bounds, runs `planner_gui.search.optimiser.search` off the UI thread (its
progress callback and cancel flag are the only link), shows the plans in a sortable table and adds the
chosen ones to the project as one undo step (`commands.InsertScenarios` through the `ProjectEditor`).
"""

from __future__ import annotations

import threading

from PySide6.QtCore import QObject, Qt, QThreadPool, Signal
from PySide6.QtWidgets import (
    QAbstractItemView,
    QCheckBox,
    QDialog,
    QDoubleSpinBox,
    QFormLayout,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QProgressBar,
    QPushButton,
    QSpinBox,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from ..core.cost import BidInputs
from ..core.modes import REGISTRY
from ..core.plan_error import PlanError
from ..geo.located import LocatedBlock
from ..project import commands as cmd
from ..project.scenario import Scenario
from ..search.optimiser import (
    DEFAULT_ALTITUDE_ABOVE_TERRAIN_M,
    DEFAULT_ALTITUDE_STEP_M,
    DEFAULT_MAX_COVERAGE,
    Plan,
    SearchBounds,
    SearchCancelled,
    SearchResult,
    search,
)
from ..textformat import percent
from .models.undo import ProjectEditor

COLUMNS = ("Plan", "Bid total", "Lines", "Mean σz (m)", "Within requirement", "Pareto")
MAX_NAME = 200


class _NumberItem(QTableWidgetItem):
    """A cell shown formatted that sorts by its number."""

    def __init__(self, text: str, value: float) -> None:
        super().__init__(text)
        self.value = value
        self.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)

    def __lt__(self, other: QTableWidgetItem) -> bool:  # noqa: D105 - Qt's sort order
        if isinstance(other, _NumberItem):
            return self.value < other.value
        return super().__lt__(other)


class _Relay(QObject):
    """Carries the worker's progress and result to the UI thread (queued signals)."""

    progress = Signal(float)
    finished = Signal(object)


class SearchDialog(QDialog):
    """The bounds, a Run/Cancel button, progress, the plans found and "Add to table".

    Parameters
    ----------
    base : Scenario
        The scenario whose sensor, error budget, terrain and requirement the search keeps.
    bid : BidInputs
        The project's bid inputs.
    editor : ProjectEditor
        Where "Add to table" submits its one command.
    insert_row : int
        Where the added plans go in the table.
    block : LocatedBlock, optional
        The project's located block: the plans are costed and checked over its polygon.
    """

    def __init__(self, base: Scenario, bid: BidInputs, editor: ProjectEditor, insert_row: int,
                 parent: QWidget | None = None, block: LocatedBlock | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Find the cheapest plan")
        self.base, self.bid, self.editor, self.insert_row = base, bid, editor, insert_row
        self.block = block
        if block is not None:
            block.frame  # noqa: B018 - projected here: pyproj must not run in the pool's thread
        self.result: SearchResult | None = None
        self._cancel = threading.Event()
        self._running = False
        self._pool = QThreadPool(self)
        self._pool.setMaxThreadCount(1)
        self._relay = _Relay(self)
        self._relay.progress.connect(self._on_progress)
        self._relay.finished.connect(self._on_finished)

        self.mode_boxes: dict[str, QCheckBox] = {}
        modes_row = QHBoxLayout()
        for mode in REGISTRY:
            box = QCheckBox(mode.label)
            box.setChecked(True)
            self.mode_boxes[mode.key] = box
            modes_row.addWidget(box)
        self.required = self._metres(base.required_sigma_z_m, 0.01, 1e6)
        self.within = QDoubleSpinBox()
        self.within.setRange(1.0, 100.0)
        self.within.setDecimals(1)
        self.within.setSuffix(" %")
        self.within.setValue(100.0)
        self.altitude_min = self._metres(base.terrain_m + DEFAULT_ALTITUDE_ABOVE_TERRAIN_M, 10.0, 1e6)
        self.altitude_max = self._metres(base.altitude_m, 10.0, 1e6)
        self.altitude_step = self._metres(DEFAULT_ALTITUDE_STEP_M, 1.0, 1e6)
        self.max_coverage = QSpinBox()
        self.max_coverage.setRange(2, 20)
        self.max_coverage.setValue(DEFAULT_MAX_COVERAGE)
        self.min_depression = QDoubleSpinBox()
        self.min_depression.setRange(0.0, 89.0)
        self.min_depression.setSuffix("°")

        form = QFormLayout()
        form.addRow("Modes", modes_row)
        form.addRow("Required σz (1σ)", self.required)
        form.addRow("Share of the block within it", self.within)
        form.addRow("Lowest altitude", self.altitude_min)
        form.addRow("Highest altitude", self.altitude_max)
        form.addRow("Altitude step", self.altitude_step)
        form.addRow("Largest coverage n", self.max_coverage)
        form.addRow("Smallest depression angle at far range", self.min_depression)

        self.run_button = QPushButton("&Run")
        self.run_button.clicked.connect(self.run_or_cancel)
        self.progress = QProgressBar()
        self.progress.setRange(0, 1000)
        self.summary = QLabel(f"Base: {base.name}")
        self.summary.setWordWrap(True)
        self.table = QTableWidget(0, len(COLUMNS))
        self.table.setHorizontalHeaderLabels(COLUMNS)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.horizontalHeader().setSectionResizeMode(0, QHeaderView.ResizeMode.Stretch)
        self.table.setSortingEnabled(True)
        self.add_button = QPushButton("&Add to table")
        self.add_button.setToolTip("Add the selected plans (or the cheapest and the Pareto front) as scenarios; "
                                   "one undo step")
        self.add_button.setEnabled(False)
        self.add_button.clicked.connect(self.add_to_table)
        close = QPushButton("Close")
        close.clicked.connect(self.reject)

        buttons = QHBoxLayout()
        buttons.addWidget(self.run_button)
        buttons.addWidget(self.progress, 1)
        bottom = QHBoxLayout()
        bottom.addStretch(1)
        bottom.addWidget(self.add_button)
        bottom.addWidget(close)
        layout = QVBoxLayout(self)
        layout.addLayout(form)
        layout.addLayout(buttons)
        layout.addWidget(self.summary)
        layout.addWidget(self.table, 1)
        layout.addLayout(bottom)
        self.resize(900, 600)

    @staticmethod
    def _metres(value: float, low: float, high: float) -> QDoubleSpinBox:
        box = QDoubleSpinBox()
        box.setRange(low, high)
        box.setDecimals(1)
        box.setSuffix(" m")
        box.setValue(value)
        return box

    # -- running -----------------------------------------------------------------------------------------

    def bounds(self) -> SearchBounds:
        """The bounds as the dialog shows them."""
        return SearchBounds(
            modes=tuple(key for key, box in self.mode_boxes.items() if box.isChecked()),
            altitude_min_m=self.altitude_min.value(), altitude_max_m=self.altitude_max.value(),
            altitude_step_m=self.altitude_step.value(), max_coverage=self.max_coverage.value(),
            min_depression_deg=self.min_depression.value(), within=self.within.value() / 100.0,
            required_sigma_z_m=self.required.value())

    @property
    def running(self) -> bool:
        return self._running

    def run_or_cancel(self) -> None:
        if self._running:
            self._cancel.set()
            self.summary.setText("Cancelling…")
            return
        self._cancel.clear()
        self._running = True
        self.run_button.setText("&Cancel")
        self.add_button.setEnabled(False)
        self.progress.setValue(0)
        self.summary.setText("Searching…")
        base, bid, bounds, relay, flag = self.base, self.bid, self.bounds(), self._relay, self._cancel
        block = self.block

        def job() -> None:
            try:
                outcome: object = search(base, bid, bounds, progress=relay.progress.emit, cancelled=flag.is_set,
                                          block=block)
            except Exception as error:  # noqa: BLE001 - shown in the dialog, never lost in the thread
                outcome = error
            relay.finished.emit(outcome)

        self._pool.start(job)

    def wait(self, msecs: int = -1) -> bool:
        """Block until the worker is idle (closing, tests)."""
        return self._pool.waitForDone(msecs)

    def _on_progress(self, fraction: float) -> None:
        self.progress.setValue(int(round(1000 * fraction)))

    def _on_finished(self, outcome: object) -> None:
        self._running = False
        self.run_button.setText("&Run")
        if isinstance(outcome, SearchCancelled):
            self.summary.setText("Cancelled: no plans.")
            return
        if isinstance(outcome, PlanError):
            self.summary.setText(f"Cannot search: {outcome.message}")
            return
        if isinstance(outcome, BaseException):
            self.summary.setText(f"The search failed: {type(outcome).__name__}: {outcome}")
            return
        assert isinstance(outcome, SearchResult)
        self.show_result(outcome)

    def show_result(self, result: SearchResult) -> None:
        """Fill the table with the plans found (cheapest first) and say what binds."""
        self.result = result
        self.progress.setValue(1000)
        head = f"{result.candidates:,} candidates in {result.seconds:.1f} s. "
        if result.best is None:
            self.summary.setText(head + f"No plan: {result.reason}.")
        else:
            self.summary.setText(head + f"Cheapest: {result.best.scenario.name}, "
                                        f"{result.best.bid_total:,.0f} {self.bid.currency}. "
                                        f"What stops it from being cheaper: {result.binding_words}.")
        front = {id(p) for p in result.pareto}
        self.table.setSortingEnabled(False)
        self.table.setRowCount(len(result.plans))
        for row, plan in enumerate(result.plans):
            name = QTableWidgetItem(plan.scenario.name)
            name.setData(Qt.ItemDataRole.UserRole, row)
            self.table.setItem(row, 0, name)
            self.table.setItem(row, 1, _NumberItem(f"{plan.bid_total:,.0f}", plan.bid_total))
            self.table.setItem(row, 2, _NumberItem(str(plan.lines), plan.lines))
            self.table.setItem(row, 3, _NumberItem(f"{plan.mean_sigma_z_m:.1f}", plan.mean_sigma_z_m))
            self.table.setItem(row, 4, _NumberItem(percent(plan.block_share_within_requirement),
                                                   plan.block_share_within_requirement))
            self.table.setItem(row, 5, QTableWidgetItem("✓" if id(plan) in front else ""))
        self.table.setSortingEnabled(True)
        self.table.sortItems(1, Qt.SortOrder.AscendingOrder)
        self.add_button.setEnabled(bool(result.plans))

    # -- adding ------------------------------------------------------------------------------------------

    def chosen_plans(self) -> list[Plan]:
        """The selected plans in table order, or the cheapest and the Pareto front when none is selected."""
        if self.result is None:
            return []
        rows = sorted({index.row() for index in self.table.selectionModel().selectedRows()})
        if rows:
            return [self.result.plans[self.table.item(r, 0).data(Qt.ItemDataRole.UserRole)] for r in rows]
        chosen = [self.result.best] if self.result.best is not None else []
        return chosen + [p for p in self.result.pareto if p is not self.result.best]

    def add_to_table(self) -> cmd.RefusedEdit | None:
        """Insert the chosen plans below the base scenario as one undo step."""
        plans = self.chosen_plans()
        if not plans:
            return None
        taken = {s.name for s in self.editor.document.scenarios}
        scenarios = []
        for plan in plans:
            name = _unique(plan.scenario.name[:MAX_NAME - 6], taken)
            taken.add(name)
            scenarios.append(plan.scenario.with_changes(name=name))
        rows = tuple(range(self.insert_row, self.insert_row + len(scenarios)))
        plural = "s" if len(scenarios) > 1 else ""
        refused = self.editor.submit(cmd.InsertScenarios(rows, tuple(scenarios), f"Add searched plan{plural}"))
        if refused is None:
            self.summary.setText(f"Added {len(scenarios)} plan{plural} to the table (Undo takes them out).")
        return refused

    def done(self, result: int) -> None:  # noqa: D102 - closing stops a running search first
        if self._running:
            self._cancel.set()
            self.wait()
        super().done(result)


def _unique(name: str, taken: set[str]) -> str:
    if name not in taken:
        return name
    number = 2
    while f"{name} {number}" in taken:
        number += 1
    return f"{name} {number}"
