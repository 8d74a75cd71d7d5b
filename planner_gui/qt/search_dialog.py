"""Scenario ▸ Find Cheapest Plan…: the search of SPEC §13 with its bounds, run in a worker thread.

The dialog only gathers the bounds, runs `planner_gui.search.optimiser.search` off the UI thread (its
progress callback and cancel flag are the only link) and, when the project has a DEM, re-checks the ranked
plans over it (`planner_gui.search.terrain.over_terrain`, as `planner-gui optimise` does), shows the plans
in a sortable table and adds the chosen ones to the project as one undo step (`commands.InsertScenarios`
through the `ProjectEditor`).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from PySide6.QtCore import QObject, Qt, Signal
from PySide6.QtGui import QGuiApplication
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
from ..project.scenario import Scenario, unique_name
from ..project.schema import SEARCH_FIELD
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
from ..search.terrain import over_terrain
from ..project.terrain import shared_dem
from ..textformat import metres, percent
from .messages import describe
from .models.undo import ProjectEditor
from .worker import emit_if_alive, join_all, start_thread

COLUMNS = ("Plan", "Bid total", "Lines", "Mean σz (m)", "Within requirement", "Pareto")
TERRAIN_COLUMNS = ("Plan", "Bid total", "Lines", "Mean σz (m)\nover the DEM", "Within req.\nover the DEM",
                   "LE90 (m)\nover the DEM", "Shadow", "Layover", "No stereo", "Pareto")
FLAT_WIDTH, TERRAIN_WIDTH = 900, 1340
"""The dialog's width without and with the terrain's columns (a plan's name then still fits on one line)."""
FRAME_ALLOWANCE_PX = 16
FLAT_SHARE_OF_PROGRESS = 0.5
"""With a DEM, the flat search fills this much of the progress bar and the check over the DEM the rest
(each takes about a second on the Jacksboro example)."""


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
    """Carries the worker's progress, phase and result to the UI thread (queued signals)."""

    progress = Signal(float)
    phase = Signal(str)
    finished = Signal(object)


@dataclass(frozen=True)
class SearchOutcome:
    """What one run found: the plans shown and whether (or why not) they were re-checked over the DEM."""

    result: SearchResult
    over_dem: bool = False
    dem_refused: str = ""
    """Why the plans could not be re-checked over the DEM (a `PlanError`'s rule); the flat ranking is kept."""


def run_search(base: Scenario, bid: BidInputs, bounds: SearchBounds, block: LocatedBlock | None,
               dem_path: Path | None, progress: Callable[[float], None], phase: Callable[[str], None],
               cancelled: Callable[[], bool]) -> SearchOutcome:
    """The flat search, then, with a DEM, its plans re-checked over it (SPEC §13); runs in the worker.

    Raises `SearchCancelled` when ``cancelled()`` turns True in either phase.  A DEM that cannot be read or
    does not cover the block keeps the flat ranking, with the reason in ``dem_refused``.
    """
    with_dem = dem_path is not None and block is not None
    flat_share = FLAT_SHARE_OF_PROGRESS if with_dem else 1.0
    flat = search(base, bid, bounds, progress=lambda f: progress(flat_share * f), cancelled=cancelled,
                  block=block)
    if not with_dem or not flat.plans:
        return SearchOutcome(flat)
    phase(f"Checking the cheapest plans over {dem_path.name}…")
    try:
        checked = over_terrain(flat, block, shared_dem(dem_path), bid.run_in_m,
                               progress=lambda f: progress(flat_share + (1.0 - flat_share) * f),
                               cancelled=cancelled)
    except PlanError as error:
        return SearchOutcome(flat, dem_refused=error.message)
    return SearchOutcome(checked, over_dem=True)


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
    dem_path : Path, optional
        The project's DEM (`planner_gui.project.terrain.terrain_path`): the plans found are re-checked and
        re-ranked over it.
    """

    def __init__(self, base: Scenario, bid: BidInputs, editor: ProjectEditor, insert_row: int,
                 parent: QWidget | None = None, block: LocatedBlock | None = None,
                 dem_path: Path | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Find the cheapest plan")
        self.base, self.bid, self.editor, self.insert_row = base, bid, editor, insert_row
        self.block, self.dem_path = block, dem_path
        self.result: SearchResult | None = None
        self.outcome: SearchOutcome | None = None
        # A Python thread per run (`worker`): pyproj, reprojecting the DEM, crashed in QThreadPool threads.
        self._thread: threading.Thread | None = None
        self._cancel = threading.Event()
        self._running = False
        self._relay = _Relay(self)
        self._relay.progress.connect(self._on_progress)
        self._relay.phase.connect(self._on_phase)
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
        for name, widget in (("modes", modes_row), ("required_sigma_z_m", self.required),
                             ("within", self.within), ("altitude_min_m", self.altitude_min),
                             ("altitude_max_m", self.altitude_max), ("altitude_step_m", self.altitude_step),
                             ("max_coverage", self.max_coverage), ("min_depression_deg", self.min_depression)):
            form.addRow(SEARCH_FIELD[name].label, widget)

        self.run_button = QPushButton("&Run")
        self.run_button.clicked.connect(self.run_or_cancel)
        self.progress = QProgressBar()
        self.progress.setRange(0, 1000)
        self.summary = QLabel(f"Base: {base.name}" + ("" if dem_path is None else
                                                      f". The plans found are re-checked over {dem_path.name}."))
        self.summary.setWordWrap(True)
        self.table = QTableWidget()
        self._set_columns(COLUMNS if dem_path is None else TERRAIN_COLUMNS)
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
        self.resize(self._width(FLAT_WIDTH if dem_path is None else TERRAIN_WIDTH), 600)

    def _width(self, wanted: int) -> int:
        """``wanted``, or the screen's available width less a window frame when that is narrower."""
        screen = self.screen() or QGuiApplication.primaryScreen()
        return wanted if screen is None else min(wanted, screen.availableGeometry().width() - FRAME_ALLOWANCE_PX)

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
        self._cancel = threading.Event()  # a run's own flag: a late worker never sees the next run's
        self._running = True
        self.run_button.setText("&Cancel")
        self.add_button.setEnabled(False)
        self.progress.setValue(0)
        self.summary.setText("Searching…" + (" (the previous plans stay until this run is done)"
                                             if self.outcome is not None else ""))
        base, bid, bounds, relay, flag = self.base, self.bid, self.bounds(), self._relay, self._cancel
        block, dem_path = self.block, self.dem_path

        def job() -> None:
            try:
                outcome: object = run_search(base, bid, bounds, block, dem_path,
                                             lambda f: emit_if_alive(relay.progress, f),
                                             lambda text: emit_if_alive(relay.phase, text), flag.is_set)
            except Exception as error:  # noqa: BLE001 - shown in the dialog, never lost in the thread
                outcome = error
            emit_if_alive(relay.finished, outcome)

        self._thread = start_thread(job, "plan-search")

    def wait(self, msecs: int = -1) -> bool:
        """Block until the worker is idle (closing, tests); False if it still runs after ``msecs``."""
        return join_all([self._thread], msecs)

    def shutdown(self, msecs: int = 5_000) -> bool:
        """Cancel a running search and wait for its thread (the dialog or the window is closing)."""
        self._cancel.set()
        return self.wait(msecs)

    def _on_progress(self, fraction: float) -> None:
        self.progress.setValue(int(round(1000 * fraction)))

    def _on_phase(self, text: str) -> None:
        if not self._cancel.is_set():  # "Cancelling…" stays
            self.summary.setText(text)

    def _on_finished(self, outcome: object) -> None:
        self._running = False
        self.run_button.setText("&Run")
        if isinstance(outcome, SearchCancelled):
            if self.outcome is None:
                self.summary.setText("Cancelled: no plans.")
                return
            self.show_result(self.outcome.result, self._terrain_note(self.outcome))  # the last run's, kept
            self.summary.setText("Cancelled: the plans of the previous run are kept. " + self.summary.text())
            return
        if isinstance(outcome, PlanError):
            self.summary.setText(f"Cannot search: {describe(outcome)}")
            return
        if isinstance(outcome, BaseException):
            self.summary.setText(f"The search failed: {type(outcome).__name__}: {outcome}")
            return
        assert isinstance(outcome, SearchOutcome)
        self.outcome = outcome
        self.show_result(outcome.result, self._terrain_note(outcome))

    def _terrain_note(self, outcome: SearchOutcome) -> str:
        """The sentence saying over what the plans are ranked, when the project has a DEM."""
        if self.dem_path is None:
            return ""
        if outcome.dem_refused:
            why = outcome.dem_refused.rstrip(".")
            return f"Not re-checked over the terrain (ranked on the flat block): {why}. "
        if outcome.over_dem:
            return (f"Re-checked over {self.dem_path.name}: the figures are over its cells, shadow, layover "
                    "and no stereo failing. ")
        return ""

    def show_result(self, result: SearchResult, note: str = "") -> None:
        """Fill the table with the plans found (cheapest first) and say what binds; ``note`` goes after the
        count of candidates."""
        self.result = result
        self.progress.setValue(1000)
        head = f"{result.candidates:,} candidates in {result.seconds:.1f} s. " + note
        if result.best is None:
            self.summary.setText(head + f"No plan: {result.reason}.")
        else:
            self.summary.setText(head + f"Cheapest: {result.best.scenario.name}, "
                                        f"{result.best.bid_total:,.0f} {self.bid.currency}. "
                                        f"What stops it from being cheaper: {result.binding_words}.")
        over_dem = any(plan.terrain is not None for plan in result.plans)
        columns = TERRAIN_COLUMNS if over_dem else COLUMNS
        front = {id(p) for p in result.pareto}
        self.table.setSortingEnabled(False)
        self._set_columns(columns)
        self.table.setRowCount(len(result.plans))
        for row, plan in enumerate(result.plans):
            name = QTableWidgetItem(plan.scenario.name)
            name.setData(Qt.ItemDataRole.UserRole, row)
            cells = [name, *_figure_cells(plan), QTableWidgetItem("✓" if id(plan) in front else "")]
            for column, cell in enumerate(cells):
                self.table.setItem(row, column, cell)
        self.table.setSortingEnabled(True)
        self.table.sortItems(1, Qt.SortOrder.AscendingOrder)
        self.table.resizeColumnsToContents()
        self.add_button.setEnabled(bool(result.plans))

    def _set_columns(self, columns: tuple[str, ...]) -> None:
        self.table.setColumnCount(len(columns))
        self.table.setHorizontalHeaderLabels(columns)
        self.table.resizeColumnsToContents()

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
            name = unique_name(plan.scenario.name, taken)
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
            self.shutdown()
        super().done(result)


def _figure_cells(plan: Plan) -> list[QTableWidgetItem]:
    """The plan's bid total, lines, mean σz and share within the requirement; over a DEM also its LE90 and
    its shares of shadow, layover and no stereo there."""
    cells = [_NumberItem(f"{plan.bid_total:,.0f}", plan.bid_total), _NumberItem(str(plan.lines), plan.lines),
             _NumberItem(metres(plan.mean_sigma_z_m), plan.mean_sigma_z_m),
             _share_item(plan.block_share_within_requirement)]
    if plan.terrain is not None:
        terrain = plan.terrain
        cells += [_NumberItem(metres(terrain.le90_m), terrain.le90_m), _share_item(terrain.share_shadow),
                  _share_item(terrain.share_layover), _share_item(terrain.share_no_stereo)]
    return cells


def _share_item(share: float) -> _NumberItem:
    return _NumberItem(percent(share), share)


