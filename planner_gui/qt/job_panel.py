"""The Job tab (SPEC §17): the job's blocks, base, aircraft, days and wind, its map and its schedule.

Every change is one `commands.SetJob` through the editor, so it is undoable and refused whole when the job
would be invalid (the message shows in the window's status bar, the form goes back to the stored value).
The sorties are planned in a worker thread after each change (the shortest order of a block of a hundred
lines takes a second or more), with a progress bar and Cancel; a newer change supersedes the plan being
made, whose result is then dropped.
"""

from __future__ import annotations

import re
import threading
from pathlib import Path
from typing import Callable

import pyqtgraph as pg
from PySide6.QtCore import QCoreApplication, QObject, Qt, Signal
from PySide6.QtWidgets import (QComboBox, QFileDialog, QFormLayout, QGridLayout, QGroupBox, QHBoxLayout,
                               QHeaderView, QLabel, QLineEdit, QProgressBar,
                               QPushButton, QTableWidget, QTableWidgetItem, QVBoxLayout, QWidget)

from ..core.plan_error import PlanError
from ..geo.antimeridian import near
from ..geo.aoi import aoi_features, read_aoi
from ..geo.located import make_block
from ..geo.sortie_plan import SortiesCancelled
from ..project import commands as cmd
from ..project.bidding import JobBid, job_bid
from ..project.job import SECTIONS, Job, JobBlock, job_with_blocks, job_with_field, new_block_name
from ..project.sortie_files import days_words, order_words, write_sortie_plan
from ..project.units import parse_job_field
from ..textformat import counted
from .block_actions import AOI_FILTER
from .models.undo import ProjectEditor
from .views.style import paper_plot
from .worker import emit_if_alive, job_outcome, join_all, start_thread
from .views.lazy_tab import LazyTab

SORTIES_FILTER = "GeoJSON (*.geojson);;KML (*.kml);;GPX (*.gpx);;CSV (*.csv)"
SORTIE_COLOURS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442", "#000000")


class _Relay(QObject):
    """Carries the worker's progress and result to the UI thread (queued signals)."""

    progress = Signal(int, float)
    finished = Signal(int, object)


class JobPanel(LazyTab):
    """The job's forms, blocks list, map and schedule (see the module's docstring)."""

    def __init__(self, editor: ProjectEditor, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.editor = editor
        self.document = editor.document
        self.status: Callable[[str], None] = lambda text: None
        self.ask_aoi: Callable[[], str] = self._ask_aoi
        layout = QVBoxLayout(self)

        self.create_button = QPushButton("Make this project a job")
        self.create_button.setToolTip("Blocks flown from a base in sorties (file version 3); the located block, "
                                      "if any, becomes its first block")
        self.create_button.clicked.connect(self.create_job)
        layout.addWidget(self.create_button)

        blocks_box = QGroupBox("Blocks (flown in this order)")
        blocks_layout = QVBoxLayout(blocks_box)
        self.blocks = QTableWidget(0, 3)
        self.blocks.setHorizontalHeaderLabels(["Block", "Scenario", "Area (km²)"])
        header = self.blocks.horizontalHeader()
        header.setSectionResizeMode(0, QHeaderView.ResizeMode.ResizeToContents)
        header.setSectionResizeMode(1, QHeaderView.ResizeMode.Stretch)
        header.setSectionResizeMode(2, QHeaderView.ResizeMode.ResizeToContents)
        self.blocks.setSelectionBehavior(QTableWidget.SelectionBehavior.SelectRows)
        # A block's name is edited in place (double-click or F2); the other cells are read-only.
        self.blocks.setEditTriggers(QTableWidget.EditTrigger.DoubleClicked | QTableWidget.EditTrigger.EditKeyPressed)
        self.blocks.itemChanged.connect(self._block_item_changed)
        self.blocks.setMaximumHeight(150)
        blocks_layout.addWidget(self.blocks)
        buttons = QHBoxLayout()
        self.add_button = QPushButton("Add from AOI file…")
        self.remove_button = QPushButton("Remove")
        self.up_button = QPushButton("Up")
        self.down_button = QPushButton("Down")
        for button, slot in ((self.add_button, lambda: self.add_block()), (self.remove_button, self.remove_block),
                             (self.up_button, lambda: self.move_block(-1)), (self.down_button, lambda: self.move_block(1))):
            button.clicked.connect(slot)
            buttons.addWidget(button)
        blocks_layout.addLayout(buttons)
        layout.addWidget(blocks_box)

        self.fields: dict[tuple[str, str], QLineEdit | QComboBox] = {}
        forms = QGridLayout()
        places = {"base": (0, 0, 1, 1), "days": (1, 0, 1, 1), "wind": (2, 0, 1, 1), "aircraft": (0, 1, 3, 1)}
        for section, title in (("base", "Base"), ("aircraft", "Aircraft"), ("days", "Days"), ("wind", "Wind")):
            box = QGroupBox(title)
            form = QFormLayout(box)
            for spec in SECTIONS[section]:
                if spec.kind == "choice":
                    widget: QLineEdit | QComboBox = QComboBox()
                    widget.addItems(list(spec.choices))
                    widget.activated.connect(lambda _i, s=section, n=spec.name: self._commit(s, n))
                else:
                    widget = QLineEdit()
                    widget.editingFinished.connect(lambda s=section, n=spec.name: self._commit(s, n))
                widget.setToolTip(spec.describe())
                self.fields[(section, spec.name)] = widget
                form.addRow(spec.title, widget)
            forms.addWidget(box, *places[section])
        layout.addLayout(forms)

        self._map: pg.PlotWidget | None = None
        """Built when first drawn (issue 24, item 16: a hidden tab's plot cost the window's opening)."""
        self._map_stale = True
        """The map is not the job's: drawn when the tab is next shown (never while hidden)."""
        self._layout = layout
        self._map_place = layout.count()
        layout.addStretch(2)  # where the map goes once built
        self.schedule = QTableWidget(0, 6)
        self.schedule.setHorizontalHeaderLabels(["Sortie", "Day", "Lines", "Ferry (h)", "Flight (h)", "Left (h)"])
        self.schedule.setEditTriggers(QTableWidget.EditTrigger.NoEditTriggers)
        self.schedule.setMinimumHeight(140)
        layout.addWidget(self.schedule, 1)
        planning = QHBoxLayout()
        self.progress = QProgressBar()
        self.progress.setRange(0, 100)
        self.progress.setFormat("Planning sorties… %p%")
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setToolTip("Stop planning the sorties (the job stays as it is)")
        self.cancel_button.clicked.connect(self.cancel)
        self.plan_button = QPushButton("Plan sorties")
        self.plan_button.setToolTip("Plan the sorties again (after a Cancel)")
        self.plan_button.clicked.connect(self.refresh)
        for widget in (self.progress, self.cancel_button, self.plan_button):
            planning.addWidget(widget)
            widget.setVisible(False)
        planning.addStretch(1)
        self.export_button = QPushButton("Export sorties…")
        self.export_button.setToolTip("Write the sorties as planned, ferries and lines in flying order, for a GIS or "
                                      "the crew: GeoJSON, KML, GPX or CSV (as planner-gui sorties -o)")
        self.export_button.setEnabled(False)
        self.export_button.clicked.connect(lambda: self.export_sorties())
        planning.addWidget(self.export_button)
        self.ask_sorties_file: Callable[[], str] = self._ask_sorties_file
        layout.addLayout(planning)
        self.days = QLabel()
        self.days.setWordWrap(True)
        layout.addWidget(self.days)
        self.result: JobBid | None = None
        """The job's bid as last planned (None while planning, without a job, or when refused)."""
        self._generation = 0
        self._reference_lon = 0.0
        self._busy = False
        self._cancel = threading.Event()
        self._thread: threading.Thread | None = None
        self._relay = _Relay(self)
        self._relay.progress.connect(self._on_progress)
        self._relay.finished.connect(self._on_finished)

        for event in (self.document.bid_changed, self.document.reset, self.document.cells_changed,
                      self.document.inserted, self.document.removed, self.document.moved):
            event.connect(lambda *_args: self.refresh())
        self.refresh()

    # Edits ---------------------------------------------------------------------------------------------

    def _submit(self, new: Job | None, label: str) -> bool:
        refused = self.editor.submit(cmd.SetJob(self.document.project.job, new, label))
        if refused is not None:  # the window says why (the editor's `refused`)
            self.refresh()
            return False
        return True

    def create_job(self) -> bool:
        project = self.document.project
        if project.job is not None:
            return False
        blocks = ()
        if project.block is not None and project.scenarios:
            blocks = (JobBlock("Block 1", project.scenarios[0].name, project.block),)
        return self._submit(Job(blocks), "Make a job")

    def _commit(self, section: str, name: str) -> None:
        job = self.document.project.job
        widget = self.fields[(section, name)]
        if job is None:
            return
        text = widget.currentText() if isinstance(widget, QComboBox) else widget.text().strip()
        spec = next(s for s in SECTIONS[section] if s.name == name)
        try:  # a number with any unit of its kind ("405 kt"), a share as 0.5 or 50 %
            value = parse_job_field(spec, text)
        except PlanError as error:
            self.status(f"{spec.label} = {text}: {error.rule}")
            self.refresh()
            return
        current = getattr(job.base if section == "base" else getattr(job, section), name, None) \
            if (section != "base" or job.base is not None) else None
        if current == value:
            self._show_fields(job)  # "50 %" typed for 0.5: shown as stored, no plan made again
            return
        try:
            new = job_with_field(job, section, name, value)
        except PlanError as error:
            self.status(f"{spec.label} = {text}: {error.rule}" if error.field.endswith(f".{name}") else error.message)
            self.refresh()
            return
        self._submit(new, f"Edit {spec.label.lower()}")

    def add_block(self, path: str | None = None) -> bool:
        job = self.document.project.job
        if job is None or not self.document.project.scenarios:
            self.status("Make the project a job (and give it a scenario) before adding blocks")
            return False
        path = path or self.ask_aoi()
        if not path:
            return False
        try:  # every polygon of every feature a block (a contractor's file of several blocks), named by it
            features = aoi_features(path)
            found: list[tuple[str, object]] = []
            for feature in features:
                polygons = len(feature.polygons)
                for k in range(1, polygons + 1):
                    outer, holes = read_aoi(path, feature.number, polygon=k if polygons > 1 else None)
                    named = feature.name if polygons == 1 or not feature.name else f"{feature.name} ({k})"
                    found.append((named, make_block(outer, holes=holes)))
        except PlanError as error:
            self.status(f"{Path(path).name}: {error.message}" if Path(path).name not in error.message
                        else error.message)
            return False
        blocks = list(job.blocks)
        scenario = self.document.project.scenarios[0].name
        for named, located in found:
            grown = job_with_blocks(job, blocks)
            name = named if named and named not in {b.name for b in blocks} else new_block_name(grown)
            blocks.append(JobBlock(name, scenario, located))
        added = blocks[len(job.blocks):]
        if self._submit(job_with_blocks(job, blocks), f"Add {counted(len(added), 'block')} from {Path(path).name}"):
            area = sum(b.located.frame.area_km2 for b in added)
            self.status(f"Added {', '.join(b.name for b in added)}: {area:,.1f} km²")
            return True
        return False

    def remove_block(self) -> bool:
        job, row = self.document.project.job, self.blocks.currentRow()
        if job is None or not 0 <= row < len(job.blocks):
            return False
        blocks = list(job.blocks)
        removed = blocks.pop(row)
        return self._submit(job_with_blocks(job, blocks), f"Remove {removed.name}")

    def move_block(self, step: int) -> bool:
        job, row = self.document.project.job, self.blocks.currentRow()
        if job is None or not 0 <= row < len(job.blocks) or not 0 <= row + step < len(job.blocks):
            return False
        blocks = list(job.blocks)
        blocks[row], blocks[row + step] = blocks[row + step], blocks[row]
        if self._submit(job_with_blocks(job, blocks), "Reorder blocks"):
            self.blocks.selectRow(row + step)
            return True
        return False

    def rename_block(self, row: int, name: str) -> bool:
        """Block ``row`` named ``name`` (one undo step; refused when empty or another block's name)."""
        job = self.document.project.job
        name = name.strip()
        if job is None or not 0 <= row < len(job.blocks):
            return False
        if job.blocks[row].name == name:  # " North " for "North": the name shown as it is
            self._show_blocks(job, [s.name for s in self.document.project.scenarios])
            return False
        if not name:
            self.status("A block's name cannot be empty: the old name is kept")
            self.refresh()
            return False
        blocks = list(job.blocks)
        old = blocks[row].name
        blocks[row] = JobBlock(name, blocks[row].scenario, blocks[row].located)
        return self._submit(job_with_blocks(job, blocks), f"Rename {old} to {name}")

    def _block_item_changed(self, item: QTableWidgetItem) -> None:
        if item.column() == 0:
            self.rename_block(item.row(), item.text())

    def choose_scenario(self, row: int, name: str) -> bool:
        job = self.document.project.job
        if job is None or not 0 <= row < len(job.blocks) or job.blocks[row].scenario == name:
            return False
        blocks = list(job.blocks)
        blocks[row] = JobBlock(blocks[row].name, name, blocks[row].located)
        return self._submit(job_with_blocks(job, blocks), f"Fly {name} on {blocks[row].name}")

    def export_sorties(self, path: str | None = None) -> bool:
        """The sorties as planned for the job as it is, written to a file of the format its extension names."""
        plan = None if self.result is None else self.result.sorties
        if plan is None:
            self.status("No sorties to export: the job needs a base, and its sorties planned")
            return False
        path = path or self.ask_sorties_file()
        if not path:
            return False
        try:
            write_sortie_plan(self.document.project, plan, Path(path), field="")
        except PlanError as error:
            self.status(f"Cannot write {Path(path).name}: {error.rule}")
            return False
        self.status(f"Wrote {counted(len(plan.sorties), 'sortie')} ({counted(len(plan.lines), 'line')}) to "
                    f"{Path(path).name}")
        return True

    def _ask_sorties_file(self) -> str:
        path, chosen = QFileDialog.getSaveFileName(self, "Export the sorties", str(Path.home() / "sorties.geojson"),
                                                   SORTIES_FILTER)
        if path and not Path(path).suffix:  # "sorties" typed: the format of the filter chosen
            found = re.search(r"\*(\.\w+)", chosen)
            path += found.group(1) if found else ".geojson"
        return path

    def _ask_aoi(self) -> str:
        path, _ = QFileDialog.getOpenFileName(self, "Add a block", str(Path.home()), AOI_FILTER)
        return path

    # Showing -------------------------------------------------------------------------------------------

    def refresh(self) -> None:
        project = self.document.project
        job = project.job
        self._stop_planning()
        self.create_button.setVisible(job is None)
        for widget in (self.add_button, self.remove_button, self.up_button, self.down_button):
            widget.setEnabled(job is not None)
        self._show_fields(job)
        self._show_blocks(job, [s.name for s in project.scenarios])
        self.schedule.setRowCount(0)
        if job is None:
            self._update_map()
            self.days.setText("No job: the bid prices the one block with the typed transit and turn time.")
            return
        # Longitudes within 180° of the base's (or the first block's): a job astride 180° drawn in one piece.
        reference = job.base.lon if job.base is not None else (job.blocks[0].located.polygon[0][0] if job.blocks
                                                              else 0.0)
        self._reference_lon = reference
        self._update_map()
        if not job.blocks:
            self.days.setText("Add a block from an area-of-interest file.")
            return
        self._plan(project)

    # Planning in the worker ------------------------------------------------------------------------------

    def _plan(self, project) -> None:
        """Plan ``project``'s job in a worker thread; a plan already running is superseded (its result dropped)."""
        self._stop_planning()  # the running plan stops at its next step, its result dropped
        generation, cancel, relay = self._generation, threading.Event(), self._relay
        self._cancel = cancel
        self._busy = True
        self.progress.setValue(0)
        for widget, shown in ((self.progress, True), (self.cancel_button, True), (self.plan_button, False)):
            widget.setVisible(shown)
        self.days.setText("Planning the sorties…")

        def work() -> None:
            outcome = job_outcome(lambda: job_bid(project, lambda share: emit_if_alive(
                relay.progress, generation, share), cancel.is_set), SortiesCancelled)
            emit_if_alive(relay.finished, generation, outcome)

        self._thread = start_thread(work, "planner-sorties")

    def cancel(self) -> None:
        """Stop planning the sorties; the Plan button plans them again."""
        self._cancel.set()

    @property
    def planning(self) -> bool:
        """A plan is being made (its result not shown yet)."""
        return self._busy

    def wait(self, msecs: int = 30_000) -> bool:
        """Block until the worker is idle and its result shown (tests, shutdown); True when it is."""
        done = join_all([self._thread], msecs)
        QCoreApplication.processEvents()  # the queued result
        return done and not self._busy

    def _stop_planning(self) -> None:
        """Drop the plan being made (a newer change, or no job left to plan)."""
        self._cancel.set()
        self._generation += 1
        self._busy = False
        self.result = None
        self.export_button.setEnabled(False)  # until the job as it is now is planned
        for widget in (self.progress, self.cancel_button, self.plan_button):
            widget.setVisible(False)

    def _on_progress(self, generation: int, share: float) -> None:
        if generation == self._generation:
            self.progress.setValue(round(100 * share))

    def _on_finished(self, generation: int, outcome: object) -> None:
        if generation != self._generation:
            return  # superseded by a newer change
        self._busy = False
        for widget, shown in ((self.progress, False), (self.cancel_button, False), (self.plan_button, False)):
            widget.setVisible(shown)
        if outcome is None:  # cancelled
            self.plan_button.setVisible(True)
            self.days.setText("Sorties not planned (cancelled): press Plan sorties, or change the job.")
            return
        if isinstance(outcome, BaseException):
            self.days.setText(outcome.message if isinstance(outcome, PlanError) else str(outcome))
            return
        assert isinstance(outcome, JobBid)
        self.result = outcome
        self.export_button.setEnabled(outcome.sorties is not None)
        self._show_result(outcome)

    def _show_result(self, result: JobBid) -> None:
        project = self.document.project
        plan = result.sorties
        if plan is None:
            self.days.setText(f"Job bid: {result.bid.total:,.0f} {project.bid.currency} before margin and tax. "
                              f"No base: {result.bid.lines} lines priced with the typed transit and turn time "
                              f"({result.bid.flight_hours:,.1f} flight hours). Set the base to plan sorties.")
            return
        self._show_sorties(plan)
        self._update_map()
        days = plan.days
        self.days.setText(
            f"Job bid: {result.bid.total:,.0f} {project.bid.currency} before margin and tax. "
            f"{counted(len(plan.sorties), 'sortie')}, {plan.flight_hours:,.2f} flight hours ({plan.ferry_hours:,.2f} h "
            f"ferry); {days_words(days)}. {order_words(plan)}. Day by day: "
            + "  ".join(f"day {d}: {', '.join(str(s.number) for s in plan.sorties if s.day == d)}"
                        for d in range(1, days.flying_days + 1)))

    def _show_fields(self, job: Job | None) -> None:
        for (section, name), widget in self.fields.items():
            widget.setEnabled(job is not None)
            holder = None if job is None else (job.base if section == "base" else getattr(job, section))
            value = getattr(holder, name, "") if holder is not None else ""
            if isinstance(widget, QComboBox):
                widget.setCurrentText(str(value))
            elif isinstance(value, str):
                widget.setText(value)
            else:  # every digit: a field left without a change must commit the same number
                widget.setText(f"{value:.12g}")

    def _show_blocks(self, job: Job | None, scenario_names: list[str]) -> None:
        blocks = job.blocks if job is not None else ()
        self.blocks.blockSignals(True)  # filling the cells renames nothing
        self.blocks.setRowCount(len(blocks))
        for row, block in enumerate(blocks):
            name = QTableWidgetItem(block.name)
            name.setToolTip("Double-click (or F2) to rename the block")
            self.blocks.setItem(row, 0, name)
            choice = QComboBox()
            choice.addItems(scenario_names)
            choice.setCurrentText(block.scenario)
            choice.activated.connect(lambda _i, r=row, c=choice: self.choose_scenario(r, c.currentText()))
            self.blocks.setCellWidget(row, 1, choice)
            area = QTableWidgetItem(f"{block.located.frame.area_km2:,.0f}")
            area.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
            area.setFlags(area.flags() & ~Qt.ItemFlag.ItemIsEditable)
            self.blocks.setItem(row, 2, area)
        self.blocks.blockSignals(False)

    # The map: drawn only when shown -------------------------------------------------------------------

    @property
    def map(self) -> pg.PlotWidget:
        """The job's map (built on first use, drawn if it is not the job's)."""
        if self._map is None:
            self._map = pg.PlotWidget()
            paper_plot(self._map, "Blocks, base (▲) and sorties")
            self._map.setAspectLocked(True)
            self._map.setLabel("bottom", "Longitude (°)")
            self._map.setLabel("left", "Latitude (°)")
            self._map.setMinimumHeight(260)
            stretch = self._layout.itemAt(self._map_place)
            self._layout.removeItem(stretch)
            self._layout.insertWidget(self._map_place, self._map, 2)
            self._map.show()  # a child added to a shown widget is hidden until shown
        if self._map_stale:
            self._draw_map(self._map)
        return self._map

    def catch_up(self) -> None:
        """Draw the map if the job changed while the tab was hidden (the window calls it when the tab becomes
        the current one)."""
        if self._map_stale and self.shown():
            self.map  # noqa: B018 - builds and draws it

    def _update_map(self) -> None:
        self._map_stale = True
        self.catch_up()

    def _draw_map(self, plot: pg.PlotWidget) -> None:
        """The blocks, the base and, once planned, the sorties (longitudes near `_reference_lon`)."""
        self._map_stale = False
        plot.clear()
        job, reference = self.document.project.job, self._reference_lon
        if job is None:
            return
        for block in job.blocks:
            x, y = zip(*(block.located.polygon + block.located.polygon[:1]))
            plot.plot([near(lon, reference) for lon in x], list(y), pen=pg.mkPen("#333333", width=2))
        if job.base is not None:
            plot.plot([job.base.lon], [job.base.lat], pen=None, symbol="t1", symbolBrush="#D62728", symbolSize=12)
        plan = None if self.result is None else self.result.sorties
        if plan is None:
            return
        base = (plan.base.lon, plan.base.lat)
        for row, sortie in enumerate(plan.sorties):
            colour = SORTIE_COLOURS[row % len(SORTIE_COLOURS)]
            points = [base]
            for index in sortie.lines:
                flown = plan.lines[index]
                points += [flown.entry_lonlat, flown.exit_lonlat]
            points.append(base)
            x, y = zip(*points)
            plot.plot([near(lon, reference) for lon in x], list(y), pen=pg.mkPen(colour, width=1.5),
                      name=f"Sortie {sortie.number}")

    def _show_sorties(self, plan) -> None:
        self.schedule.setRowCount(len(plan.sorties))
        for row, sortie in enumerate(plan.sorties):
            values = (sortie.number, sortie.day, len(sortie.lines), f"{sortie.ferry_h:.2f}", f"{sortie.flight_h:.2f}",
                      f"{sortie.reserve_left_h:.2f}")
            for column, value in enumerate(values):
                item = QTableWidgetItem(str(value))
                item.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
                self.schedule.setItem(row, column, item)
