"""The scenario table as a spreadsheet: editors, copy/paste as TSV, fill down.

Clipboard text is tab-separated rows, which Excel and LibreOffice both write
and read.  Every multi-cell change (paste, fill, clear) is one undo step.
"""

from __future__ import annotations

import csv
import io

from PySide6.QtCore import QAbstractItemModel, QItemSelection, QItemSelectionModel, QModelIndex, QPersistentModelIndex, Qt
from PySide6.QtGui import QAction, QFontMetrics, QGuiApplication, QKeyEvent, QKeySequence
from PySide6.QtWidgets import (
    QAbstractItemDelegate,
    QAbstractItemView,
    QComboBox,
    QHeaderView,
    QLineEdit,
    QStyledItemDelegate,
    QStyleOptionViewItem,
    QTableView,
    QToolTip,
    QWidget,
)

from ..project.scenario import CHOICE_FIELDS
from ..project.units import OPTIONAL_FIELDS, SCENARIO_UNITS
from .models.scenario_table import ScenarioTableModel

ModelIndex = QModelIndex | QPersistentModelIndex
MAX_PASTE_CELLS = 100_000


class ChoiceDelegate(QStyledItemDelegate):
    """A drop-down of the field's words (mode, look, reduction)."""

    def __init__(self, options: tuple[str, ...], parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.options = options

    def createEditor(self, parent: QWidget, option: QStyleOptionViewItem, index: ModelIndex) -> QWidget:  # noqa: N802
        editor = QComboBox(parent)
        editor.addItems(list(self.options))
        editor.setFrame(False)
        # Commit as soon as a word is picked, as a spreadsheet's list cell does.
        editor.activated.connect(lambda _i, e=editor: self._commit(e))
        return editor

    def _commit(self, editor: QComboBox) -> None:
        self.commitData.emit(editor)
        self.closeEditor.emit(editor, QAbstractItemDelegate.EndEditHint.NoHint)

    def setEditorData(self, editor: QWidget, index: ModelIndex) -> None:  # noqa: N802
        assert isinstance(editor, QComboBox)
        current = index.data(Qt.ItemDataRole.EditRole)
        editor.setCurrentIndex(max(0, editor.findText(str(current))))

    def setModelData(self, editor: QWidget, model: QAbstractItemModel, index: ModelIndex) -> None:  # noqa: N802
        assert isinstance(editor, QComboBox)
        if editor.currentText() != index.data(Qt.ItemDataRole.EditRole):
            model.setData(index, editor.currentText(), Qt.ItemDataRole.EditRole)


class TextDelegate(QStyledItemDelegate):
    """A line editor that hands the typed text, units and all, to the model to parse."""

    def __init__(self, field: str, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.field = field

    def createEditor(self, parent: QWidget, option: QStyleOptionViewItem, index: ModelIndex) -> QWidget:  # noqa: N802
        editor = QLineEdit(parent)
        editor.setFrame(False)
        unit = SCENARIO_UNITS.get(self.field, ("", {}))[0]
        hints = {"m": "e.g. 12000, 12 km, 12,000 m", "°": "e.g. 0.1, 0.1°, 0.1 deg", "lines": "e.g. 3"}
        hint = hints.get(unit, "")
        if self.field in OPTIONAL_FIELDS:
            hint += "; empty for none"
        editor.setPlaceholderText(hint)
        editor.setToolTip(hint)
        return editor

    def setEditorData(self, editor: QWidget, index: ModelIndex) -> None:  # noqa: N802
        assert isinstance(editor, QLineEdit)
        if editor.isModified():
            return  # the person's typing (a refused entry kept for correction) is never overwritten
        editor.setText(str(index.data(Qt.ItemDataRole.EditRole) or ""))

    def setModelData(self, editor: QWidget, model: QAbstractItemModel, index: ModelIndex) -> None:  # noqa: N802
        assert isinstance(editor, QLineEdit)
        if editor.text() != index.data(Qt.ItemDataRole.EditRole):
            model.setData(index, editor.text(), Qt.ItemDataRole.EditRole)


def parse_tsv(text: str) -> list[list[str]]:
    """Tab-separated rows as a spreadsheet puts them on the clipboard.

    Excel quotes cells that hold tabs, newlines or quotes; a trailing newline
    ends the last row rather than starting an empty one.
    """
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    if text.endswith("\n"):
        text = text[:-1]
    if not text:
        return []
    rows = list(csv.reader(io.StringIO(text), delimiter="\t", quotechar='"'))
    width = max(len(r) for r in rows)
    return [r + [""] * (width - len(r)) for r in rows]


def to_tsv(rows: list[list[str]]) -> str:
    """Rows as tab-separated text, quoted where a cell needs it, with a final newline."""
    stream = io.StringIO()
    writer = csv.writer(stream, delimiter="\t", quotechar='"', lineterminator="\n",
                        quoting=csv.QUOTE_MINIMAL)
    writer.writerows(rows)
    return stream.getvalue()


class ScenarioTableView(QTableView):
    """The spreadsheet of scenarios.

    Keyboard: arrows, Tab, Home/End, Page Up/Down move; typing or F2 edits;
    Enter commits and moves down; Escape cancels; Ctrl+C/Ctrl+V copy and paste
    ranges; Ctrl+D fills down; Delete clears optional cells.
    """

    def __init__(self, model: ScenarioTableModel, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setModel(model)
        self.table_model = model
        self.status = lambda text: None  # set by the window: where messages go
        self.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectItems)
        self.setEditTriggers(
            QAbstractItemView.EditTrigger.DoubleClicked
            | QAbstractItemView.EditTrigger.EditKeyPressed
            | QAbstractItemView.EditTrigger.AnyKeyPressed
        )
        self.setAlternatingRowColors(False)
        self.setWordWrap(False)
        self.setHorizontalScrollMode(QAbstractItemView.ScrollMode.ScrollPerPixel)
        self.verticalHeader().setDefaultSectionSize(self.fontMetrics().height() + 8)
        self.verticalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
        header = self.horizontalHeader()
        header.setHighlightSections(True)
        header.setSectionsMovable(False)
        self._delegates = []
        for column, info in enumerate(model.columns):
            if info.computed:
                continue
            if info.key in CHOICE_FIELDS:
                delegate: QStyledItemDelegate = ChoiceDelegate(CHOICE_FIELDS[info.key], self)
            else:
                delegate = TextDelegate(info.key, self)
            self._delegates.append(delegate)
            self.setItemDelegateForColumn(column, delegate)
        model.edit_refused.connect(self._show_refusal)
        self._refusals = 0  # counts refusals, so that commitData can tell whether its commit was refused
        self._commit_refused = False
        self._size_columns()
        self.copy_action = self._action("&Copy", QKeySequence.StandardKey.Copy, self.copy_selection)
        self.paste_action = self._action("&Paste", QKeySequence.StandardKey.Paste, self.paste)
        self.fill_down_action = self._action("Fill &Down", QKeySequence("Ctrl+D"), self.fill_down)
        self.clear_action = self._action("C&lear Cells", QKeySequence.StandardKey.Delete, self.clear_cells)
        self.select_all_action = self._action("Select &All", QKeySequence.StandardKey.SelectAll, self.selectAll)

    def _action(self, text: str, shortcut: QKeySequence | QKeySequence.StandardKey, slot) -> QAction:
        action = QAction(text, self)
        action.setShortcut(QKeySequence(shortcut))
        action.setShortcutContext(Qt.ShortcutContext.WidgetWithChildrenShortcut)
        action.triggered.connect(slot)
        self.addAction(action)
        return action

    # The widest text each column usually holds; longer text is elided ("…").
    COLUMN_SAMPLES: dict[str, str] = {
        "name": "Table 2, realistic, h 12 km, n = 3, all data", "mode": "right-angle", "look": "opposite-side",
        "reduction": "best-pair", "altitude_m": "12,345.6", "altitude2_m": "12,345.6", "terrain_m": "8,888",
        "near_range_m": "12,345.6", "swath_m": "12,345.6", "spacing_m": "12,333.3", "coverage": "8",
        "sigma_range_m": "88.8", "sigma_across_m": "88.8", "sigma_vertical_m": "88.8", "sigma_ortho_deg": "0.88",
        "required_sigma_z_m": "8,888", "mean_sigma_z_m": "8,888", "max_sigma_z_m": "8,888",
        "share_within_requirement": "100", "relative_cost": "1.000", "bid_total": "888,888",
        "combination": "rigorous",
    }

    def _size_columns(self) -> None:
        """Widths from the header's widest line and the column's usual text: all of them fit at 1600 px."""
        metrics = self.fontMetrics()
        header_font = self.horizontalHeader().font()
        header_font.setItalic(True)  # the computed columns' headers are italic: size for the wider face
        header_metrics = QFontMetrics(header_font)
        for column, info in enumerate(self.table_model.columns):
            lines = self.table_model.header_lines(column)
            header = max(header_metrics.horizontalAdvance(line) for line in lines) + 10
            sample = metrics.horizontalAdvance(self.COLUMN_SAMPLES.get(info.key, "")) + 8
            self.setColumnWidth(column, max(header, sample, 36))

    # Editing keys ---------------------------------------------------------------------

    def keyPressEvent(self, event: QKeyEvent) -> None:  # noqa: N802
        editing = self.state() == QAbstractItemView.State.EditingState
        if event.key() in (Qt.Key.Key_Return, Qt.Key.Key_Enter) and not editing:
            self._move_current(1 if not event.modifiers() & Qt.KeyboardModifier.ShiftModifier else -1)
            return
        typed = event.text()
        plain = not event.modifiers() & (Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.AltModifier
                                         | Qt.KeyboardModifier.MetaModifier)
        index = self.currentIndex()
        if not editing and plain and typed.isprintable() and typed.strip() and index.isValid():
            column = self.table_model.columns[index.column()]
            if column.computed:
                self.status(f"{column.title} is computed, read-only: edit the inputs to change it")
                return
            if column.key in CHOICE_FIELDS and self._type_choice(index, column.key, typed):
                return
        super().keyPressEvent(event)

    def _type_choice(self, index: QModelIndex, field: str, typed: str) -> bool:
        """A letter in a drop-down cell picks the word it starts (the next one on a repeat);
        a letter no word starts opens the drop-down."""
        options = CHOICE_FIELDS[field]
        current = str(index.data(Qt.ItemDataRole.EditRole))
        start = options.index(current) + 1 if current in options else 0
        ordered = options[start:] + options[:start]
        match = next((o for o in ordered if o.lower().startswith(typed.lower())), None)
        if match is None:
            self.edit(index)
            editor = self.indexWidget(index)
            if isinstance(editor, QComboBox):
                editor.showPopup()
            return True
        if match != current:
            self.table_model.setData(index, match, Qt.ItemDataRole.EditRole)
        return True

    def commitData(self, editor: QWidget) -> None:  # noqa: N802
        refusals = self._refusals
        super().commitData(editor)
        self._commit_refused = self._refusals != refusals

    def closeEditor(self, editor: QWidget, hint: QAbstractItemDelegate.EndEditHint) -> None:  # noqa: N802
        hints = QAbstractItemDelegate.EndEditHint
        refused, self._commit_refused = self._commit_refused, False
        if refused and hint in (hints.SubmitModelCache, hints.EditNextItem, hints.EditPreviousItem):
            # Enter or Tab on a refused entry: stay in the cell with the typing selected (as Excel does);
            # the reason is in the status bar and the tooltip, and Escape puts the old value back.
            editor.setFocus()
            if isinstance(editor, QLineEdit):
                editor.selectAll()
            return
        if hint == hints.RevertModelCache:
            self.table_model.clear_refusals()
        if hint == QAbstractItemDelegate.EndEditHint.SubmitModelCache:
            # Enter: commit and go down, as in a spreadsheet.
            super().closeEditor(editor, QAbstractItemDelegate.EndEditHint.NoHint)
            self._move_current(1)
            return
        super().closeEditor(editor, hint)

    def _move_current(self, step: int) -> None:
        current = self.currentIndex()
        if not current.isValid():
            return
        row = min(max(current.row() + step, 0), self.table_model.rowCount() - 1)
        self.setCurrentIndex(self.table_model.index(row, current.column()))

    # Selection helpers ---------------------------------------------------------------

    def selected_cells(self) -> list[tuple[int, int]]:
        """Selected (row, column) pairs, in reading order."""
        cells = {(i.row(), i.column()) for i in self.selectionModel().selectedIndexes()}
        if not cells and self.currentIndex().isValid():
            cells = {(self.currentIndex().row(), self.currentIndex().column())}
        return sorted(cells)

    def selected_rows(self) -> list[int]:
        """Rows with any selected cell (or the current row)."""
        return sorted({row for row, _column in self.selected_cells()})

    def select_rows(self, first: int, last: int | None = None) -> None:
        last = first if last is None else last
        model = self.table_model
        if not 0 <= first < model.rowCount():
            return
        column = max(self.currentIndex().column(), 0)
        self.setCurrentIndex(model.index(first, column))
        selection = self.selectionModel()
        flags = QItemSelectionModel.SelectionFlag.ClearAndSelect | QItemSelectionModel.SelectionFlag.Rows
        selection.select(model.index(first, 0), flags)
        for row in range(first + 1, last + 1):
            selection.select(model.index(row, 0),
                             QItemSelectionModel.SelectionFlag.Select | QItemSelectionModel.SelectionFlag.Rows)

    # Clipboard ----------------------------------------------------------------------------

    def selection_text(self) -> str:
        """The bounding rectangle of the selection as TSV (cells outside it left empty)."""
        cells = self.selected_cells()
        if not cells:
            return ""
        rows = [r for r, _c in cells]
        columns = [c for _r, c in cells]
        chosen = set(cells)
        grid = [
            [self.table_model.copy_text(r, c) if (r, c) in chosen else ""
             for c in range(min(columns), max(columns) + 1)]
            for r in range(min(rows), max(rows) + 1)
        ]
        return to_tsv(grid)

    def copy_selection(self) -> None:
        text = self.selection_text()
        if text:
            QGuiApplication.clipboard().setText(text)
            count = len(self.selected_cells())
            self.status(f"Copied {count} cell{'s' if count != 1 else ''}")

    def paste(self) -> None:
        self.paste_text(QGuiApplication.clipboard().text())

    def paste_text(self, text: str) -> bool:
        """Paste TSV at the selection's top-left cell as one undo step.

        A single value, or a block that divides the selected range, is repeated
        over the whole range (as in Excel).  Rows past the end become new
        scenarios (copies of the last one); columns past the end are dropped.
        """
        try:
            grid = parse_tsv(text)
        except csv.Error as error:
            self.status(f"Not pasted: the clipboard text is not a table ({error})")
            return False
        if not grid:
            self.status("Nothing to paste: the clipboard holds no text")
            return False
        if len(grid) * len(grid[0]) > MAX_PASTE_CELLS:
            self.status(f"Not pasted: {len(grid)} × {len(grid[0])} cells is more than a scenario table holds")
            return False
        cells = self.selected_cells()
        if not cells:
            top, left = 0, 0
            height, width = len(grid), len(grid[0])
        else:
            top, left = cells[0][0], min(c for _r, c in cells)
            sel_height = cells[-1][0] - top + 1
            sel_width = max(c for _r, c in cells) - left + 1
            tile = sel_height % len(grid) == 0 and sel_width % len(grid[0]) == 0 and len(cells) > 1
            height, width = (sel_height, sel_width) if tile else (len(grid), len(grid[0]))
        model = self.table_model
        columns = model.columnCount()
        values: dict[tuple[int, int], str] = {}
        skipped = 0
        for r in range(height):
            for c in range(width):
                column = left + c
                if column >= columns:
                    skipped += 1
                    continue
                if model.columns[column].computed:
                    continue
                values[(top + r, column)] = grid[r % len(grid)][c % len(grid[0])]
        new_rows = max(0, top + height - model.rowCount())
        label = f"Paste {height} × {width} cells"
        error = model.set_cells(values, label=label, new_scenarios=new_rows)
        if error is not None:
            return False
        self.selectionModel().clearSelection()
        self.setCurrentIndex(model.index(top, left))
        last_column = min(left + width, columns) - 1
        self.selectionModel().select(
            QItemSelection(model.index(top, left), model.index(top + height - 1, last_column)),
            QItemSelectionModel.SelectionFlag.Select,
        )
        message = f"Pasted {height} × {width} cells"
        if new_rows:
            message += f", adding {new_rows} scenario{'s' if new_rows > 1 else ''}"
        if skipped:
            message += f" ({skipped} past the last column left out)"
        self.status(message)
        return True

    def fill_down(self) -> bool:
        """Copy the top cell of each selected column down the selection (Ctrl+D).

        With one row selected, the cell above is copied down into it.
        """
        if self.state() == QAbstractItemView.State.EditingState:
            return False  # the key belongs to the cell being typed in
        cells = self.selected_cells()
        if not cells:
            return False
        model = self.table_model
        by_column: dict[int, list[int]] = {}
        for row, column in cells:
            by_column.setdefault(column, []).append(row)
        values: dict[tuple[int, int], object] = {}
        for column, rows in by_column.items():
            if model.columns[column].computed:
                continue
            rows.sort()
            source = rows[0] if len(rows) > 1 else rows[0] - 1
            if source < 0:
                continue
            value = model.value(source, column)
            for row in rows:
                if row != source:
                    values[(row, column)] = value
        if not values:
            self.status("Fill down: select a range with the value to copy at its top")
            return False
        if model.set_cells(values, label="Fill down") is None:
            self.status(f"Filled down {len(values)} cell{'s' if len(values) != 1 else ''}")
            return True
        return False

    def clear_cells(self) -> bool:
        """Delete key: empty the optional cells selected (second altitude)."""
        model = self.table_model
        cells = self.selected_cells()
        clearable = {(r, c): None for r, c in cells if model.columns[c].key in OPTIONAL_FIELDS}
        if not clearable:
            self.status("Only optional cells (Altitude 2) can be emptied; "
                        "to delete scenarios use Scenario ▸ Delete")
            return False
        if model.set_cells(clearable, label="Clear cells") is None:
            self.status(f"Cleared {len(clearable)} cell{'s' if len(clearable) != 1 else ''}")
            return True
        return False

    def _show_refusal(self, row: int, column: int, message: str) -> None:
        self._refusals += 1
        self.status(f"Refused: {message}")
        index = self.table_model.index(row, column)
        if not index.isValid():
            return
        rect = self.visualRect(index)
        if rect.isValid():
            QToolTip.showText(self.viewport().mapToGlobal(rect.bottomLeft()), message, self.viewport(), rect, 8000)
