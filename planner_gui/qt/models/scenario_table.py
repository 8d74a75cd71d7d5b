"""The scenario table's QAbstractTableModel: a thin adapter over `ProjectDocument`.

It reads the pure document, turns the document's change events into Qt's
begin/end calls, and turns edits into pure commands submitted through the
`ProjectEditor` (and so onto the undo stack).  It never opens a dialog: a
refused edit returns False, emits `edit_refused` with the reason, and the
cell shows the reason in its tooltip until the next accepted edit.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable

from PySide6.QtCore import QAbstractTableModel, QModelIndex, QPersistentModelIndex, Qt, Signal
from PySide6.QtGui import QBrush, QColor, QFont

from ...core.plan_error import PlanError
from ...project import commands as cmd
from ...project.scenario import CHOICE_FIELDS, Scenario
from ...project.summaries import BackgroundSummaries
from ...project.table import COLUMNS, TERRAIN_KEY, Column, ScenarioSummary, project_summary
from ...project.terrain import PENDING
from ...terrain.evaluate import TerrainFigures
from ...project.units import edit_text, format_number, parse_field
from ...textformat import metres, percent, relative_cost_text
from ..messages import column_tooltip, format_cell
from ..worker import emit_if_alive
from .undo import ProjectEditor

ModelIndex = QModelIndex | QPersistentModelIndex

VALUE_ROLE = Qt.ItemDataRole.UserRole + 1
COMPUTED_BACKGROUND = QColor(236, 236, 236)
REFUSED_BACKGROUND = QColor(255, 220, 220)
COMPUTED_FOREGROUND = QColor(70, 70, 70)
NOT_APPLICABLE_FOREGROUND = QColor(160, 160, 160)
# Two-line headers whose first line would make the column wider than its numbers need.
HEADER_LINES: dict[str, tuple[str, str]] = {
    "near_range_m": ("Near", "range (m)"),
    "required_sigma_z_m": ("Required", "σz (m)"),
    "share_within_requirement": ("Within", "req. (%)"),
    "stereo_share": ("Stereo", "(%)"),
    "relative_cost": ("Rel.", "cost"),
    "coverage": ("Cover-", "age (n)"),
    "altitude2_m": ("Altitude", "2 (m)"),
    "rigorous_mean_sigma_z_m": ("Rigorous", "σz (m)"),
    "combination": ("Combi-", "nation"),
    TERRAIN_KEY: ("Terrain within", "req. (%)"),
}
WARNING_FOREGROUND = QColor(190, 30, 30)
NOT_APPLICABLE_TEXT = "n/a"
SHARE_COLUMNS = frozenset({"stereo_share", "share_within_requirement", TERRAIN_KEY})
# Built once: a paint asks for every cell's flags, and combining Python enums is slow.
READ_ONLY_FLAGS = Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable | Qt.ItemFlag.ItemNeverHasChildren
EDITABLE_FLAGS = READ_ONLY_FLAGS | Qt.ItemFlag.ItemIsEditable


class ScenarioTableModel(QAbstractTableModel):
    """One row per scenario; input columns editable, computed columns read-only.

    Signals
    -------
    edit_refused(int, int, str)
        Row, column and the reason an edit was refused.
    edit_accepted(int, int, str)
        Row, column and a one-line account of an accepted single-cell edit.
    """

    edit_refused = Signal(int, int, str)
    edit_accepted = Signal(int, int, str)
    terrain_ready = Signal()
    """A scenario's terrain figures are ready (the column has been refreshed)."""
    _terrain_computed = Signal()  # emitted from the terrain worker thread: queued to the UI thread
    summaries_ready = Signal()
    """Computed columns have been computed in the background (the cells have been refreshed)."""
    _summaries_computed = Signal()  # from the summaries' worker thread: queued to the UI thread

    def __init__(self, editor: ProjectEditor, parent=None) -> None:
        super().__init__(parent)
        self.editor = editor
        self.document = editor.document
        self.columns: tuple[Column, ...] = COLUMNS
        self._refused: dict[tuple[int, int], str] = {}
        self._italic = QFont()
        self._italic.setItalic(True)
        self._computed_brush = QBrush(COMPUTED_BACKGROUND)
        self._refused_brush = QBrush(REFUSED_BACKGROUND)
        self._computed_text = QBrush(COMPUTED_FOREGROUND)
        self._ignored_text = QBrush(NOT_APPLICABLE_FOREGROUND)
        self._warning_text = QBrush(WARNING_FOREGROUND)
        document = self.document
        document.inserting.connect(lambda first, last: self.beginInsertRows(QModelIndex(), first, last))
        document.inserted.connect(lambda first, last: self._end(self.endInsertRows))
        document.removing.connect(lambda first, last: self.beginRemoveRows(QModelIndex(), first, last))
        document.removed.connect(lambda first, last: self._end(self.endRemoveRows))
        document.moving.connect(self._begin_move)
        document.moved.connect(lambda source, destination: self._end(self.endMoveRows))
        document.cells_changed.connect(self._cells_changed)
        document.bid_changed.connect(self._bid_changed)
        document.about_to_reset.connect(self.beginResetModel)
        document.reset.connect(lambda: self._end(self.endResetModel))
        self._terrain_computed.connect(self._on_terrain_computed)
        document.terrain.ready.append(self._relay_terrain)
        self._row_summaries: dict[int, tuple] = {}
        self._row_modes: dict[int, tuple] = {}
        self.summaries = BackgroundSummaries()
        """The computed columns, computed in a worker: a cell shows `PENDING` until its row's are ready."""
        self._summaries_computed.connect(self._on_summaries_computed)
        self.summaries.ready.append(lambda: emit_if_alive(self._summaries_computed))
        document.about_to_reset.connect(self.summaries.clear_queue)

    # Qt's model interface ------------------------------------------------------------

    def rowCount(self, parent: ModelIndex = QModelIndex()) -> int:  # noqa: N802
        return 0 if parent.isValid() else len(self.document)

    def columnCount(self, parent: ModelIndex = QModelIndex()) -> int:  # noqa: N802
        return 0 if parent.isValid() else len(self.columns)

    def flags(self, index: ModelIndex) -> Qt.ItemFlag:
        if not index.isValid():
            return Qt.ItemFlag.NoItemFlags
        return READ_ONLY_FLAGS if self.columns[index.column()].computed else EDITABLE_FLAGS

    def headerData(self, section: int, orientation: Qt.Orientation,  # noqa: N802
                   role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if orientation == Qt.Orientation.Horizontal:
            if not 0 <= section < len(self.columns):
                return None
            column = self.columns[section]
            if role == Qt.ItemDataRole.DisplayRole:
                return "\n".join(self.header_lines(section))
            if role == Qt.ItemDataRole.ToolTipRole:
                return column_tooltip(column, self.document.project.bid.currency)
            if role == Qt.ItemDataRole.FontRole and column.computed:
                return self._italic
            return None
        if role == Qt.ItemDataRole.DisplayRole and 0 <= section < len(self.document):
            return str(section + 1)
        return None

    def data(self, index: ModelIndex, role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        # Not checkIndex: a paint calls data() a thousand times and checkIndex was half of its cost.
        if not index.isValid() or index.model() is not self:
            return None
        row, col = index.row(), index.column()
        if not (0 <= row < len(self.document) and 0 <= col < len(self.columns)):
            return None
        column = self.columns[col]
        if role in (Qt.ItemDataRole.DisplayRole, Qt.ItemDataRole.EditRole):
            value = self.value(row, index.column())
            if role == Qt.ItemDataRole.EditRole and not column.computed:
                return edit_text(value)
            if column.key == TERRAIN_KEY:
                return self._terrain_text(row)
            if self._ignored(row, column):
                return NOT_APPLICABLE_TEXT
            if column.computed and self.summary(row) is None:
                return PENDING
            return self._display(column, value)
        if role == VALUE_ROLE:
            return self.value(row, index.column())
        if role == Qt.ItemDataRole.ToolTipRole:
            refused = self._refused.get((row, index.column()))
            if refused:
                return f"Refused: {refused}"
            if column.key == "name":
                return self.document.scenarios[row].name
            if column.key == TERRAIN_KEY:
                return self._terrain_tip(row) or column.tip
            if self._ignored(row, column):
                mode = self.document.scenarios[row].viewing_mode
                return f"Does not apply to {mode.label.lower()}; a change of mode sets it back to its default"
            if column.computed:
                warnings = self._warnings(row)
                if warnings and column.key in ("stereo_share", "share_within_requirement"):
                    return "\n".join(warnings)
            return column.tip or None
        if role == Qt.ItemDataRole.TextAlignmentRole:
            if column.key in ("name", "requirement_source") or column.key in CHOICE_FIELDS:
                return int(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignVCenter)
            return int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        if role == Qt.ItemDataRole.BackgroundRole:
            if (row, index.column()) in self._refused:
                return self._refused_brush
            return self._computed_brush if column.computed else None
        if role == Qt.ItemDataRole.ForegroundRole:
            if column.computed:
                if column.key == "stereo_share" and self._warnings(row):
                    return self._warning_text
                return self._computed_text
            return self._ignored_text if self._ignored(row, column) else None
        if role == Qt.ItemDataRole.FontRole and column.computed:
            return self._italic
        return None

    def setData(self, index: ModelIndex, value: Any,  # noqa: N802
                role: int = Qt.ItemDataRole.EditRole) -> bool:
        if role != Qt.ItemDataRole.EditRole or not index.isValid():
            return False
        column = self.columns[index.column()]
        if column.computed:
            return False
        row = index.row()
        label = f"Edit {column.header} (scenario {row + 1})"
        if self.set_cells({(row, index.column()): value}, label=label) is not None:
            return False
        shown = format_cell(column.key, getattr(self.document.scenarios[row], column.key))
        unit = f" {column.unit}" if column.unit and shown not in ("", "—") else ""
        self.edit_accepted.emit(row, index.column(), f"Scenario {row + 1}: {column.header} set to {shown}{unit}")
        return True

    # What the view and the window use ------------------------------------------------

    def header_lines(self, section: int) -> tuple[str, ...]:
        """The lines of a column's header: its name, then its unit (the bid's in its currency)."""
        column = self.columns[section]
        if column.key in HEADER_LINES:
            return HEADER_LINES[column.key]
        unit = self.document.project.bid.currency if column.key == "bid_total" else column.unit
        return (column.header, f"({unit})") if unit else (column.header,)

    def is_input(self, row: int, column: int) -> bool:
        """True for a cell one edits: an input the row's viewing mode uses (not computed, not n/a)."""
        info = self.columns[column]
        return not info.computed and not self._ignored(row, info)

    def _ignored(self, row: int, column: Column) -> bool:
        """True for an input the row's viewing mode does not use (shown n/a)."""
        if column.computed:
            return False
        scenario = self.document.scenarios[row]
        memo = self._row_modes.get(row)
        if memo is None or memo[0] is not scenario:  # the mode of the same scenario object, found once
            memo = self._row_modes[row] = (scenario, scenario.viewing_mode)
        return not memo[1].applies(column.key)

    def _warnings(self, row: int) -> tuple[str, ...]:
        summary = self.summary(row)
        return () if summary is None else summary.warnings

    def summary(self, row: int) -> ScenarioSummary | None:
        """Row ``row``'s computed columns, or None while the worker computes them (never blocks)."""
        project = self.document.project
        now = (project.scenarios[row], project.bid, project.block, project.job)
        memo = self._row_summaries.get(row)
        # A paint asks for a row's summary once a cell and role: the same objects need no hashing again, nor,
        # while the worker computes it, a copy of the project a cell (issue 24, item 16) until it stores one.
        if memo is not None and all(a is b for a, b in zip(memo[0], now)) and \
                (memo[1] is not None or memo[2] == self.summaries.stored):
            return memo[1]
        stored = self.summaries.stored  # read first: a summary stored meanwhile is asked for next time
        summary = self.summaries.get(*self._summary_job(now[0]))
        self._row_summaries[row] = (now, summary, stored)
        return summary

    def _summary_job(self, scenario: Scenario) -> tuple[tuple, Callable[[], ScenarioSummary]]:
        """The key of ``scenario``'s summary now, and how to compute it (on a copy of the project as it is:
        the worker may run after the next edit)."""
        project = self.document.project
        key = (scenario, project.bid, project.block, project.job)
        snapshot = dataclasses.replace(project, scenarios=list(project.scenarios))
        cache = self.document.summaries
        return key, lambda: project_summary(cache, snapshot, scenario)

    def wait_summaries(self, timeout_s: float = 30.0) -> bool:
        """Block until the computed columns asked for are in the cache (tests, the benchmark): the cells read
        them at once afterwards, before `summaries_ready` is delivered.  False if still busy after the time."""
        return self.summaries.wait(timeout_s)

    def scenario(self, row: int) -> Scenario:
        return self.document.scenarios[row]

    def column_of(self, key: str) -> int:
        return next(i for i, c in enumerate(self.columns) if c.key == key)

    def value(self, row: int, column: int, now: bool = False) -> Any:
        """The stored value (inputs) or the computed number (NaN: no stereo geometry, or not computed yet;
        ``now``: computed here if it must be, for a copy)."""
        key = self.columns[column].key
        if key == TERRAIN_KEY:
            figures = self.document.terrain_figures(row)
            return figures.share_within_requirement if isinstance(figures, TerrainFigures) else math.nan
        if self.columns[column].computed:
            if now:
                _key, compute = self._summary_job(self.document.scenarios[row])
                return self.summaries.now(compute).value(key)
            summary = self.summary(row)
            return math.nan if summary is None else summary.value(key)
        return getattr(self.document.scenarios[row], key)

    def copy_text(self, row: int, column: int) -> str:
        """A cell as plain text for the clipboard (full precision; computed values as shown)."""
        column_info = self.columns[column]
        value = self.value(row, column, now=True)
        if column_info.computed:
            return "" if not math.isfinite(value) else edit_text(round(self._shown(column_info, value), 6))
        return edit_text(value)

    def set_cells(self, cells: dict[tuple[int, int], Any], label: str = "Edit",
                  new_scenarios: int = 0) -> cmd.RefusedEdit | None:
        """Set many cells as one undo step; text is parsed with the field's units.

        ``cells`` maps (row, column) to a value or typed text.  Rows at or past the
        end are new scenarios, copies of the last one (``new_scenarios`` of them),
        inserted in the same undo step.  Computed columns are skipped.  All or
        nothing: the first bad value refuses the whole edit.

        Returns
        -------
        RefusedEdit or None
            Why the edit was refused (also emitted as `edit_refused`).
        """
        count = len(self.document)
        values: dict[tuple[int, str], Any] = {}
        first_cell = min(cells) if cells else (0, 0)
        try:
            for (row, column), value in cells.items():
                key = self.columns[column].key
                if self.columns[column].computed:
                    continue
                try:
                    values[(row, key)] = parse_field(key, value)
                except PlanError as error:
                    raise cmd.RefusedEdit.of(error, row) from None
            commands = self._commands_for(values, count, new_scenarios, label)
        except cmd.RefusedEdit as error:
            self._refuse(first_cell, error, cells)
            return error
        if not commands:
            return None
        error = self.editor.submit(*commands, label=label)
        if error is not None:
            self._refuse(first_cell, error, cells)
            return error
        self._clear_refusals()
        return None

    def _commands_for(self, values: dict[tuple[int, str], Any], count: int, new_scenarios: int,
                      label: str) -> list[cmd.Command]:
        commands: list[cmd.Command] = []
        if new_scenarios:
            if not self.document.scenarios:
                template = Scenario.create()
            else:
                template = self.document.scenarios[-1]
            added = []
            for offset in range(new_scenarios):
                row = count + offset
                changes = {key: value for (r, key), value in values.items() if r == row}
                try:
                    added.append(template.with_changes(**changes))
                except PlanError as error:
                    raise cmd.RefusedEdit.of(error, row) from None
            commands.append(cmd.InsertScenarios(tuple(range(count, count + new_scenarios)), tuple(added), label))
        existing = {cell: value for cell, value in values.items() if cell[0] < count}
        set_cells = cmd.set_cells(self.document.project, existing, label)
        if set_cells.changes:
            commands.append(set_cells)
        return commands

    def _refuse(self, cell: tuple[int, int], error: cmd.RefusedEdit, cells: dict) -> None:
        row = error.row if error.row is not None else cell[0]
        column = cell[1]
        key = error.field.rsplit(".", 1)[-1]
        for (r, c) in cells:
            if r == row and self.columns[c].key == key:
                column = c
                break
        self._clear_refusals()
        message = self.editor.describe(error)
        if 0 <= row < len(self.document):
            self._refused[(row, column)] = message
            here = self.index(row, column)
            self.dataChanged.emit(here, here, [Qt.ItemDataRole.ToolTipRole, Qt.ItemDataRole.BackgroundRole])
        self.edit_refused.emit(row, column, message)

    def clear_refusals(self) -> None:
        """Forget the refused marks (Escape in a refused cell's editor)."""
        self._clear_refusals()

    def _clear_refusals(self) -> None:
        cells, self._refused = list(self._refused), {}
        for row, column in cells:
            if row < len(self.document):
                here = self.index(row, column)
                self.dataChanged.emit(here, here, [Qt.ItemDataRole.ToolTipRole, Qt.ItemDataRole.BackgroundRole])

    def _display(self, column: Column, value: Any) -> str:
        if column.computed:
            if not isinstance(value, float) or not math.isfinite(value):
                return "no stereo"
            if column.key in SHARE_COLUMNS:
                return percent(value).removesuffix(" %")
            if column.key == "relative_cost":
                return relative_cost_text(value)
            return format_number(round(value))
        return format_cell(column.key, value)

    def _terrain_text(self, row: int) -> str:
        figures = self.document.terrain_figures(row)
        if figures is None:
            return "—"
        if isinstance(figures, TerrainFigures):
            return percent(figures.share_within_requirement).removesuffix(" %")
        return PENDING if figures == PENDING else "refused"

    def _terrain_tip(self, row: int) -> str:
        figures = self.document.terrain_figures(row)
        if isinstance(figures, TerrainFigures):
            return (f"Over the DEM ({figures.cells:,} cells): mean σz {metres(figures.mean_sigma_z_m, 2)} m, "
                    f"LE90 {metres(figures.le90_m, 2)} m, shadow {percent(figures.share_shadow)}, layover "
                    f"{percent(figures.share_layover)}, no stereo {percent(figures.share_no_stereo)}")
        if isinstance(figures, str) and figures != PENDING:
            return f"Terrain refused: {figures}"
        return ""

    def _relay_terrain(self) -> None:
        emit_if_alive(self._terrain_computed)  # nothing when the model is gone (the window closed)

    def _on_terrain_computed(self) -> None:
        if len(self.document):
            column = self.column_of(TERRAIN_KEY)
            self.dataChanged.emit(self.index(0, column), self.index(len(self.document) - 1, column))
        self.terrain_ready.emit()

    def _on_summaries_computed(self) -> None:
        if len(self.document):
            last = len(self.document) - 1
            computed = [i for i, c in enumerate(self.columns) if c.computed and c.key != TERRAIN_KEY]
            for first, count in cmd.contiguous_runs(computed):  # only those cells repainted
                self.dataChanged.emit(self.index(0, first), self.index(last, first + count - 1))
        self.summaries_ready.emit()

    @staticmethod
    def _shown(column: Column, value: float) -> float:
        return value * 100.0 if column.key in SHARE_COLUMNS else value

    # Document events -> Qt notifications -------------------------------------------------

    def _end(self, end) -> None:
        self._refused.clear()
        end()

    def _begin_move(self, source: int, destination: int) -> None:
        # Qt counts the destination before the row is taken out.
        qt_destination = destination + 1 if destination > source else destination
        self.beginMoveRows(QModelIndex(), source, source, QModelIndex(), qt_destination)

    def _cells_changed(self, rows: list[int], fields: set[str]) -> None:
        last = len(self.columns) - 1
        self.dataChanged.emit(self.index(rows[0], 0), self.index(rows[-1], last))

    def _bid_changed(self) -> None:
        column = self.column_of("bid_total")
        self.headerDataChanged.emit(Qt.Orientation.Horizontal, column, column)
        if len(self.document):
            self.dataChanged.emit(self.index(0, column), self.index(len(self.document) - 1, column))
