"""The main window: the scenario table, the live views, the bid, menus and files."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import TYPE_CHECKING, Callable

from PySide6.QtCore import QByteArray, QItemSelectionModel, QRect, QSettings, Qt, QTimer
from PySide6.QtGui import QAction, QActionGroup, QCloseEvent, QGuiApplication, QKeySequence
from PySide6.QtWidgets import (
    QAbstractItemView,
    QDockWidget,
    QFileDialog,
    QLabel,
    QMainWindow,
    QMenu,
    QMessageBox,
    QScrollArea,
    QTabWidget,
    QToolBar,
    QUndoView,
    QWidget,
)

from .. import __version__
from ..core.evaluation import DEFAULT_RESOLUTION
from ..core.plan_error import PlanError
from ..core.presets import PRESETS
from ..project import commands as cmd
from ..project.project import Project
from ..project.scenario import MAX_NAME, Scenario, unique_name
from ..project.table import TERRAIN_KEY, ProjectDocument
from ..project.terrain import project_dem, terrain_path
from ..terrain.evaluate import TerrainFigures
from ..resources import example_project_path, example_project_paths
from .job_panel import JobPanel
from .bid_editor import BidInputsEditor
from .files import Dialogs, ProjectFiles
from .help import ABOUT_HTML, HelpDialog
from .models.scenario_table import ScenarioTableModel
from .models.undo import ProjectEditor
from .proposal_export import ProposalExporter
from .sigma_grid_export import SigmaGridExporter
from .shortcuts import SHORTCUTS
from .table_view import ScenarioTableView
from .block_actions import BlockActions
from .export_progress import CANCELLED as EXPORT_CANCELLED, ExportJob, step_words
from .comparison import ComparisonActions
from .views.cost_chart import ChartPoint, CostAccuracyChart
from .views.lazy_tab import LazyTab
from .views.panel import ScenarioViewsPanel
from .views.terrain_map import TerrainMapView
from .views.whatif import WhatIfView

if TYPE_CHECKING:
    from .search_dialog import SearchDialog

ORGANISATION = "StereoRadarPlanner"
APPLICATION = "planner-gui"
DEFAULT_SIZE = (1500, 950)
"""The first window's size where the screen has room; a smaller screen's available area otherwise."""
FRAME_ALLOWANCE = (16, 40)
EXAMPLE_TITLES = {"gems-1975.json": "The Paper's &GEMS Cases (1975)",
                  "terrain-jacksboro.json": "&Jacksboro, Tennessee: Terrain From a DEM"}
"""File ▸ Open Example's words for the bundled projects (others show their file name)."""
MIN_TABLE_ROWS = 6
"""Table rows the window keeps visible however the docks are dragged (and on a 1366×768 screen)."""
CHART_AFTER_VIEWS_S = 0.02
"""The chart's refresh waits this long after the views' last pass: that pass's paint comes in the next turn of
the event loop, and the chart's refresh and paint in the same turn held the UI thread 17 ms (issue 24)."""


def safe_file_stem(name: str, fallback: str = "bid") -> str:
    """``name`` as a file name on every system: no path separators, reserved or control characters."""
    cleaned = "".join("_" if ch in '<>:"/\\|?*' or ord(ch) < 32 else ch for ch in name).strip(" .")
    return cleaned[:120] or fallback


def app_settings() -> QSettings:
    """The user's settings (an INI file; tests redirect it with QSettings.setPath)."""
    return QSettings(QSettings.Format.IniFormat, QSettings.Scope.UserScope, ORGANISATION, APPLICATION)



class MainWindow(QMainWindow):
    """One project in one window.

    Parameters
    ----------
    project_path : path or None
        The file to open; None opens the bundled example project.
    settings : QSettings, optional
        Where window layout and recent files are kept (default: the user's).
    dialogs : Dialogs, optional
        Who answers questions (tests pass a scripted one).
    autosave_dir : path, optional
        Where autosaves go (default: the user's state folder).
    recover : bool
        Offer to recover an autosave left by a crash before opening anything.
    """

    def __init__(self, project_path: str | Path | None = None, *, settings: QSettings | None = None,
                 dialogs: Dialogs | None = None, autosave_dir: Path | None = None,
                 recover: bool = True) -> None:
        super().__init__()
        self.setObjectName("MainWindow")
        self.settings = settings if settings is not None else app_settings()
        self.dialogs = dialogs if dialogs is not None else Dialogs(self)
        self.document = ProjectDocument(Project())
        self.editor = ProjectEditor(self.document, self)
        self.undo_stack = self.editor.undo_stack
        self.model = ScenarioTableModel(self.editor, self)
        self.table = ScenarioTableView(self.model)
        self.table.status = self.show_status
        self.setCentralWidget(self.table)
        self.files = ProjectFiles(self.editor, self.settings, self.dialogs, autosave_dir, self)
        self.files.status.connect(self.show_status)
        self.files.path_changed.connect(self._update_title)
        self.files.path_changed.connect(self._follow_project_file)
        self.files.opened.connect(self._after_open)
        # An autosave failure stays in view until an autosave works again (not 10 s of status bar).
        self.autosave_warning = QLabel()
        self.autosave_warning.setObjectName("autosaveWarning")
        self.autosave_warning.setStyleSheet("color: #b00020; font-weight: bold;")
        self.autosave_warning.setWordWrap(False)
        self.autosave_warning.hide()
        self.statusBar().addPermanentWidget(self.autosave_warning)
        self.files.autosave_problem.connect(self._show_autosave_problem)
        self.undo_stack.cleanChanged.connect(self._update_title)
        self.editor.refused.connect(self._show_refused)
        self.model.edit_accepted.connect(lambda _row, _column, text: self.show_status(text))
        self.model.terrain_ready.connect(self._show_terrain_figures)
        self.document.name_changed.connect(self._update_title)
        self.export_job: ExportJob | None = None  # the Excel export's worker and progress box
        self.search_dialog: SearchDialog | None = None
        self._shown: tuple[int | None, Scenario | None] | None = None

        self._build_views()
        self._build_actions()
        self._build_menus()
        self._build_toolbar()

        self._views_due = False
        self._views_timer = QTimer(self)
        self._views_timer.setSingleShot(True)
        self._views_timer.setInterval(0)
        self._views_timer.timeout.connect(self._refresh_views)
        self._chart_timer = QTimer(self)
        self._chart_timer.setSingleShot(True)
        self._chart_timer.setInterval(30)
        self._chart_timer.timeout.connect(self._refresh_chart)
        for signal in (self.model.rowsInserted, self.model.rowsRemoved, self.model.rowsMoved,
                       self.model.modelReset):
            signal.connect(self._model_changed)
        # A cell's value enables or disables no action: its views and the chart follow, on their timers.
        self.model.dataChanged.connect(self._data_changed)
        self.table.selectionModel().currentChanged.connect(self._current_changed)
        self.table.selectionModel().selectionChanged.connect(self._update_actions)
        self.document.bid_changed.connect(self._views_changed)

        self.fit_to_screen()
        self._restore_layout()
        self._open_initial(project_path, recover)

    # Building ------------------------------------------------------------------------

    def _build_views(self) -> None:
        self.views_panel = ScenarioViewsPanel()
        self._terrain_map_due = False
        self._terrain_map_timer = QTimer(self)  # the next event-loop turn: not in the views' redraw
        self._terrain_map_timer.setSingleShot(True)
        self._terrain_map_timer.setInterval(0)
        self._terrain_map_timer.timeout.connect(self._show_terrain_map)
        self.views_panel.rendered.connect(self._terrain_map_timer.start)
        self._chart_waits = False
        """The chart's refresh came while the views were drawn: it runs after them (`_refresh_chart`)."""
        self.views_panel.rendered.connect(self._chart_after_views)
        # The views' summary reads the table's cached statistics: one evaluation per edit, not two.
        self.views_panel.evaluator.statistics_source = self.document.summaries.statistics
        views: QWidget = self.views_panel
        self.cost_chart = CostAccuracyChart()
        self.cost_chart.scenario_clicked.connect(self.select_row)
        chart: QWidget = self.cost_chart
        self.bid_editor = BidInputsEditor(self.editor)
        self.bid_editor.status = self.show_status

        self.views_dock = self._dock("Selected scenario", "ViewsDock", views, Qt.DockWidgetArea.BottomDockWidgetArea)
        side = QTabWidget()
        side.setObjectName("SideTabs")
        side.addTab(chart, "Cost vs accuracy")
        bid_scroll = QScrollArea()  # the form scrolls rather than making the dock (and so the window) taller
        bid_scroll.setWidgetResizable(True)
        bid_scroll.setFrameShape(QScrollArea.Shape.NoFrame)
        bid_scroll.setWidget(self.bid_editor)
        side.addTab(bid_scroll, "Bid")
        self.whatif = WhatIfView(self.editor)
        self.whatif.status.connect(self.show_status)
        self.whatif.dem_path = lambda: terrain_path(self.document.project, self.files.path)
        side.addTab(self.whatif, "What-if")
        self.terrain_map = TerrainMapView()
        self.terrain_map.figure_cache = self.document.terrain
        self.document.terrain.hold = self._holds_terrain
        self.document.terrain.processes = True  # not in the UI thread's interpreter (`project.terrain_process`)
        self.terrain_map.hovered.connect(self.show_status)
        side.addTab(self.terrain_map, "Terrain")
        self.job_panel = JobPanel(self.editor)  # SPEC §17: blocks, base, aircraft, sorties, days
        self.job_panel.status = self.show_status
        job_scroll = QScrollArea()
        job_scroll.setWidgetResizable(True)
        job_scroll.setFrameShape(QScrollArea.Shape.NoFrame)
        job_scroll.setWidget(self.job_panel)
        side.addTab(job_scroll, "Job")
        self.job_tab = job_scroll
        from .images_panel import ImagesPanel  # SPEC §20: images scenarios from the sensor presets

        self.images_panel = ImagesPanel(self.editor)
        self.images_panel.status = self.show_status
        images_scroll = QScrollArea()
        images_scroll.setWidgetResizable(True)
        images_scroll.setFrameShape(QScrollArea.Shape.NoFrame)
        images_scroll.setWidget(self.images_panel)
        side.addTab(images_scroll, "Satellite")
        self.images_tab = images_scroll
        self.history = QUndoView(self.undo_stack)
        self.history.setEmptyLabel("Opened")
        side.addTab(self.history, "History")
        self.side_tabs = side
        # A hidden tab draws nothing (issue 24, item 16): each catches up when it becomes the current one.
        side.currentChanged.connect(self._side_tab_shown)
        self.side_dock = self._dock("Cost and bid", "SideDock", side, Qt.DockWidgetArea.BottomDockWidgetArea)
        self._default_dock_layout()

    def _side_tab_shown(self, _index: int) -> None:
        current = self.side_tabs.currentWidget()
        if isinstance(current, QScrollArea):  # the Job and Satellite panels scroll
            current = current.widget()
        if isinstance(current, LazyTab):
            current.catch_up()

    def _default_dock_layout(self) -> None:
        # The table keeps the full width on top; the views and the cost chart share the bottom,
        # leaving the table room for its rows (at least MIN_TABLE_ROWS of them).
        self.splitDockWidget(self.views_dock, self.side_dock, Qt.Orientation.Horizontal)
        width = self.width()
        self.resizeDocks([self.views_dock, self.side_dock], [width * 9 // 13, width * 4 // 13],
                         Qt.Orientation.Horizontal)
        menus = self.menuBar().sizeHint().height() + 40 + self.statusBar().sizeHint().height()  # + the toolbar
        room = self.height() - menus - self.table_height_for(MIN_TABLE_ROWS)
        self.resizeDocks([self.views_dock], [max(200, min(600, room))], Qt.Orientation.Vertical)

    def _dock(self, title: str, name: str, widget: QWidget, area: Qt.DockWidgetArea) -> QDockWidget:
        dock = QDockWidget(title, self)
        dock.setObjectName(name)
        dock.setWidget(widget)
        dock.setFeatures(QDockWidget.DockWidgetFeature.DockWidgetMovable
                         | QDockWidget.DockWidgetFeature.DockWidgetFloatable
                         | QDockWidget.DockWidgetFeature.DockWidgetClosable)
        self.addDockWidget(area, dock)
        return dock

    def _action(self, text: str, slot: Callable[[], object], shortcut=None, tip: str = "") -> QAction:
        action = QAction(text, self)
        if shortcut is not None:
            action.setShortcut(QKeySequence(shortcut))
        if tip:
            action.setStatusTip(tip)
            action.setToolTip(tip)
        action.triggered.connect(lambda _checked=False: self._guarded(slot))
        return action

    def _stack_button(self, name: str, slot: Callable[[], object], can_changed, text_changed) -> QAction:
        action = QAction(name, self)
        action.setEnabled(False)
        action.triggered.connect(lambda _checked=False: slot())
        can_changed.connect(action.setEnabled)
        text_changed.connect(lambda text: action.setToolTip(f"{name} {text}".strip()))
        return action

    def _menu_stack_action(self, name: str, slot: Callable[[], object], shortcut, can_changed,
                           text_changed) -> QAction:
        # As QUndoStack.createUndoAction's ("&Undo Edit …"), but through the window's undo/redo,
        # which select what changed and say it.
        action = QAction(name, self)
        action.setShortcut(QKeySequence(shortcut))
        action.setEnabled(False)
        action.triggered.connect(lambda _checked=False: slot())
        can_changed.connect(action.setEnabled)
        text_changed.connect(lambda text: action.setText(f"{name} {text}".strip()))
        return action

    def _build_actions(self) -> None:
        keys = QKeySequence.StandardKey
        self.new_action = self._action("&New", self.files.new, keys.New, "Start a new project")
        self.open_action = self._action("&Open…", lambda: self.files.open(), keys.Open, "Open a project file")
        self.save_action = self._action("&Save", self.files.save, keys.Save, "Save the project")
        self.save_as_action = self._action("Save &As…", self.files.save_as, keys.SaveAs,
                                           "Save the project under another name")
        self.export_action = self._action("&Export Bid to Excel…", self.export_bid, "Ctrl+E",
                                          "Write the bid workbook (live formulas) for all scenarios")
        self.block_actions = BlockActions(self)
        self.proposal_exporter = ProposalExporter(self)
        self.sigma_grid_exporter = SigmaGridExporter(self)
        self.export_pdf_action = self._action("Export Bid as &PDF…", self.proposal_exporter.export, None,
                                              "Write the proposal (Summary, offered option, options compared)")
        self.quit_action = self._action("&Quit", self.close, keys.Quit, "Close the planner")
        self.undo_action = self._menu_stack_action("&Undo", self.undo, keys.Undo, self.undo_stack.canUndoChanged,
                                                   self.undo_stack.undoTextChanged)
        self.redo_action = self._menu_stack_action("&Redo", self.redo, keys.Redo, self.undo_stack.canRedoChanged,
                                                   self.undo_stack.redoTextChanged)
        # The toolbar's buttons keep a short name (the menu's say what they undo; so do their tooltips),
        # so that the toolbar does not change width with every edit.
        self.undo_button = self._stack_button("Undo", self.undo, self.undo_stack.canUndoChanged,
                                              self.undo_stack.undoTextChanged)
        self.redo_button = self._stack_button("Redo", self.redo, self.undo_stack.canRedoChanged,
                                              self.undo_stack.redoTextChanged)
        self.add_action = self._action("&Add Scenario", self.add_scenario, "Ctrl+Shift+N",
                                       "Add a scenario below the current one")
        self.duplicate_action = self._action("D&uplicate Scenarios", self.duplicate_scenarios, "Ctrl+Shift+D",
                                             "Copy the selected scenarios")
        self.delete_action = self._action("De&lete Scenarios", self.delete_scenarios, "Ctrl+Shift+Del",
                                          "Delete the selected scenarios")
        self.move_up_action = self._action("Move &Up", lambda: self.move_current(-1), "Ctrl+Shift+Up",
                                           "Move the current scenario up")
        self.move_down_action = self._action("Move Do&wn", lambda: self.move_current(1), "Ctrl+Shift+Down",
                                             "Move the current scenario down")
        self.preset_actions = {
            name: self._action(f"{name.capitalize()} budget", lambda n=name: self.apply_preset(n), None,
                               f"Set σR, σ across, σ vertical and σψ of the selected rows to the paper's "
                               f"{name} budget")
            for name in ("realistic", "average", "optimistic")
        }
        self.requirement_action = self._action(
            "Set &Requirement From a Standard…", self.ask_requirement, None,
            "Set the required σz of the selected rows from a contour interval, RMSEz, LE90 or LE95")
        self.offer_action = self._action(
            "&Offer to the Client", self.offer_current_scenario, None,
            "Make the current scenario the bid's offered option: the PDF, the workbook and the command line "
            "all offer it")
        self.check_action = self._action(
            "Check by &Simulation…", self.check_by_simulation, SHORTCUTS["check"],
            "Check the current scenario's σz by a Monte Carlo of the exact geometry (SPEC §15)")
        self.search_action = self._action(
            "Find &Cheapest Plan…", self.find_cheapest_plan, SHORTCUTS["search"],
            "Search modes, altitudes, spacings and coverage for the cheapest plan that meets the requirement")
        self.whatif_action = self._action(
            "&What-if Map…", self.show_whatif, SHORTCUTS["whatif"],
            "Map the block's share within the requirement, the mean σz or the bid over two inputs of the scenario")
        self.help_action = self._action("&Getting Started and the Model", self.show_help, keys.HelpContents,
                                        "First steps, then the equations the planner uses and what it assumes")
        self.about_action = self._action("&About", self.show_about)
        self.reset_layout_action = self._action("Reset &Layout", self.reset_layout)
        self.comparison = ComparisonActions(self)

    def _build_menus(self) -> None:
        bar = self.menuBar()
        file_menu = bar.addMenu("&File")
        file_menu.addActions([self.new_action, self.open_action])
        self.example_menu = QMenu("Open E&xample", self)
        for path in example_project_paths():
            action = self.example_menu.addAction(EXAMPLE_TITLES.get(path.name, path.stem))
            action.setStatusTip(f"The bundled example {path.name}: Save As keeps your changes elsewhere")
            action.triggered.connect(lambda _c=False, p=path: self._guarded(lambda: self.open_example(p)))
        file_menu.addMenu(self.example_menu)
        self.recent_menu = QMenu("Open &Recent", self)
        file_menu.addMenu(self.recent_menu)
        self.files.recent_changed.connect(self._fill_recent_menu)
        self._fill_recent_menu()
        file_menu.addActions([self.save_action, self.save_as_action])
        file_menu.addSeparator()
        file_menu.addAction(self.export_action)
        file_menu.addAction(self.export_pdf_action)
        file_menu.addSeparator()
        file_menu.addActions([self.block_actions.import_action, self.block_actions.edit_action,
                              self.block_actions.terrain_action, self.block_actions.remove_terrain_action,
                              self.block_actions.remove_action,
                              self.block_actions.export_action, self.sigma_grid_exporter.action])
        file_menu.addSeparator()
        file_menu.addAction(self.quit_action)

        edit_menu = bar.addMenu("&Edit")
        edit_menu.addActions([self.undo_action, self.redo_action])
        edit_menu.addSeparator()
        table = self.table
        edit_menu.addActions([table.cut_action, table.copy_action, table.paste_action, table.fill_down_action,
                              table.clear_action, table.select_all_action])

        scenario_menu = bar.addMenu("&Scenario")
        scenario_menu.addActions([self.add_action, self.duplicate_action, self.delete_action])
        scenario_menu.addSeparator()
        scenario_menu.addActions([self.move_up_action, self.move_down_action])
        scenario_menu.addSeparator()
        presets = scenario_menu.addMenu("Error Budget &Preset")
        presets.addActions(list(self.preset_actions.values()))
        scenario_menu.addAction(self.requirement_action)
        scenario_menu.addAction(self.offer_action)
        scenario_menu.addAction(self.check_action)
        scenario_menu.addAction(self.search_action)
        scenario_menu.addAction(self.comparison.compare_action)
        scenario_menu.addAction(self.whatif_action)

        view_menu = bar.addMenu("&View")
        view_menu.addAction(self.views_dock.toggleViewAction())
        view_menu.addAction(self.side_dock.toggleViewAction())
        view_menu.addSeparator()
        resolution_menu = view_menu.addMenu("Heatmap &Resolution")
        group = QActionGroup(self)
        saved = self.settings.value("views/resolution", self.views_panel.resolution())
        try:
            chosen = int(saved)
        except (TypeError, ValueError):
            chosen = self.views_panel.resolution()
        for grid in (128, 256, 512, 1024):
            action = resolution_menu.addAction(f"{grid} × {grid}")
            action.setCheckable(True)
            action.setChecked(grid == chosen)
            action.triggered.connect(lambda _c=False, g=grid: self.set_view_resolution(g))
            group.addAction(action)
        if chosen in (128, 256, 512, 1024):
            self.views_panel.set_resolution(chosen)
        view_menu.addAction(self.comparison.shared_scale_action)
        view_menu.addAction(self.reset_layout_action)

        help_menu = bar.addMenu("&Help")
        help_menu.addActions([self.help_action, self.about_action])

        self.table.setContextMenuPolicy(Qt.ContextMenuPolicy.ActionsContextMenu)
        self.table.addActions([self.add_action, self.duplicate_action, self.delete_action,
                               self.move_up_action, self.move_down_action])
        for action in (self.undo_action, self.redo_action):
            self.addAction(action)

    def _build_toolbar(self) -> None:
        toolbar = QToolBar("Main", self)
        toolbar.setObjectName("MainToolbar")
        toolbar.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextOnly)
        toolbar.addActions([self.new_action, self.open_action, self.save_action])
        toolbar.addSeparator()
        toolbar.addActions([self.undo_button, self.redo_button])
        toolbar.addSeparator()
        toolbar.addActions([self.add_action, self.duplicate_action, self.delete_action,
                            self.move_up_action, self.move_down_action])
        toolbar.addSeparator()
        toolbar.addActions(list(self.preset_actions.values()))
        toolbar.addSeparator()
        toolbar.addAction(self.export_action)
        self.addToolBar(toolbar)

    def _fill_recent_menu(self) -> None:
        self.recent_menu.clear()
        files = self.files.recent_files()
        for number, path in enumerate(files, start=1):
            action = self.recent_menu.addAction(f"&{number} {Path(path).name}")
            action.setStatusTip(path)
            action.triggered.connect(lambda _c=False, p=path: self._guarded(lambda: self.files.open(p)))
        if files:
            self.recent_menu.addSeparator()
            self.recent_menu.addAction("Clear List", self.files.clear_recent)
        self.recent_menu.setEnabled(bool(files))

    # Startup, title, layout ------------------------------------------------------------

    def _open_initial(self, project_path: str | Path | None, recover: bool) -> None:
        # Each of these emits ``files.opened``: `_after_open` selects, shows and enables.
        if recover and self.files.offer_recovery():
            return
        if project_path is not None and Path(project_path).resolve() != example_project_path().resolve():
            if self.files.open(project_path, ask=False):
                return
        self.files.open_example(example_project_path())

    def open_example(self, path: Path) -> bool:
        """File ▸ Open Example: a bundled project, after asking to save this one's changes."""
        return self.files.maybe_save() and self.files.open_example(path)

    def undo(self) -> None:
        """Undo one step, select the cells it changed and say what was undone."""
        self._step(self.undo_stack.canUndo(), self.undo_stack.undoText(), self.undo_stack.undo, "Undid")

    def redo(self) -> None:
        """Redo one step, select the cells it changed and say what was redone."""
        self._step(self.undo_stack.canRedo(), self.undo_stack.redoText(), self.undo_stack.redo, "Redid")

    def _step(self, possible: bool, text: str, step: Callable[[], None], verb: str) -> None:
        if not possible:
            self.show_status(f"Nothing to {'undo' if verb == 'Undid' else 'redo'}")
            return
        changed = self._watch_changes(step)
        self.model.clear_refusals()  # an old refusal is about a value that is no longer there
        if changed:
            self.table.select_cells(changed)
        self.show_status(f"{verb}: {text}")

    def _watch_changes(self, step: Callable[[], None]) -> list[tuple[int, int]]:
        """Run ``step`` and return the model cells (row, column) it changed, or inserted/moved to."""
        document = self.document
        cells: list[tuple[int, int]] = []
        column = max(self.table.currentIndex().column(), 0)

        def changed(rows: list[int], fields: set[str]) -> None:
            columns = sorted(self.model.column_of(f) for f in fields if f in {c.key for c in self.model.columns})
            cells.extend((row, c) for row in rows for c in (columns or [column]))

        def inserted(first: int, last: int) -> None:
            cells.extend((row, column) for row in range(first, last + 1))

        def removed(first: int, _last: int) -> None:
            cells.append((min(first, len(document) - 1), column))

        def moved(_source: int, destination: int) -> None:
            cells.append((destination, column))

        listeners = ((document.cells_changed, changed), (document.inserted, inserted),
                     (document.removed, removed), (document.moved, moved))
        for event, listener in listeners:
            event.connect(listener)
        try:
            step()
        finally:
            for event, listener in listeners:
                event.disconnect(listener)
        return [cell for cell in dict.fromkeys(cells) if 0 <= cell[0] < len(document)]

    def _after_open(self) -> None:
        """Another project in the window: its first row selected, its views drawn afresh, its actions
        enabled, a terrain project on its Terrain tab (the map no longer the previous project's)."""
        self._update_title()
        self._shown = None
        self.whatif.forget()
        if self.search_dialog is not None:  # its plans and its base were the previous project's
            self.search_dialog.shutdown()
            self.search_dialog.close()
        if terrain_path(self.document.project, self.files.path) is not None:  # a terrain project opens on its map
            self.side_tabs.setCurrentWidget(self.terrain_map)
        elif self.document.project.images and not self.document.project.scenarios:  # satellite only
            self.side_tabs.setCurrentWidget(self.images_tab)
        elif self.side_tabs.currentWidget() is self.terrain_map:
            self.side_tabs.setCurrentWidget(self.cost_chart)
        if self.model.rowCount():
            self.table.select_rows(0)
        self._update_actions()
        self._views_changed()
        self._chart_timer.start()

    def _show_refused(self, message: str) -> None:
        self.show_status(f"Refused: {message}")

    def _current_changed(self, *_args) -> None:
        self._views_changed()

    def _update_title(self, *_args) -> None:
        self.setWindowTitle(f"{self.files.display_name()}[*] — {self.document.project.name} — "
                            "Stereo Radar Flight Planner")
        self.setWindowModified(self.files.modified)

    def table_height_for(self, rows: int) -> int:
        """Pixels the table needs to show its header and ``rows`` rows (and a horizontal scroll bar)."""
        table = self.table
        return (table.horizontalHeader().sizeHint().height() + rows * table.verticalHeader().defaultSectionSize()
                + table.horizontalScrollBar().sizeHint().height() + 2 * table.frameWidth())

    def fit_to_screen(self) -> None:
        """Size the window to `DEFAULT_SIZE` or the screen's available area, whichever is smaller,
        centred on it, with the docks sized so that the table shows `MIN_TABLE_ROWS` rows."""
        screen = self.screen() or QGuiApplication.primaryScreen()
        available = screen.availableGeometry() if screen is not None else QRect(0, 0, *DEFAULT_SIZE)
        # The title bar and borders are not known before the window is shown: leave room for a usual one.
        width = min(DEFAULT_SIZE[0], available.width() - FRAME_ALLOWANCE[0])
        height = min(DEFAULT_SIZE[1], available.height() - FRAME_ALLOWANCE[1])
        self.resize(width, height)
        self.move(available.x() + (available.width() - width) // 2,
                  available.y() + max(0, (available.height() - height - FRAME_ALLOWANCE[1]) // 2))
        self.table.setMinimumHeight(self.table_height_for(MIN_TABLE_ROWS))
        self._default_dock_layout()

    def _restore_layout(self) -> None:
        geometry = self.settings.value("window/geometry")
        state = self.settings.value("window/state")
        if isinstance(geometry, QByteArray) and not geometry.isEmpty():
            self.restoreGeometry(geometry)
        if isinstance(state, QByteArray) and not state.isEmpty():
            self.restoreState(state)

    def save_layout(self) -> None:
        self.settings.setValue("window/geometry", self.saveGeometry())
        self.settings.setValue("window/state", self.saveState())
        self.settings.sync()

    def set_view_resolution(self, grid: int) -> None:
        """Samples per axis of the views' grids (remembered between runs)."""
        self.views_panel.set_resolution(grid)
        self.settings.setValue("views/resolution", grid)
        self.show_status(f"Heatmap resolution {grid} × {grid}")

    def resizeEvent(self, event) -> None:  # noqa: N802
        """A taller window gives the extra height to the views, not to the table (QMainWindow's central
        widget takes it all, crushing the views until View ▸ Reset Layout); a shorter one takes it from the
        views down to the table's `MIN_TABLE_ROWS`."""
        super().resizeEvent(event)
        grown = event.size().height() - event.oldSize().height()
        dock = self.views_dock
        if event.oldSize().height() <= 0 or grown == 0 or dock.isFloating() or not dock.isVisible():
            return
        self.resizeDocks([dock], [max(120, dock.height() + grown)], Qt.Orientation.Vertical)

    def reset_layout(self) -> None:
        for dock in (self.views_dock, self.side_dock):
            dock.setFloating(False)
            self.addDockWidget(Qt.DockWidgetArea.BottomDockWidgetArea, dock)
            dock.show()
        self._default_dock_layout()

    def closeEvent(self, event: QCloseEvent) -> None:  # noqa: N802
        if self.export_job is not None and self.export_job.running:
            self.show_status("Wait for the Excel export to finish")
            event.ignore()
            return
        if self.proposal_exporter.running:  # its worker reads the project and writes the file
            self.show_status("Wait for the PDF export to finish")
            event.ignore()
            return
        if not self.files.maybe_save():
            event.ignore()
            return
        self.files.release()
        self.save_layout()
        self.views_panel.shutdown()
        self.terrain_map.shutdown()
        self.whatif.shutdown()
        self.sigma_grid_exporter.cancel.set()
        self.sigma_grid_exporter.wait(5_000)
        if self.search_dialog is not None:
            self.search_dialog.shutdown()
            self.search_dialog.close()
        self.document.terrain.clear_queue()
        self.model.summaries.clear_queue()
        event.accept()

    def show_status(self, text: str) -> None:
        self.statusBar().showMessage(text, 10_000)

    def _show_autosave_problem(self, text: str) -> None:
        self.autosave_warning.setText("⚠ Autosave failed" if text else "")
        self.autosave_warning.setToolTip(text)
        self.autosave_warning.setVisible(bool(text))

    def _guarded(self, slot: Callable[[], object]) -> None:
        """Actions catch at their own boundary: bad input gives a dialog, not a crash."""
        try:
            slot()
        except PlanError as error:
            self.dialogs.error("Cannot do that", self.editor.describe(error))
        except OSError as error:
            self.dialogs.error("File error", str(error))

    # Views -------------------------------------------------------------------------------

    def current_row(self) -> int | None:
        """The model row (the scenario's index in the file) of the current cell, or None."""
        row = self.table.current_source_row()
        if row is not None and row < self.model.rowCount():
            return row
        return None

    def select_row(self, row: int) -> None:
        if 0 <= row < self.model.rowCount():
            self.table.select_rows(row)
            self.table.scrollTo(self.table.cell_index(row, 0), QAbstractItemView.ScrollHint.PositionAtCenter)

    def _model_changed(self, *args) -> None:
        self._data_changed()
        self._update_actions()

    def _data_changed(self, *_args) -> None:
        self._views_changed()
        self._chart_timer.start()

    def _views_changed(self, *_args) -> None:
        self._views_due = True  # the terrain's worker waits from now, before the views even ask (`_holds_terrain`)
        self._views_timer.start()

    def _holds_terrain(self) -> bool:
        """While the views are due or drawn, the terrain figures' worker waits: an edit's views come first
        (read from the worker's thread: two Python booleans)."""
        return self._views_due or self.views_panel.busy

    def _refresh_views(self) -> None:
        try:
            self._show_views()
        finally:
            self._views_due = False  # the panel says when it is busy from here
            if not self.views_panel.busy:  # nothing to draw after all: a waiting chart need not wait
                self._chart_after_views()

    def _show_views(self) -> None:
        row = self.current_row()
        scenario = None if row is None else self.document.scenarios[row]
        self.bid_editor.show_scenario(scenario)
        bid, located = self.document.project.bid, self.document.project.block
        if self._shown == (row, scenario, bid, located):
            return
        self._shown = (row, scenario, bid, located)
        self.views_panel.set_block(bid, located)
        self.views_panel.show_scenario(scenario)
        # The terrain map (half a second over a DEM) starts once the views are drawn: they take the cores first.
        self._terrain_map_due = True
        self.whatif.show_scenario(row, scenario, bid, located)
        self._show_terrain_figures()  # and the chart, on its timer: the panel's worker starts first

    def _show_terrain_map(self) -> None:
        if self._terrain_map_due:
            self._terrain_map_due = False
            self.terrain_map.show_scenario(self.document.project, self.files.path, self.current_row())

    def _follow_project_file(self) -> None:
        self.document.project_file = self.files.path  # the DEM's path is relative to it
        self._show_terrain_figures()

    def _show_terrain_figures(self) -> None:
        self._chart_timer.start()  # the chart's points are the terrain figures in a DEM project
        column = self.model.column_of(TERRAIN_KEY)
        hidden = terrain_path(self.document.project, self.files.path) is None
        if self.table.isColumnHidden(column) != hidden:  # the table lays its columns out again on each call
            self.table.setColumnHidden(column, hidden)
        row = self.current_row()
        self.views_panel.set_terrain(None if row is None else self.document.terrain_figures(row))

    def _refresh_chart(self) -> None:
        """One point a row; in a DEM project its σz, share within the requirement and stereo over the
        terrain (the figures the Terrain column shows, from the terrain cache), the flat ones until ready.

        Not while the views are due or drawn: it waits for them (its 8 ms and its paint in the same turn of
        the event loop as a view's pass held the UI thread 20–40 ms)."""
        if self._views_due or self.views_panel.busy:
            self._chart_waits = True
            return
        if self.views_panel.drawn_within(CHART_AFTER_VIEWS_S):  # their last paint first: with the chart's, 17 ms
            self._chart_timer.start()
            return
        points = []
        over_terrain = terrain_path(self.document.project, self.files.path) is not None
        shown = self.cost_chart.points
        for row in range(self.model.rowCount()):
            summary, scenario = self.model.summary(row), self.document.scenarios[row]
            if summary is None:  # computed in the table's worker: the row's last point until then
                points.append(shown[row] if len(shown) == self.model.rowCount() else _no_point(scenario))
                continue
            mean, share, stereo = summary.mean_sigma_z_m, summary.share_within_requirement, summary.stereo_share
            figures = self.document.terrain_figures(row) if over_terrain else None
            if isinstance(figures, TerrainFigures):
                mean, share = figures.mean_sigma_z_m, figures.share_within_requirement
                stereo = max(0.0, 1.0 - figures.share_shadow - figures.share_layover - figures.share_no_stereo)
            points.append(ChartPoint(scenario.name, mean, summary.relative_cost, summary.bid_total,
                                     scenario.required_sigma_z_m, share, stereo))
        self.cost_chart.set_points(points, self.current_row(), self.document.project.bid.currency,
                                   basis="the terrain" if over_terrain else "the region")

    def _chart_after_views(self) -> None:
        if self._chart_waits:
            self._chart_waits = False
            self._chart_timer.start()

    def _update_actions(self, *_args) -> None:
        rows = self.table.selected_rows()
        count = self.model.rowCount()
        current = self.current_row()
        has = bool(rows) and count > 0
        self.duplicate_action.setEnabled(has)
        self.delete_action.setEnabled(has)
        in_file_order = self.table.proxy.sortColumn() < 0  # moving a row means nothing in a sorted view
        self.move_up_action.setEnabled(in_file_order and current is not None and current > 0)
        self.move_down_action.setEnabled(in_file_order and current is not None and current < count - 1)
        for action in (*self.preset_actions.values(), self.requirement_action):
            action.setEnabled(has)
        self.offer_action.setEnabled(current is not None)

    # Scenario commands ---------------------------------------------------------------

    def offer_current_scenario(self) -> None:
        """Scenario ▸ Offer to the Client: the bid's offered option (``selected_scenario``) is the current row,
        one undo step.  The exports and the command line offer it (SPEC §21: one offer for every route)."""
        row = self.current_row()
        if row is None:
            return
        name = self.document.project.scenarios[row].name
        old = self.document.project.bid.selected_scenario
        if old == name:
            self.show_status(f"“{name}” is already the offered option")
            return
        error = self.editor.submit(cmd.SetBid("selected_scenario", old, name, label="Offer to the Client"))
        if error is not None:
            self.dialogs.error("Cannot offer the scenario", self.editor.describe(error))
        else:
            self.show_status(f"The bid offers “{name}”")

    def offer_note(self, project, offered: int | None) -> tuple[str, str]:  # noqa: ANN001 - a Project snapshot
        """(what the export offered, a warning or "") for the status bar and a dialog: the offer is said
        explicitly, and a warning when it misses the requirement over the block (SPEC §21)."""
        if offered is None or not 0 <= offered < len(project.scenarios):  # images scenarios only: no flown offer
            return "", ""
        from ..core.evaluation import evaluate
        from ..project.bidding import block_result

        scenario = project.scenarios[offered]
        how = ("the bid's offered option" if project.bid.selected_scenario.strip() == scenario.name
               else "the cheapest that meets the requirement")
        share = block_result(scenario, evaluate(scenario, DEFAULT_RESOLUTION), project.bid,
                             project.block).share_within_requirement
        note = f"offering {offered + 1}. {scenario.name} ({how})"
        if share < 1.0:
            return note, (f"The offered option “{scenario.name}” meets the requirement on only "
                          f"{share * 100:.1f} % of the block. Choose another with Scenario ▸ Offer to the Client, "
                          "or state the shortfall to the client.")
        return note, ""

    def _unique_name(self, base: str) -> str:
        return unique_name(base, {s.name for s in self.document.scenarios})

    def add_scenario(self) -> None:
        current = self.current_row()
        row = len(self.document) if current is None else current + 1
        template = self.document.scenarios[current] if current is not None else Scenario.create()
        scenario = template.with_changes(name=self._unique_name("New scenario"))
        if self.editor.submit(cmd.InsertScenarios((row,), (scenario,), "Add scenario")) is None:
            self.select_row(row)
            self.show_status(f"Added scenario {row + 1}")

    def duplicate_scenarios(self) -> None:
        rows = self.table.selected_rows()
        if not rows:
            return
        copies = tuple(self.document.scenarios[r].with_changes(
            name=self._unique_name(self.document.scenarios[r].name[:MAX_NAME - 13] + " (copy)")) for r in rows)
        first = rows[-1] + 1
        targets = tuple(range(first, first + len(copies)))
        if self.editor.submit(cmd.InsertScenarios(targets, copies, "Duplicate scenarios")) is None:
            self.table.select_rows(targets[0], targets[-1])
            self.show_status(f"Duplicated {len(copies)} scenario{'s' if len(copies) > 1 else ''}")

    def delete_scenarios(self) -> None:
        rows = self.table.selected_rows()
        if not rows:
            return
        if self.editor.submit(cmd.RemoveScenarios(tuple(rows), "Delete scenarios")) is None:
            self.show_status(f"Deleted {len(rows)} scenario{'s' if len(rows) > 1 else ''} (Undo brings them back)")
            if self.model.rowCount():
                self.select_row(min(rows[0], self.model.rowCount() - 1))

    def move_current(self, step: int) -> None:
        row = self.current_row()
        if row is None or not 0 <= row + step < self.model.rowCount():
            return
        column = self.table.currentIndex().column()
        if self.editor.submit(cmd.MoveScenario(row, row + step, "Move scenario")) is None:
            self.table.setCurrentIndex(self.table.cell_index(row + step, column))
            self.table.selectionModel().select(self.table.cell_index(row + step, column),
                                               QItemSelectionModel.SelectionFlag.ClearAndSelect)

    def apply_preset(self, name: str) -> None:
        rows = self.table.selected_rows()
        if not rows:
            self.show_status("Select the scenarios to set the error budget of")
            return
        fields = PRESETS[name].as_fields()
        cells = {(row, self.model.column_of(field)): value for row in rows for field, value in fields.items()}
        plural = "s" if len(rows) > 1 else ""
        if self.model.set_cells(cells, label=f"{name.capitalize()} budget ({len(rows)} scenario{plural})") is None:
            self.show_status(f"{name.capitalize()} error budget set for {len(rows)} "
                             f"scenario{'s' if len(rows) > 1 else ''}")

    def ask_requirement(self) -> None:
        from .requirement_dialog import RequirementDialog

        dialog = RequirementDialog(self)
        if dialog.exec() == RequirementDialog.DialogCode.Accepted and dialog.sigma_m() is not None:
            self.apply_requirement(dialog.sigma_m(), dialog.source())

    def check_by_simulation(self) -> None:
        """Run the Monte Carlo check of the current scenario in a dialog; its result goes on the profile."""
        from .check_dialog import CheckDialog

        row = self.current_row()
        if row is None:
            self.show_status("Select a scenario to check")
            return
        dialog = CheckDialog(self.document.scenarios[row], self)
        dialog.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        dialog.checked.connect(self.views_panel.profile.show_check)
        self.check_dialog = dialog
        dialog.show()

    def apply_requirement(self, sigma_m: float, source: str = "") -> None:
        """Set the required σz of the selected rows and the standard it came from (one undo step)."""
        rows = self.table.selected_rows()
        column = self.model.column_of("required_sigma_z_m")
        source_column = self.model.column_of("requirement_source")
        plural = "s" if len(rows) > 1 else ""
        cells = {(row, column): sigma_m for row in rows} | {(row, source_column): source for row in rows}
        if rows and self.model.set_cells(cells,
                                         label=f"Set requirement ({len(rows)} scenario{plural})") is None:
            self.show_status(f"Required σz {sigma_m:.2f} m for {len(rows)} scenario{'s' if len(rows) > 1 else ''}")

    def find_cheapest_plan(self) -> None:
        """Scenario ▸ Find Cheapest Plan…: search from the current scenario (or the first)."""
        from .search_dialog import SearchDialog

        if not self.document.scenarios:
            self.show_status("Add a flown scenario to search from (images scenarios state their images: nothing "
                             "to search)" if self.document.project.images else "Add a scenario to search from")
            return
        current = self.current_row()
        row = 0 if current is None else current
        if self.search_dialog is not None:  # one dialog at a time: the old one's search stops with it
            self.search_dialog.close()
            self.search_dialog.deleteLater()
        self.search_dialog = SearchDialog(self.document.scenarios[row], self.editor, row + 1, self,
                                          project_file=None if self.files.path is None else Path(self.files.path))
        self.search_dialog.show()

    def show_whatif(self) -> None:
        """Scenario ▸ What-if Map…: the What-if tab, for the current scenario."""
        self.side_dock.show()
        self.side_tabs.setCurrentWidget(self.whatif)

    # Export, help ----------------------------------------------------------------------

    def export_bid(self, path: str | None = None) -> bool:
        """Write the bid workbook off the UI thread, with a progress dialog."""
        try:
            from ..export.excel import export_workbook
        except (ImportError, SyntaxError) as error:  # a build without it, or a broken install
            self.dialogs.error("Excel export is not available",
                               f"This build of the planner cannot write Excel files ({error}).")
            return False
        if self.export_job is not None and self.export_job.running:
            self.show_status("An export is already running")
            return False
        if path is None:
            suggested = str(self.suggested_export_path())
            path, _ = QFileDialog.getSaveFileName(self, "Export bid to Excel", suggested, "Excel workbook (*.xlsx)")
            if not path:
                return False
        if not path.lower().endswith(".xlsx"):
            path += ".xlsx"
        project = copy.deepcopy(self.document.project)  # the worker reads a snapshot, never the live project
        project_file = self.files.path  # its DEM, read in the worker
        scenarios = len(project.scenarios)
        outcome: dict[str, tuple[str, str]] = {}

        def work(report: Callable[[int, int], None], cancelled: Callable[[], bool]) -> None:
            # The same offer as the command line's: the bid's offered option, else the cheapest compliant.
            offered = export_workbook(project, path, resolution=DEFAULT_RESOLUTION, progress=report,
                                      dem=project_dem(project, project_file), cancelled=cancelled,
                                      project_file=project_file)
            outcome["offer"] = self.offer_note(project, offered)

        def finished(reason: str) -> None:
            if reason == EXPORT_CANCELLED:
                self.show_status(f"Export cancelled: {path} was not written")
            elif reason:
                self.dialogs.error("Cannot export the bid", f"{path}\n\n{reason}")
                self.show_status("Export failed")
            else:
                note, warning = outcome.get("offer", ("", ""))
                self.show_status(f"Exported the bid to {path}" + (f", {note}" if note else ""))
                if warning:
                    self.dialogs.warning("The offered option misses the requirement", warning)

        self.export_job = ExportJob(self, "Export bid to Excel",
                                    lambda done, total: step_words(done, total, scenarios, "bid workbook"),
                                    work, "excel-export")
        self.export_job.finished.connect(finished)
        self.export_job.start()
        return True

    def suggested_export_path(self) -> Path:
        """Where Export Bid proposes to write: the project file's name as .xlsx beside it; for the
        example or a new project, the project's name (made a safe file name) in the home folder."""
        path = self.files.path
        if path is not None and not self.files.is_example:
            return Path(path).resolve().with_suffix(".xlsx")
        return Path.home() / f"{safe_file_stem(self.document.project.name)}.xlsx"

    def show_help(self) -> None:
        dialog = HelpDialog(self)
        dialog.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        dialog.show()

    def show_about(self) -> None:
        QMessageBox.about(self, "About the Stereo Radar Flight Planner",
                          ABOUT_HTML + f"<p>Version {__version__}</p>")


def _no_point(scenario) -> ChartPoint:
    """A row not computed yet: off the chart (NaN) until the table's worker has its figures."""
    nan = math.nan
    return ChartPoint(scenario.name, nan, nan, nan, scenario.required_sigma_z_m, nan, nan)
