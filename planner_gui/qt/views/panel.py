"""The live views of the selected scenario, kept in step with its edits."""

from __future__ import annotations

import math
import time

from PySide6.QtCore import QTimer, Signal, Qt
from PySide6.QtGui import QCursor
from PySide6.QtWidgets import (
    QButtonGroup,
    QHBoxLayout,
    QLabel,
    QSizePolicy,
    QSplitter,
    QToolButton,
    QToolTip,
    QVBoxLayout,
    QWidget,
)

from ...textformat import percent, relative_cost_text
from ...core.cost import BidInputs
from ...core.geometry import combination_label
from ...geo.located import LocatedBlock
from ...core.simulation import SimulationCheck
from ...project.scenario import Scenario
from ...project.terrain import PENDING, TerrainState
from ...terrain.evaluate import TerrainFigures
from ..compute import DEFAULT_GRID, AsyncEvaluator, ViewData, resolution_for
from .budget import ErrorBudgetBar
from .heatmap import SigmaHeatmap
from .plan import PlanView
from .profile import SigmaProfile
from .style import apply_ranges

DEFAULT_DEBOUNCE_MS = 0
"""0 still coalesces the calls of one event-loop pass; bursts during a computation
coalesce in the evaluator's single pending slot, so no fixed delay is added to latency."""


class ScenarioViewsPanel(QWidget):
    """σz heatmap, σz profile, plan view and error budget of one scenario.

    `show_scenario` may be called on every keystroke: calls within the
    debounce interval coalesce, the evaluation runs in a worker thread, and a
    result for anything but the latest call is dropped.

    Signals
    -------
    rendered()
        After every redraw (also after clearing for ``None`` or showing an error).
    failed(str)
        The latest scenario could not be evaluated (the message is also shown).
    """

    rendered = Signal()
    failed = Signal(str)

    def __init__(self, parent: QWidget | None = None, *, grid: int = DEFAULT_GRID,
                 debounce_ms: int = DEFAULT_DEBOUNCE_MS) -> None:
        super().__init__(parent)
        self._grid = int(grid)
        self._scenario: Scenario | None = None
        self.data: ViewData | None = None
        """The data of the redraw last shown whole (None when cleared)."""
        self.last_redraw_s = 0.0
        """UI-thread time the last redraw took over its event-loop passes, seconds (the benchmark reads it)."""
        self.drawn_at = -math.inf
        """`time.perf_counter()` when the last view was drawn (its paint comes in the next turn of the loop)."""
        self._terrain: TerrainState = None
        self.busy = False
        """True from `show_scenario` until the views are drawn (`rendered`): read by the terrain's worker,
        which waits meanwhile (it is plain Python, so it would share the interpreter with the redraw)."""
        self.rendered.connect(self._idle)
        self.evaluator = AsyncEvaluator(self)
        self.evaluator.ready.connect(self._on_ready)
        self.evaluator.failed.connect(self._on_failed)
        self._debounce = QTimer(self)
        self._debounce.setSingleShot(True)
        self._debounce.setInterval(debounce_ms)
        self._debounce.timeout.connect(self._submit)
        # A redraw draws its views over four event-loop passes, a plot each: the four plots and their paints
        # in one pass held the UI thread 15–20 ms; split, each pass takes a few (issue 24).
        self._drawing: ViewData | None = None
        self._drawn_views = 0
        self._stage = QTimer(self)
        self._stage.setSingleShot(True)
        self._stage.setInterval(0)
        self._stage.timeout.connect(self._draw_next_view)

        self.heatmap = SigmaHeatmap()
        self.profile = SigmaProfile()
        self.plan = PlanView()
        self.budget = ErrorBudgetBar()
        self.header = QLabel("No scenario selected")
        self.header.setTextFormat(Qt.TextFormat.RichText)
        # A long scenario name wraps instead of widening the panel (and the window).
        self.header.setWordWrap(True)
        self.header.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        self.header.linkHovered.connect(self._explain_link)
        # What a Monte Carlo check drawn on the profile found, while it is drawn (SPEC §15).
        self.check_line = QLabel("")
        self.check_line.setTextFormat(Qt.TextFormat.RichText)
        self.check_line.setWordWrap(True)
        self.check_line.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        self.check_line.hide()
        self.profile.check_changed.connect(self._show_check_line)
        self.readout = QLabel(" ")
        self.readout.setToolTip("Hover over the σz heatmap or profile: position, σz and the σz each "
                                "source alone gives")
        self.heatmap.hovered.connect(self._show_readout)
        self.plan.hovered.connect(self._show_readout)
        self.profile.hovered.connect(self._show_readout)

        top = QSplitter(Qt.Orientation.Horizontal)
        top.addWidget(self._heatmap_with_extent())
        top.addWidget(self.profile)
        bottom = QSplitter(Qt.Orientation.Horizontal)
        bottom.addWidget(self.plan)
        bottom.addWidget(self.budget)
        for splitter in (top, bottom):
            splitter.setChildrenCollapsible(False)
            splitter.setStretchFactor(0, 1)
            splitter.setStretchFactor(1, 1)
        bottom.setStretchFactor(0, 3)  # the plan needs width more than the five bars do
        bottom.setStretchFactor(1, 2)
        grid_splitter = QSplitter(Qt.Orientation.Vertical)
        grid_splitter.addWidget(top)
        grid_splitter.addWidget(bottom)
        grid_splitter.setStretchFactor(0, 1)
        grid_splitter.setStretchFactor(1, 1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addWidget(self.header)
        layout.addWidget(self.check_line)
        layout.addWidget(grid_splitter, 1)
        layout.addWidget(self.readout)
        self._clear()

    def _heatmap_with_extent(self) -> QWidget:
        """The heatmap under a "Region | Block" switch (parallel modes: the paper's overlap or the whole block)."""
        box = QWidget()
        column = QVBoxLayout(box)
        column.setContentsMargins(0, 0, 0, 0)
        column.setSpacing(0)
        switch = QHBoxLayout()
        switch.setContentsMargins(0, 0, 0, 0)
        switch.setSpacing(0)
        self.extent_buttons: dict[str, QToolButton] = {}
        self.extent_group = QButtonGroup(box)
        tips = {"region": "σz over the stereo region (the paper's Figure 4 overlap), to scale as a square",
                "block": "σz over the whole block, each point from its nearest line (right angle: its cell)"}
        for extent in ("region", "block"):
            button = QToolButton()
            button.setText(extent.capitalize())
            button.setCheckable(True)
            button.setAutoRaise(True)
            button.setToolTip(tips[extent])
            button.setChecked(extent == self.heatmap.extent)
            button.toggled.connect(lambda on, e=extent: on and self.heatmap.set_extent(e))
            self.extent_group.addButton(button)
            self.extent_buttons[extent] = button
            switch.addWidget(button)
        switch.addStretch(1)
        column.addLayout(switch)
        column.addWidget(self.heatmap, 1)
        return box

    # -- public API -----------------------------------------------------------------

    def set_heatmap_extent(self, extent: str) -> None:
        """Show parallel modes over the ``"block"`` or the ``"region"`` (the switch above the heatmap)."""
        self.extent_buttons[extent].setChecked(True)

    def show_scenario(self, scenario: Scenario | None) -> None:
        """Show ``scenario`` (or nothing) after the debounce; the latest call wins."""
        self._scenario = scenario
        self.busy = True
        self._debounce.start()

    def scenario(self) -> Scenario | None:
        """The scenario last passed to `show_scenario`."""
        return self._scenario

    def set_resolution(self, grid: int) -> None:
        """Samples per axis of a right-angle grid (parallel modes get twice as many across track)."""
        if grid < 2:
            raise ValueError("resolution must be at least 2")
        self._grid = int(grid)
        if self._scenario is not None:
            self.show_scenario(self._scenario)

    def resolution(self) -> int:
        """Samples per axis of a right-angle grid."""
        return self._grid

    def resolution_for(self, scenario: Scenario) -> int:
        """The ``evaluate(scenario, resolution)`` the views use for ``scenario``."""
        return resolution_for(scenario, self._grid)

    def set_block(self, bid: BidInputs, located: LocatedBlock | None = None) -> None:
        """The project's bid inputs and located block, which the plan view lays the lines over."""
        if (bid, located) != (self.evaluator.bid, self.evaluator.located):
            self.evaluator.bid, self.evaluator.located = bid, located
            if self._scenario is not None:
                self.show_scenario(self._scenario)

    def set_terrain(self, terrain: TerrainState) -> None:
        """The shown scenario's figures over the project's DEM (None: no terrain; `PENDING`; a message)."""
        if terrain != self._terrain:
            self._terrain = terrain
            if self.data is not None:
                self.header.setText(summary_html(self.data, terrain))

    def drawn_within(self, seconds: float) -> bool:
        """The last view was drawn less than ``seconds`` ago: its paint may still be to come."""
        return time.perf_counter() - self.drawn_at < seconds

    def set_debounce_ms(self, msecs: int) -> None:
        self._debounce.setInterval(msecs)

    def shutdown(self) -> None:
        """Stop timers and wait for a running evaluation (call before the app quits)."""
        self._debounce.stop()
        self.busy = False
        self.evaluator.cancel()
        self.evaluator.wait()

    # -- internals -------------------------------------------------------------------

    def _submit(self) -> None:
        if self._scenario is None:
            self.evaluator.cancel()
            self._clear()
            self.rendered.emit()
            return
        self.evaluator.request(self._scenario, self._grid)

    def _on_ready(self, data: ViewData) -> None:
        self._drawing, self._drawn_views = data, 0  # a redraw under way starts again with the newer data
        self.last_redraw_s = 0.0
        self._draw_next_view()

    def _draw_next_view(self) -> None:
        """Draw the next views of the redraw under way; after the last, the header, then `rendered`."""
        data = self._drawing
        if data is None:
            return
        started = time.perf_counter()
        # A pass each, its paint in the same turn of the event loop: the plan and the budget together, with
        # their paints and the chart's, held it 15–20 ms.
        passes = (self.heatmap, self.profile, self.plan, self.budget)
        view = passes[self._drawn_views]
        try:
            view.show_data(data)
            apply_ranges(view)
        except Exception as error:  # noqa: BLE001 - said in the header; a panel left busy holds the chart for good
            self._fail("Cannot draw the views", f"{type(view).__name__}: {type(error).__name__}: {error}")
            return
        self._drawn_views += 1
        if self._drawn_views < len(passes):
            self.last_redraw_s += time.perf_counter() - started
            self._stage.start()
            return
        self._drawing = None
        self.data = data
        self.header.setText(summary_html(data, self._terrain))
        self._show_readout("")  # the last scenario's read-out is not about this one
        self.header.setToolTip(f"{data.scenario.name}\n\n{LE90_TIP}")
        self.last_redraw_s += time.perf_counter() - started
        self.drawn_at = time.perf_counter()
        self.rendered.emit()

    def _on_failed(self, generation: int, message: str) -> None:
        self._fail("Cannot evaluate", message)

    def _fail(self, what: str, message: str) -> None:
        """Say ``what`` failed and why in the header; `failed`, then `rendered`: nothing waits for good."""
        self._clear()
        self.header.setText(f"<span style='color:#D62728'>{what}: {_escape(message)}</span>")
        self.failed.emit(message)
        self.rendered.emit()

    def _clear(self) -> None:
        self._drawing = None
        self._stage.stop()
        self.data = None
        self.heatmap.clear_data()
        self.profile.clear_data()
        self.plan.clear_data()
        self.budget.clear_data()
        self.header.setText("No scenario selected")
        self._show_readout("")

    def _idle(self) -> None:
        self.busy = self._debounce.isActive()  # a call since is still to be evaluated

    def _explain_link(self, link: str) -> None:
        if link == "#le90":
            QToolTip.showText(QCursor.pos(), LE90_TIP, self.header)
        else:
            QToolTip.hideText()

    def _show_readout(self, text: str) -> None:
        self.readout.setText(text or " ")

    def _show_check_line(self) -> None:
        check, scenario = self.profile.check, self.profile.check_scenario
        if check is None:
            self.check_line.clear()
            self.check_line.hide()
            return
        self.check_line.setText(check_html(check, scenario))
        self.check_line.show()


LE90_TIP = ("LE90: the radius that holds 90 % of all elevation errors over the whole region "
            "(the errors of every point pooled, a mixture of normal distributions), "
            "not 1.6449 × the mean σz.")
MAX_HEADER_NAME = 70


def summary_html(data: ViewData, terrain: TerrainState = None) -> str:
    """The panel's one-line summary, from the statistics the table shows too; with ``terrain`` (the
    scenario's figures over the project's DEM, `PENDING`, or why they cannot be computed) a line more."""
    ev, s = data.statistics, data.scenario
    name = s.name if len(s.name) <= MAX_HEADER_NAME else s.name[:MAX_HEADER_NAME - 1] + "…"
    parts = [f"<b>{_escape(name)}</b> &nbsp; "]
    block = data.block
    where = "the area of interest" if block.located else "the block"
    if math.isfinite(ev.mean_sigma_z_m):
        parts.append(
            f"mean σz <b>{ev.mean_sigma_z_m:,.0f} m</b> (min {ev.min_sigma_z_m:,.0f}, max {ev.max_sigma_z_m:,.0f}), "
            f"<a href='#le90' style='color:inherit; text-decoration:none'>LE90</a> {ev.le90_m:,.0f} m; "
            f"within {s.required_sigma_z_m:g} m: <b>{_percent(block.share_within_requirement)} of {where}</b> "
            f"({_percent(ev.share_within_requirement)} of the region)")
    else:
        parts.append("<b>no stereo geometry</b> (the rays meet at less than 1°)")
    if block.stereo_share < 1.0:
        gap = f": {_escape(block.gap_words)}" if block.gap_words else ""
        parts.append(f" · <span style='color:#D62728'><b>stereo {_percent(block.stereo_share)} of {where}</b>{gap}"
                     "</span>")
    else:
        parts.append(f" · stereo 100 % of {where}")
    if ev.no_geometry_share > 0 and math.isfinite(ev.mean_sigma_z_m):
        share = _percent(ev.no_geometry_share)
        parts.append(f" · {share} of the region without stereo geometry")
    parts.append(f" · relative cost {relative_cost_text(ev.relative_cost.total)}")
    if ev.mode.combines_pairs(s):
        # SPEC §16: which combination the figures are, the paper's labelled optimistic for n ≥ 3.
        parts.append(f" · combination: <i>{_escape(combination_label(s))}</i>")
    if terrain is not None:
        parts.append("<br>" + terrain_html(terrain, s.required_sigma_z_m))
    return "".join(parts)


def terrain_html(terrain: TerrainState, required_m: float) -> str:
    """The panel's terrain line: the figures over the DEM (SPEC §12), or that they are being computed."""
    if terrain == PENDING:
        return "over the terrain: computing …"
    if not isinstance(terrain, TerrainFigures):
        return f"<span style='color:#D62728'>over the terrain: {_escape(str(terrain))}</span>"
    f = terrain
    figures = (f"mean σz <b>{f.mean_sigma_z_m:,.1f} m</b>, LE90 {f.le90_m:,.1f} m; "
               if math.isfinite(f.mean_sigma_z_m) else "<b>no visible stereo</b>; ")
    return (f"over the terrain ({f.cells:,} DEM cells): {figures}within {required_m:g} m: "
            f"<b>{_percent(f.share_within_requirement)}</b>; shadow {_percent(f.share_shadow)}, "
            f"layover {_percent(f.share_layover)}, no stereo {_percent(f.share_no_stereo)}")


def check_html(check: SimulationCheck, scenario: Scenario | None) -> str:
    """The header's line for a Monte Carlo check on the profile: where simulation and first order differ."""
    where = "" if scenario is None else f" of {_escape(scenario.name)}"
    words = f"Check by simulation{where} ({check.trials:,} draws at {len(check.points)} points): " \
            f"{_escape(check.summary_words())}"
    if check.differing:
        return f"<span style='color:#D62728'><b>⚠ {words}</b></span>"
    return words


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _percent(share: float) -> str:
    """`percent` in rich text: its "< 1 %" would open a tag and hide the rest of the line."""
    return _escape(percent(share))
