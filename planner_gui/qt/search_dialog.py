"""Scenario ▸ Find Cheapest Plan…: the search of SPEC §13 with its bounds, run in a worker thread.

The dialog only gathers the bounds, runs `planner_gui.search.optimiser.search` off the UI thread (its
progress callback and cancel flag are the only link) and, when the project has a DEM, re-checks the ranked
plans over it (`planner_gui.search.terrain.over_terrain`, as `planner-gui optimise` does), shows the plans
in a sortable table and adds the chosen ones to the project as one undo step (`commands.InsertScenarios`
through the `ProjectEditor`).

In a job (SPEC §17: "the search works per block and for the job") it searches, as `optimise` and
`optimise --block` do, the whole job (`search.job.search_job`: every block, the plans that make the job's bid
lowest, which "Fly these plans" adds and sets on their blocks as one undo step) or one block of it
(`search.job.search_block`); the selected scenario alone stays a choice.
"""

from __future__ import annotations

import copy
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from PySide6.QtCore import QObject, Qt, Signal
from PySide6.QtGui import QGuiApplication
from PySide6.QtWidgets import (
    QAbstractItemView,
    QCheckBox,
    QComboBox,
    QDialog,
    QDoubleSpinBox,
    QFormLayout,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QProgressBar,
    QPushButton,
    QSizePolicy,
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
from ..project.project import Project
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
from ..search.job import JobSearch, check_ceiling, job_flying, job_outcome_lines, search_block, search_job
from ..search.terrain import over_terrain
from ..project.terrain import shared_dem, terrain_path
from ..textformat import counted, metres, percent
from .messages import describe
from .models.undo import ProjectEditor
from .worker import emit_if_alive, join_all, start_thread

COLUMNS = ("Plan", "Bid total", "Lines", "Mean σz (m)", "Within requirement", "Pareto")
TERRAIN_COLUMNS = ("Plan", "Bid total", "Lines", "Mean σz (m)\nover the DEM", "Within req.\nover the DEM",
                   "LE90 (m)\nover the DEM", "Shadow", "Layover", "No stereo", "Pareto")
JOB_BID_COLUMN = "Block's own bid"
JOB_COLUMNS = ("Block", "Plan flown", "Its rank", JOB_BID_COLUMN, "Lines", "Mean σz (m)", "Within requirement",
               "Checked over")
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


@dataclass(frozen=True)
class Scope:
    """What one run searches: the selected scenario on the project's block (``"scenario"``), the whole job
    (``"job"``) or one block of the job (``"block"``, named)."""

    kind: str
    block: str = ""


EACH_BLOCK = "as each block's scenario"
"""What the requirement and altitude boxes show in a job's scopes: None in the bounds, so each block's own
scenario sets them (`SearchBounds`)."""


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
    try:
        phase(f"Reading {dem_path.name}…")
        dem = shared_dem(dem_path)  # the copy the window's Terrain tab and table already read, if any
        phase(f"Checking the cheapest plans over {dem_path.name}…")
        checked = over_terrain(flat, block, dem, bid.run_in_m,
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
    editor : ProjectEditor
        The project (its bid inputs and job as they are when Run is pressed) and where "Add to table" submits
        its one command.
    insert_row : int
        Where the added plans go in the table.
    project_file : Path, optional
        The project's file: the DEMs' paths are taken relative to it.
    """

    def __init__(self, base: Scenario, editor: ProjectEditor, insert_row: int, parent: QWidget | None = None,
                 project_file: Path | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Find the cheapest plan")
        self.base, self.editor, self.insert_row, self.project_file = base, editor, insert_row, project_file
        self.block: LocatedBlock | None = None
        self.dem_path: Path | None = None
        self._follow_project()
        self.result: SearchResult | None = None
        self.found: JobSearch | None = None
        """The job's search shown (None while a scenario's or a block's plans are)."""
        self._found_inputs: tuple | None = None
        self._run_inputs: tuple | None = None
        """What the job's plans were chosen for (`_job_inputs`), of the search shown and of the running one."""
        self.outcome: SearchOutcome | JobSearch | None = None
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

        self.scope = QComboBox()
        self.scope.setToolTip("What to search: the selected scenario on the project's block, or in a job the whole "
                              "job (the plans that make the job's bid lowest) or one of its blocks")
        self._per_block = (self.required, self.altitude_min, self.altitude_max)
        self._least = {box: box.minimum() for box in self._per_block}
        # What each kind of scope's boxes hold (a job's and its blocks' share theirs; None: as each block's).
        self._typed: dict[str, dict[QDoubleSpinBox, float | None]] = {
            "scenario": {box: box.value() for box in self._per_block}, "job": dict.fromkeys(self._per_block)}
        self._kind = "scenario"
        self._shown_scope: Scope | None = None
        self._fill_scopes()
        self.scope_label = QLabel("Search")

        form = QFormLayout()
        form.addRow(self.scope_label, self.scope)
        for name, widget in (("modes", modes_row), ("required_sigma_z_m", self.required),
                             ("within", self.within), ("altitude_min_m", self.altitude_min),
                             ("altitude_max_m", self.altitude_max), ("altitude_step_m", self.altitude_step),
                             ("max_coverage", self.max_coverage), ("min_depression_deg", self.min_depression)):
            form.addRow(SEARCH_FIELD[name].label, widget)

        self.run_button = QPushButton("&Run")
        self.run_button.clicked.connect(self.run_or_cancel)
        self.progress = QProgressBar()
        self.progress.setRange(0, 1000)
        self.summary = QLabel()
        self.summary.setWordWrap(True)
        # Never squeezed below its lines (the job's sentences take three at 1366 × 768): the table gives way.
        self.summary.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Minimum)
        self.table = QTableWidget()  # its columns: the scope's (`_clear_plans`)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.setSortingEnabled(True)
        self.add_button = QPushButton()
        self._name_add_button(job=False)
        self.add_button.setEnabled(False)
        self.add_button.clicked.connect(self.add_to_table)
        self.fly_block_button = QPushButton("Fly on the &block")
        self.fly_block_button.setToolTip("Add the selected plan (or the cheapest) as a scenario and fly it on the "
                                         "block searched; one undo step")
        self.fly_block_button.setVisible(False)
        self.fly_block_button.clicked.connect(self.fly_on_block)
        close = QPushButton("Close")
        close.clicked.connect(self.reject)

        buttons = QHBoxLayout()
        buttons.addWidget(self.run_button)
        buttons.addWidget(self.progress, 1)
        bottom = QHBoxLayout()
        bottom.addStretch(1)
        bottom.addWidget(self.fly_block_button)
        bottom.addWidget(self.add_button)
        bottom.addWidget(close)
        layout = QVBoxLayout(self)
        layout.addLayout(form)
        layout.addLayout(buttons)
        layout.addWidget(self.summary)
        layout.addWidget(self.table, 1)
        layout.addLayout(bottom)
        self.resize(self._width(FLAT_WIDTH if self.dem_path is None else TERRAIN_WIDTH), 600)
        self.scope.currentIndexChanged.connect(self._scope_changed)
        self._scope_changed()
        # Blocks added, renamed or deleted (an edit, an undo, a redo): the Search list follows.
        editor.undo_stack.indexChanged.connect(self._project_changed)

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

    # -- what is searched --------------------------------------------------------------------------------

    def current_scope(self) -> Scope:
        return self.scope.currentData()

    def _follow_project(self) -> None:
        """The project's located block and DEM as they are now (the scenario's own search runs over them)."""
        project = self.editor.document.project
        self.block, self.dem_path = project.block, terrain_path(project, self.project_file)

    def _fill_scopes(self) -> None:
        """The Search list from the project as it is: in a job, the whole job and each block; always the
        selected scenario alone.  The scope chosen stays chosen while it exists."""
        current = self.scope.currentData()
        job = self.editor.document.project.job
        self.scope.blockSignals(True)
        self.scope.clear()
        if job is not None and job.blocks:
            self.scope.addItem(f"The whole job: its {counted(len(job.blocks), 'block')}, the job's bid decides",
                               Scope("job"))
            for job_block in job.blocks:
                self.scope.addItem(f"Block “{job_block.name}”, from “{job_block.scenario}”",
                                   Scope("block", job_block.name))
        self.scope.addItem(f"“{self.base.name}” alone, on the project's block", Scope("scenario"))
        kept = next((i for i in range(self.scope.count()) if self.scope.itemData(i) == current), 0)
        self.scope.setCurrentIndex(kept)
        self.scope.blockSignals(False)
        if hasattr(self, "scope_label"):
            self.scope_label.setVisible(self.scope.count() > 1)
            self.scope.setVisible(self.scope.count() > 1)
        if current is not None and self.current_scope() != current:
            self._scope_changed()

    def _project_changed(self, *_args: object) -> None:
        if not self._running:  # while a run goes the list stays as it started (refilled when it ends)
            self._fill_scopes()

    def set_scope(self, kind: str, block: str = "") -> None:
        """Choose what the next run searches (`Scope`)."""
        wanted = Scope(kind, block)
        index = next((i for i in range(self.scope.count()) if self.scope.itemData(i) == wanted), None)
        if index is None:
            raise ValueError(f"not a scope of this project: {wanted}")
        self.scope.setCurrentIndex(index)

    def _scope_changed(self) -> None:
        """Another scope: its own typed values back in the boxes (a job's leave the requirement and the
        altitudes to each block's scenario until typed), and the last scope's plans taken away, so that Add
        and Fly act only on plans of the scope shown."""
        scope = self.current_scope()
        kind = "scenario" if scope.kind == "scenario" else "job"
        if kind != self._kind:
            self._typed[self._kind] = {box: self._box_value(box) for box in self._per_block}
            self._kind = kind
            for box, value in self._typed[kind].items():
                box.setSpecialValueText("" if kind == "scenario" else EACH_BLOCK)
                box.setMinimum(self._least[box] if kind == "scenario" else 0.0)
                box.setValue(box.minimum() if value is None else value)
        if scope != self._shown_scope:
            self._clear_plans(scope)
        if scope.kind == "job":
            self.summary.setText("Every block is searched from the scenario flown on it, over its DEM where it has "
                                 "one; then each block flies the plan that makes the job's bid lowest.")
        elif scope.kind == "block":
            self.summary.setText(f"Block “{scope.block}” is searched from the scenario flown on it, over its "
                                 "polygon, and over its DEM where it has one.")
        else:
            self.summary.setText(f"Base: {self.base.name}" + (
                "" if self.dem_path is None else f". The plans found are re-checked over {self.dem_path.name}."))

    # -- running -----------------------------------------------------------------------------------------

    @staticmethod
    def _box_value(box: QDoubleSpinBox) -> float | None:
        """The box's value, None while it shows its special text (`EACH_BLOCK`)."""
        return None if box.specialValueText() and box.value() == box.minimum() else box.value()

    def _clear_plans(self, scope: Scope) -> None:
        """No plans shown: the columns and the button ``scope``'s plans will have."""
        self.table.setRowCount(0)
        self.result = self.found = self.outcome = None
        self._shown_scope = scope
        self._name_add_button(job=scope.kind == "job")
        self.add_button.setEnabled(False)
        self.fly_block_button.setVisible(scope.kind == "block")
        self.fly_block_button.setEnabled(False)
        self._set_columns(JOB_COLUMNS if scope.kind == "job" else
                          TERRAIN_COLUMNS if self.dem_path is not None and scope.kind == "scenario" else COLUMNS)

    def bounds(self) -> SearchBounds:
        """The bounds as the dialog shows them (a box showing `EACH_BLOCK` gives None)."""
        value = self._box_value
        return SearchBounds(
            modes=tuple(key for key, box in self.mode_boxes.items() if box.isChecked()),
            altitude_min_m=value(self.altitude_min), altitude_max_m=value(self.altitude_max),
            altitude_step_m=self.altitude_step.value(), max_coverage=self.max_coverage.value(),
            min_depression_deg=self.min_depression.value(), within=self.within.value() / 100.0,
            required_sigma_z_m=value(self.required))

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
        self.scope.setEnabled(False)  # the plans shown at the end are of the scope the run started with
        self.run_button.setText("&Cancel")
        self.add_button.setEnabled(False)
        self.progress.setValue(0)
        self.summary.setText("Searching…" + (" (the previous plans stay until this run is done)"
                                             if self.outcome is not None else ""))
        self._follow_project()
        base, bid, bounds, relay, flag = self.base, self.editor.document.project.bid, self.bounds(), self._relay, \
            self._cancel
        block, dem_path, project_file, scope = self.block, self.dem_path, self.project_file, self.current_scope()
        # The worker reads a snapshot, never the live project (the dialog stays open while the table is edited).
        project = None if scope.kind == "scenario" else copy.deepcopy(self.editor.document.project)
        self._run_inputs = None if project is None else _job_inputs(project)

        def job() -> None:
            def progress(fraction: float) -> None:
                emit_if_alive(relay.progress, fraction)

            try:
                outcome: object
                if project is not None:  # the ceiling named as the dialog labels the bound
                    check_ceiling(project, bounds, option="altitude_max_m")
                if scope.kind == "job":
                    outcome = search_job(project, bounds, project_file, progress, flag.is_set)
                elif scope.kind == "block":
                    _base, result = search_block(project, scope.block, bounds, project_file, progress, flag.is_set)
                    outcome = SearchOutcome(result, over_dem=any(plan.terrain is not None for plan in result.plans))
                else:
                    outcome = run_search(base, bid, bounds, block, dem_path, progress,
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
        self.scope.setEnabled(True)
        self.run_button.setText("&Run")
        self._fill_scopes()  # the project may have changed during the run
        if isinstance(outcome, SearchCancelled):
            if self.outcome is None:
                self.summary.setText("Cancelled: no plans.")
                return
            self._show(self.outcome)  # the last run's, kept
            self.summary.setText("Cancelled: the plans of the previous run are kept. " + self.summary.text())
            return
        if isinstance(outcome, PlanError):
            self.summary.setText(f"Cannot search: {describe(outcome)}")
            return
        if isinstance(outcome, BaseException):
            self.summary.setText(f"The search failed: {type(outcome).__name__}: {outcome}")
            return
        assert isinstance(outcome, (SearchOutcome, JobSearch))
        self.outcome = outcome
        self._found_inputs = self._run_inputs  # a job's or a block's plans: what they were chosen for
        self._show(outcome)

    def _show(self, outcome: SearchOutcome | JobSearch) -> None:
        if isinstance(outcome, JobSearch):
            self.show_job(outcome)
        else:
            self.show_result(outcome.result, self._terrain_note(outcome))

    def _terrain_note(self, outcome: SearchOutcome) -> str:
        """The sentence saying over what the plans are ranked, when the project has a DEM."""
        if outcome.over_dem and self.dem_path is None:  # a block of the job over its own DEM
            return "Checked over the block's DEM: the figures are over its cells, shadow, layover and no stereo failing. "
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
        self.result, self.found = result, None
        self._name_add_button(job=False)
        self.table.clearContents()
        self.progress.setValue(1000)
        head = f"{result.candidates:,} candidates in {result.seconds:.1f} s. " + note
        if result.best is None:
            self.summary.setText(head + f"No plan: {result.reason}.")
        else:
            self.summary.setText(head + f"Cheapest: {result.best.scenario.name}, "
                                        f"{result.best.bid_total:,.0f} {self._currency()}. "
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
        self.fly_block_button.setEnabled(bool(result.plans) and self._shown_scope is not None
                                         and self._shown_scope.kind == "block")

    def show_job(self, found: JobSearch) -> None:
        """One row a block: the plan the job flies on it and its place in the block's own ranking; the job's
        total, sorties and days, and what leaving the cheapest plans saved, above."""
        self.result, self.found = None, found
        self.progress.setValue(1000)
        self._name_add_button(job=True)
        self.table.clearContents()
        candidates = sum(b.result.candidates for b in found.blocks)
        seconds = sum(b.result.seconds for b in found.blocks)
        sentences = [line.strip() for line in job_outcome_lines(found, self._currency())]
        words = ". ".join(text[:1].upper() + text[1:] for text in sentences)
        self.summary.setText(f"{candidates:,} candidates over {counted(len(found.blocks), 'block')} in "
                             f"{seconds:.1f} s. {words}.")
        self.table.setSortingEnabled(False)
        self._set_columns(JOB_COLUMNS)
        self.table.setRowCount(len(found.blocks))
        for row, block in enumerate(found.blocks):
            plan = block.chosen
            cells = [QTableWidgetItem(block.block)]
            if plan is None:
                cells.append(QTableWidgetItem(f"no plan: {block.result.reason}"))
            else:
                rank = "its cheapest" if block.rank == 0 else f"{block.rank + 1} of {len(block.result.plans)}"
                cells += [QTableWidgetItem(plan.scenario.name), _NumberItem(rank, block.rank or 0),
                          *_figure_cells(plan)[:4],
                          QTableWidgetItem("the block" if plan.terrain is None else "its DEM")]
            for column, cell in enumerate(cells):
                self.table.setItem(row, column, cell)
        self.table.resizeColumnsToContents()
        self.add_button.setEnabled(found.project is not None)

    def _currency(self) -> str:
        return self.editor.document.project.bid.currency

    def _name_add_button(self, job: bool) -> None:
        if job:
            self.add_button.setText("&Fly these plans")
            self.add_button.setToolTip("Add each block's plan as a scenario and fly it on its block; one undo step")
        else:
            self.add_button.setText("&Add to table")
            self.add_button.setToolTip("Add the selected plans (or the cheapest and the Pareto front) as scenarios; "
                                       "one undo step")

    def _set_columns(self, columns: tuple[str, ...]) -> None:
        """``columns``, the plan's name taking the width left."""
        header = self.table.horizontalHeader()
        self.table.setColumnCount(len(columns))
        self.table.setHorizontalHeaderLabels(columns)
        for column in range(len(columns)):
            header.setSectionResizeMode(column, QHeaderView.ResizeMode.Interactive)
        header.setSectionResizeMode(columns.index("Plan flown") if columns is JOB_COLUMNS else 0,
                                    QHeaderView.ResizeMode.Stretch)
        if columns is JOB_COLUMNS:
            self.table.horizontalHeaderItem(columns.index(JOB_BID_COLUMN)).setToolTip(
                "The block's bid on its own; the job's total above prices the blocks together, from its sorties")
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

    def add_to_table(self) -> PlanError | None:
        """Insert the chosen plans below the base scenario as one undo step (in a job's search: fly them)."""
        if self.found is not None:
            return self.fly_job_plans()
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

    def fly_job_plans(self) -> PlanError | None:
        """The job's search's plans added as scenarios (after the table's rows) and each flown on its block:
        one undo step.  The project as it is now: edits made while the dialog was open are kept."""
        assert self.found is not None
        return self._fly({b.block: b.chosen for b in self.found.blocks if b.chosen is not None}, self.add_button,
                         "Fly the job's searched plans")

    def fly_on_block(self) -> PlanError | None:
        """A block's search: the selected plan (or the cheapest) added as a scenario and flown on that block."""
        scope = self._shown_scope
        plans = self.chosen_plans()
        if scope is None or scope.kind != "block" or not plans:
            return None
        return self._fly({scope.block: plans[0]}, self.fly_block_button, f"Fly a searched plan on {scope.block}")

    def _fly(self, choices: dict[str, Plan], button: QPushButton, label: str) -> PlanError | None:
        project = self.editor.document.project
        if _job_inputs(project) != self._found_inputs:
            error = PlanError("", None, "the job has changed since the search (its blocks, base, aircraft, days or "
                                        "wind, the bid's inputs or a block's scenario): the plans were chosen for "
                                        "the job as it was; run the search again")
            self.summary.setText(f"Cannot fly these plans: {describe(error)}")
            return error
        flying = job_flying(project, choices)  # the job the plans were chosen for: its rules hold
        count = len(project.scenarios)
        added = tuple(flying.scenarios[count:])
        refused = self.editor.submit(cmd.InsertScenarios(tuple(range(count, count + len(added))), added, label),
                                     cmd.SetJob(project.job, flying.job, label), label=label)
        if refused is None:
            button.setEnabled(False)  # flown: the job is no longer the one searched
            self.summary.setText(f"Added {counted(len(added), 'plan')} to the table and set "
                                 f"{'it on its block' if len(added) == 1 else 'them on their blocks'} "
                                 "(Undo takes them out).")
        return refused

    def done(self, result: int) -> None:  # noqa: D102 - closing stops a running search first
        if self._running:
            self.shutdown()
        super().done(result)


def _job_inputs(project: Project) -> tuple:
    """What a job's plans are chosen for: the job, the bid's inputs and the scenario each block flies."""
    flown = {s.name: s for s in project.scenarios}
    blocks = () if project.job is None else tuple(flown.get(b.scenario) for b in project.job.blocks)
    return project.job, project.bid, blocks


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


