"""The what-if map: the selected scenario's block figures over a grid of two of its inputs.

Pick two inputs and their ranges, press Compute: `planner_gui.search.sweep.sweep` runs in a worker (a
Python thread per job, as the other views: see `planner_gui.qt.compute`), with progress and Cancel.  The
chosen figure (the block's share within the requirement, the mean σz or the bid total) is drawn as an
image; the requirement's contour (where the share within it reaches 100 %) as a line; the current
scenario as a cross; combinations the rules refuse in grey, with the reasons counted below.  Clicking the
map sets the scenario's two inputs to the grid point clicked, as one undo step.

In a project with a DEM the figures of every point are over the terrain (SPEC §12; issue 24, item 9), on a
coarse overview of the DEM (`planner_gui.terrain.overview`: one DEM evaluation a point), which the caption
names; the DEM is read and averaged in the worker, never on the UI thread.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from pathlib import Path
from typing import Callable

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QObject, QPointF, QRectF, Qt, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QDoubleSpinBox,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QProgressBar,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from ...core.contour import contour_segments
from ...core.cost import BidInputs
from ...core.plan_error import PlanError
from ...geo.located import LocatedBlock
from ...project import commands as cmd
from ...project.scenario import Scenario
from ...project.schema import SCENARIO_FIELD
from ...project.terrain import shared_dem
from ...terrain.overview import overview_factor
from ...terrain.source import cell_probe, dem_overview, reach
from ...search.sweep import (
    FIGURES,
    MAX_POINTS_PER_AXIS,
    SweepCancelled,
    SweepResult,
    axis_values,
    default_range,
    sweep,
    sweep_fields,
)
from ..messages import field_title, tidy_rule
from ..models.undo import ProjectEditor
from ..worker import emit_if_alive, job_outcome, join_all, start_thread
from .style import COLOR_MAP, REQUIREMENT_COLOR, TEXT_COLOR, axis_label, paper_plot, set_title

DEFAULT_POINTS = 25
INVALID_RGBA = (215, 215, 215, 255)
CURRENT_COLOR = "#D62728"
SHARE_LEVEL = 1.0 - 1e-9
WHATIF_REACH = 1.0
"""Over a DEM too large to hold, the overview is read this many times the base plan's ground's diagonal
beyond it on every side (the map's plans reach further than the base plan)."""
"""The requirement's contour: where the block's share within the requirement reaches 100 %."""


class _Relay(QObject):
    progress = Signal(int, float)
    finished = Signal(int, object)


class _AxisControls:
    """A field's choice, its range and its number of points."""

    def __init__(self, title: str) -> None:
        self.title = QLabel(title)
        self.field = QComboBox()
        self.start = QDoubleSpinBox()
        self.stop = QDoubleSpinBox()
        for box in (self.start, self.stop):
            box.setRange(-1e7, 1e7)
            box.setDecimals(1)
            box.setGroupSeparatorShown(True)
            box.setKeyboardTracking(False)
        self.points = QSpinBox()
        self.points.setRange(2, MAX_POINTS_PER_AXIS)
        self.points.setValue(DEFAULT_POINTS)

    def add_to(self, grid: QGridLayout, row: int) -> None:
        for column, widget in enumerate((self.title, self.field, QLabel("from"), self.start, QLabel("to"),
                                         self.stop, QLabel("points"), self.points)):
            grid.addWidget(widget, row, column)

    def name(self) -> str:
        return str(self.field.currentData() or "")

    def values(self) -> np.ndarray:
        return axis_values(self.name(), self.start.value(), self.stop.value(), self.points.value())


class WhatIfView(QWidget):
    """The What-if tab.

    Signals
    -------
    status(str)
        What happened, for the status bar (a point applied, a refusal).
    mapped()
        A map was computed and drawn.
    """

    status = Signal(str)
    mapped = Signal()

    def __init__(self, editor: ProjectEditor, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("WhatIfMap")
        self.editor = editor
        self.row: int | None = None
        self.scenario: Scenario | None = None
        self.bid: BidInputs | None = None
        self.block: LocatedBlock | None = None
        self.result: SweepResult | None = None
        self._result_key: tuple | None = None
        self._threads: list[threading.Thread] = []
        self._relay = _Relay(self)
        self._relay.progress.connect(self._on_progress)
        self._relay.finished.connect(self._on_finished)
        self._generation = 0
        self._cancel: threading.Event | None = None
        self._ranges_from_scenario = False
        self.dem_path: Callable[[], Path | None] = lambda: None
        """The project's DEM file now (the window sets it), or None: the map is then over the flat block."""
        self.caption = ""
        """What the last map's figures are over (the DEM's overview, or empty for the flat block)."""

        self.x_axis, self.y_axis = _AxisControls("x"), _AxisControls("y")
        for axis in (self.x_axis, self.y_axis):
            axis.field.currentIndexChanged.connect(lambda _i, a=axis: self._field_chosen(a))
        self.figure = QComboBox()
        for key, words in FIGURES.items():
            self.figure.addItem(words, key)
        self.figure.currentIndexChanged.connect(lambda _i: self.draw())
        self.compute_button = QPushButton("Compute")
        self.compute_button.clicked.connect(self.compute_or_cancel)
        self.progress = QProgressBar()
        self.progress.setRange(0, 1000)
        self.progress.setMaximumWidth(160)
        self.progress.hide()
        grid = QGridLayout()
        grid.setContentsMargins(4, 4, 4, 0)
        self.x_axis.add_to(grid, 0)
        self.y_axis.add_to(grid, 1)
        bottom = QHBoxLayout()
        bottom.addWidget(QLabel("show"))
        bottom.addWidget(self.figure, 1)
        bottom.addWidget(self.compute_button)
        bottom.addWidget(self.progress)
        self.message = QLabel("Choose two inputs and their ranges, then Compute.")
        self.message.setWordWrap(True)
        self.message.setStyleSheet(f"color: {TEXT_COLOR};")

        self.plot_widget: pg.PlotWidget | None = None
        """Built when the tab is first shown or a map drawn (issue 24, item 16: a hidden tab's plot cost the
        window's opening ~0.1 s)."""
        self.legend = QLabel(f"<span style='color:{REQUIREMENT_COLOR}'>━</span> the block 100 % within the "
                             f"requirement &nbsp; <span style='color:{CURRENT_COLOR}'>✚</span> the scenario "
                             f"&nbsp; <span style='color:rgb{INVALID_RGBA[:3]}'>■</span> refused by the rules "
                             "&nbsp; click: set the scenario to that point")
        self.legend.setWordWrap(True)
        self._layout = layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addLayout(grid)
        layout.addLayout(bottom)
        layout.addStretch(1)  # where the plot goes once built
        layout.addWidget(self.legend)
        layout.addWidget(self.message)

    def showEvent(self, event) -> None:  # noqa: N802
        self.ensure_plot()
        super().showEvent(event)

    def ensure_plot(self) -> None:
        """Build the map's plot (once)."""
        if self.plot_widget is not None:
            return
        self.plot_widget = pg.PlotWidget()
        self.plot = paper_plot(self.plot_widget, "What-if map")
        self.image = pg.ImageItem(axisOrder="row-major")
        self.plot.addItem(self.image)
        # The refused points, grey over the figure (the figure's image holds no NaN: pyqtgraph's advice).
        self.refused_image = pg.ImageItem(axisOrder="row-major")
        self.refused_image.setZValue(1)
        self.plot.addItem(self.refused_image)
        self.contour = pg.PlotDataItem(pen=pg.mkPen(REQUIREMENT_COLOR, width=2), connect="finite")
        self.contour.setZValue(2)
        self.plot.addItem(self.contour)
        self.current = pg.ScatterPlotItem(size=16, symbol="+", brush=pg.mkBrush(CURRENT_COLOR),
                                          pen=pg.mkPen("w", width=1))
        self.current.setZValue(3)
        self.plot.addItem(self.current)
        self.colour_map = pg.colormap.get(COLOR_MAP)
        self.colour_bar = pg.ColorBarItem(values=(0.0, 1.0), colorMap=self.colour_map, interactive=False,
                                          width=12)
        self.colour_bar.setImageItem(self.image, insert_in=self.plot)
        stretch = self._layout.itemAt(2)
        self._layout.removeItem(stretch)
        self._layout.insertWidget(2, self.plot_widget, 1)
        self.plot_widget.show()  # a child added to a shown widget is hidden until shown
        self.plot_widget.scene().sigMouseClicked.connect(self._on_clicked)
        self._mark_current()

    # -- the scenario ----------------------------------------------------------------------------
    def show_scenario(self, row: int | None, scenario: Scenario | None, bid: BidInputs,
                      block: LocatedBlock | None) -> None:
        """Follow the selected row: its fields in the choices, its point marked (the map is kept while
        only the two swept inputs differ from the map's scenario)."""
        self.row, self.scenario, self.bid, self.block = row, scenario, bid, block
        self.compute_button.setEnabled(scenario is not None or self._cancel is not None)
        if scenario is None:
            self.message.setText("Select a scenario to map.")
            self._mark_current()
            return
        fields = sweep_fields(scenario)
        for axis, preferred in ((self.x_axis, "spacing_m"), (self.y_axis, "altitude_m")):
            self._fill_fields(axis, fields, preferred)
        if self._ranges_from_scenario:
            self._ranges_from_scenario = False
            for axis in (self.x_axis, self.y_axis):
                self._field_chosen(axis)
        if self.result is not None and self._key() != self._result_key:
            self.message.setText("The scenario changed since this map: Compute again to update it.")
        self._mark_current()

    def _fill_fields(self, axis: _AxisControls, fields: tuple[str, ...], preferred: str) -> None:
        current = [axis.field.itemData(i) for i in range(axis.field.count())]
        if current == list(fields):
            return
        chosen = axis.name()
        axis.field.blockSignals(True)
        axis.field.clear()
        for name in fields:
            spec = SCENARIO_FIELD[name]
            axis.field.addItem(spec.title, name)
        other = (self.y_axis if axis is self.x_axis else self.x_axis).name()
        keep = chosen if chosen in fields else preferred if preferred in fields and preferred != other else \
            next(f for f in fields if f != other)
        axis.field.setCurrentIndex(list(fields).index(keep))
        axis.field.blockSignals(False)
        if keep != chosen:
            self._field_chosen(axis)

    def _field_chosen(self, axis: _AxisControls) -> None:
        if self.scenario is None or not axis.name():
            return
        start, stop = default_range(self.scenario, axis.name())
        decimals = 0 if SCENARIO_FIELD[axis.name()].kind == "count" else 1
        for box, value in ((axis.start, start), (axis.stop, stop)):
            box.setDecimals(decimals)
            box.setValue(value)

    def _key(self) -> tuple | None:
        if self.result is None or self.scenario is None:
            return None
        return self._scenario_key(self.scenario, self.result.x_field, self.result.y_field)

    def _scenario_key(self, scenario: Scenario, x_field: str, y_field: str) -> tuple:
        # The map holds while every input but the two swept is as it was.
        return (dataclasses.replace(scenario, **{x_field: None, y_field: None}), self.bid, self.block,
                self._dem())

    def _dem(self) -> Path | None:
        return self.dem_path() if self.block is not None else None

    # -- computing -------------------------------------------------------------------------------
    def compute_or_cancel(self) -> None:
        """Compute (or, while computing, cancel) the map."""
        if self._cancel is not None:
            self.cancel()
        else:
            self.compute()

    def compute(self) -> bool:
        """Start the sweep of the current scenario in a worker thread; False (and a message) if refused."""
        if self.scenario is None or self.bid is None:
            self.message.setText("Select a scenario to map.")
            return False
        x_field, y_field = self.x_axis.name(), self.y_axis.name()
        try:
            if x_field == y_field:
                raise PlanError("y", SCENARIO_FIELD[y_field].label, "choose two different inputs")
            xs, ys = self.x_axis.values(), self.y_axis.values()
        except PlanError as error:
            self.message.setText(f"Cannot map: {error.message}")
            return False
        self.cancel()
        self._generation += 1
        generation, cancel = self._generation, threading.Event()
        self._cancel = cancel
        base, bid, block, relay = self.scenario, self.bid, self.block, self._relay
        key = self._scenario_key(base, x_field, y_field)
        dem_path = key[-1]
        self.progress.setValue(0)
        self.progress.show()
        self.compute_button.setText("Cancel")
        over = " over a coarse overview of the DEM" if dem_path is not None else ""
        self.message.setText(f"Computing {len(xs) * len(ys):,} plans{over} …")

        def work() -> object:
            dem, caption = None, ""
            if dem_path is not None and block is not None:
                whole = shared_dem(dem_path)  # too large to hold: its overview read under the plans' ground
                probe = cell_probe(whole, block)
                factor = overview_factor(probe, block.frame.area_km2 * 1e6)
                under = None if whole is probe else reach(block, [base], bid.run_in_m, grow=WHATIF_REACH)
                dem, caption = dem_overview(whole, factor, under), overview_caption(probe, factor)
            return (sweep(base, bid, x_field, xs, y_field, ys, block,
                          progress=lambda f: emit_if_alive(relay.progress, generation, f),
                          cancelled=cancel.is_set, dem=dem, run_in_m=bid.run_in_m), key, caption)

        def job() -> None:
            emit_if_alive(relay.finished, generation, job_outcome(work, SweepCancelled))

        self._threads = [t for t in self._threads if t.is_alive()] + [start_thread(job, "what-if")]
        return True

    def cancel(self) -> None:
        """Raise the running sweep's cancel flag."""
        if self._cancel is not None:
            self._cancel.set()
            self._cancel = None
            self._generation += 1  # whatever the cancelled job still sends is dropped
            self.progress.hide()
            self.compute_button.setText("Compute")
            self.message.setText("Cancelled.")

    def forget(self) -> None:
        """Another project was opened: no map, and the ranges taken afresh from its scenario (the previous
        project's ranges refused every point of the next one's)."""
        self.cancel()
        self.result, self._result_key, self.caption = None, None, ""
        if self.plot_widget is not None:
            self.image.clear()
            self.refused_image.clear()
            self.contour.setData([], [])
            self.current.setData([], [])
        self._ranges_from_scenario = True
        self.message.setText("Choose two inputs and their ranges, then Compute.")

    def shutdown(self) -> None:
        """Stop the sweep and wait for the worker (the window is closing)."""
        self.cancel()
        self.wait(5_000)

    def wait(self, msecs: int = -1) -> bool:
        """Block until the workers are idle; False if one is still running after ``msecs``."""
        return join_all(list(self._threads), msecs)

    def _on_progress(self, generation: int, fraction: float) -> None:
        if generation == self._generation:
            self.progress.setValue(int(round(1000 * fraction)))

    def _on_finished(self, generation: int, outcome: object) -> None:
        if generation != self._generation:
            return
        self._cancel = None
        self.progress.hide()
        self.compute_button.setText("Compute")
        if outcome is None:
            return
        if isinstance(outcome, BaseException):
            self.message.setText(f"Cannot map: {outcome}")
            return
        result, key, caption = outcome  # type: ignore[misc]
        self.result, self._result_key, self.caption = result, key, caption
        self.draw()
        self.mapped.emit()

    # -- drawing ---------------------------------------------------------------------------------
    def figure_name(self) -> str:
        return str(self.figure.currentData())

    def draw(self) -> None:
        """Draw the chosen figure of the last map, its requirement contour and the current point."""
        result = self.result
        if result is None:
            return
        self.ensure_plot()
        values = result.figure(self.figure_name())
        finite = np.isfinite(values)
        if self.figure_name() == "share_within_requirement":
            levels = (0.0, 1.0)
        elif finite.any():
            low, high = float(values[finite].min()), float(values[finite].max())
            levels = (low, high if high > low else low + 1.0)
        else:
            levels = (0.0, 1.0)
        rect = _cells_rect(result.x_values, result.y_values)
        self.image.setImage(np.ascontiguousarray(np.where(finite, values, levels[0]), dtype=np.float32),
                            autoLevels=False, levels=levels)
        self.colour_bar.setLevels(levels)
        self.image.setRect(rect)
        refused = np.zeros((*values.shape, 4), dtype=np.uint8)
        refused[~finite] = INVALID_RGBA
        self.refused_image.setImage(refused, autoLevels=False, levels=(0, 255))
        self.refused_image.setRect(rect)
        share = np.where(np.isfinite(result.share_within_requirement), result.share_within_requirement, 0.0)
        if len(result.x_values) > 1 and len(result.y_values) > 1:
            self.contour.setData(*contour_segments(share, SHARE_LEVEL, result.x_values, result.y_values))
        else:
            self.contour.setData([], [])
        x_spec, y_spec = SCENARIO_FIELD[result.x_field], SCENARIO_FIELD[result.y_field]
        axis_label(self.plot, "bottom", x_spec.title)
        axis_label(self.plot, "left", y_spec.title)
        over = " over the terrain" if self.caption else ""
        set_title(self.plot, f"What-if{over}: {FIGURES[self.figure_name()].lower()}")
        self.plot.setRange(xRange=(rect.left(), rect.right()), yRange=(rect.top(), rect.bottom()), padding=0.02)
        self._mark_current()
        refused = result.invalid_count
        words = "; ".join(f"{count} × {spoken_reason(reason)}" for reason, count in
                          sorted(result.invalid.items(), key=lambda item: -item[1]))
        total = result.share_within_requirement.size
        meets = int(np.sum(result.share_within_requirement >= 1.0))
        self.message.setText((f"{self.caption}: " if self.caption else "")
                             + f"{meets} of {total} plans meet the requirement over the whole block; colours "
                             f"{_number(levels[0], self.figure_name())}–{_number(levels[1], self.figure_name())}"
                             + (f". Refused {refused}: {words}" if refused else "."))

    def _mark_current(self) -> None:
        if self.plot_widget is None:
            return
        result, scenario = self.result, self.scenario
        if result is None or scenario is None:
            self.current.setData([], [])
            return
        x, y = getattr(scenario, result.x_field), getattr(scenario, result.y_field)
        if x is None or y is None:
            self.current.setData([], [])
            return
        self.current.setData([float(x)], [float(y)])

    # -- clicking --------------------------------------------------------------------------------
    def grid_point(self, x: float, y: float) -> tuple[int, int] | None:
        """The (row, column) of the map's sample nearest to (x, y) in the fields' units, or None off the map."""
        result = self.result
        if result is None:
            return None
        rect = _cells_rect(result.x_values, result.y_values)
        if not (rect.left() <= x <= rect.right() and rect.top() <= y <= rect.bottom()):
            return None
        return int(np.argmin(np.abs(result.y_values - y))), int(np.argmin(np.abs(result.x_values - x)))

    def apply_point(self, x: float, y: float) -> bool:
        """Set the scenario's two swept inputs to the map's sample nearest (x, y): one undo step."""
        result, row = self.result, self.row
        found = self.grid_point(x, y)
        if found is None or row is None or self.scenario is None:
            return False
        if self._key() != self._result_key:
            self.status.emit("The scenario changed since this map: Compute it again first")
            return False
        i, j = found
        if not math.isfinite(result.share_within_requirement[i, j]):
            self.status.emit("The rules refuse that combination (grey on the map)")
            return False
        x_field, y_field = result.x_field, result.y_field
        values = {x_field: _typed(x_field, _rounded_to_step(result.x_values, j)),
                  y_field: _typed(y_field, _rounded_to_step(result.y_values, i))}
        words = ", ".join(f"{SCENARIO_FIELD[name].label.lower()} {_number(value, name)}"
                          for name, value in values.items())
        try:
            command = cmd.set_cells(self.editor.document.project, {(row, name): value for name, value in values.items()},
                                    label=f"What-if: {words}")
        except cmd.RefusedEdit as error:
            self.status.emit(f"Refused: {self.editor.describe(error)}")
            return False
        if self.editor.submit(command) is not None:
            return False
        self.status.emit(f"Scenario {row + 1}: {words} (from the what-if map)")
        return True

    def _on_clicked(self, event) -> None:
        if event.button() != Qt.MouseButton.LeftButton or self.result is None:
            return
        view = self.plot.getViewBox()
        if not view.sceneBoundingRect().contains(event.scenePos()):
            return
        point: QPointF = view.mapSceneToView(event.scenePos())
        if self.apply_point(point.x(), point.y()):
            event.accept()


def overview_caption(dem, factor: int) -> str:
    """What a map over the DEM's overview is over, for its caption."""
    east, north = dem.cell_size_m()
    size = math.sqrt(abs(east * north)) * factor
    if factor <= 1:
        return f"Over the terrain (the DEM's {size:,.0f} m cells)"
    return (f"Over the terrain, on a coarse overview of the DEM ({factor} × {factor} cells averaged, about "
            f"{size:,.0f} m; smoother than the DEM: the table's Terrain column has the DEM's own figures)")


def _cells_rect(xs: np.ndarray, ys: np.ndarray) -> QRectF:
    """The image's extent: each sample the centre of its cell."""
    dx = (xs[-1] - xs[0]) / (len(xs) - 1) if len(xs) > 1 else 1.0
    dy = (ys[-1] - ys[0]) / (len(ys) - 1) if len(ys) > 1 else 1.0
    return QRectF(float(xs[0] - dx / 2), float(ys[0] - dy / 2), float(xs[-1] - xs[0] + dx),
                  float(ys[-1] - ys[0] + dy))


def spoken_reason(reason: str) -> str:
    """A sweep's refusal (``"field: rule"``) in the table's words: Spacing (m): …, never spacing_m."""
    field, sep, rule = reason.partition(": ")
    if sep and field in SCENARIO_FIELD:
        return f"{field_title(field)}: {tidy_rule(rule)}"
    return tidy_rule(reason)


def _rounded_to_step(values: np.ndarray, index: int) -> float:
    """``values[index]`` rounded to a tenth of the grid's step's order of magnitude (a step of 416.7 m: to
    10 m), so that a click sets 5,670 m rather than 5,666.7 m; the value stays within 1/20 of a step."""
    if len(values) < 2:
        return float(values[index])
    step = abs(float(values[-1] - values[0])) / (len(values) - 1)
    if step == 0.0 or not math.isfinite(step):
        return float(values[index])
    unit = 10.0 ** (math.floor(math.log10(step)) - 1)
    return float(round(float(values[index]) / unit) * unit)


def _typed(name: str, value: float) -> float | int:
    return int(round(value)) if SCENARIO_FIELD[name].kind == "count" else float(value)


def _number(value: float, name: str) -> str:
    if name == "share_within_requirement":
        return f"{100 * value:.0f} %"
    if name in SCENARIO_FIELD:
        unit = SCENARIO_FIELD[name].unit
        return f"{value:,.0f}" + (f" {unit}" if unit and unit != "lines" else "") if abs(value) >= 10 \
            else f"{value:g}" + (f" {unit}" if unit and unit != "lines" else "")
    return f"{value:,.1f}" if name == "mean_sigma_z_m" else f"{value:,.0f}"
