"""σz across track, one curve per error source and the total (Graham's Figure 4).

Same side with three or more images adds the rigorous combination (SPEC §15)
dashed; a Monte Carlo check (Scenario ▸ Check by Simulation) is drawn over it
as points with error bars.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, Qt, Signal

from ...core.elevation_error import SOURCES
from ...core.simulation import SimulationCheck
from ..compute import ViewData
from .style import REQUIREMENT_COLOR, SOURCE_COLORS, SOURCE_LABELS, SOURCE_STYLES, axis_label, paper_plot, set_title


CHECK_COLOR = "#7F3C8D"
RIGOROUS_LABEL = "total, rigorous (all images)"
CHECK_LABEL = "simulated σz ± 2 s.e."


LEGEND_STYLE = dict(offset=(6, 4), labelTextColor="#333333", colCount=2, brush=pg.mkBrush(255, 255, 255, 150),
                    verSpacing=-6)
"""Three rows across the top (the requirement's entry too); show_data leaves head room above the curves."""
# The y range reaches this many times the highest σz: the legend's rows sit above the curves, not on them.
LEGEND_HEADROOM = 2.1


class SigmaProfile(pg.PlotWidget):
    """Profile of σz and of the σz each source alone gives, metres against km.

    Signals
    -------
    hovered(str)
        The read-out under the mouse (position, σz and each source), or "" off the curves.
    check_changed()
        A Monte Carlo check was drawn or taken away (`check`, `check_scenario`).
    """

    hovered = Signal(str)
    check_changed = Signal()

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        self.plot = paper_plot(self, "σz profile")
        self.plot.setMenuEnabled(False)
        self.legend = self.plot.addLegend(**LEGEND_STYLE)
        self._legends: dict[tuple[bool, bool, bool], pg.LegendItem] = {}
        """A legend for each set of rows shown (a scenario with or without orthogonality, the rigorous curve,
        a check): a row select swaps them rather than rebuilding one (10–20 ms of label layout)."""
        self.curves: dict[str, pg.PlotDataItem] = {}
        for source in (*SOURCES, "total"):
            # One source dashed so that range and vertical, close in value, stay apart in grey print too.
            self.curves[source] = self.plot.plot(
                [], [], pen=pg.mkPen(SOURCE_COLORS[source], width=3 if source == "total" else 1.8,
                                     style=SOURCE_STYLES.get(source, Qt.PenStyle.SolidLine)),
                name=SOURCE_LABELS[source], connect="finite",  # NaN: no stereo geometry, a gap
            )
            self.curves[source].setDownsampling(auto=True, method="peak")
        requirement_pen = pg.mkPen(REQUIREMENT_COLOR, width=1.5, style=Qt.PenStyle.DotLine)
        # The requirement is named in the legend, never by a label on the line: there it sat on the curves.
        self.requirement = pg.InfiniteLine(angle=0, pen=requirement_pen)
        self.plot.addItem(self.requirement)
        self.requirement_key = pg.PlotDataItem([], [], pen=requirement_pen)  # the legend's sample of the line
        self.data: ViewData | None = None
        self.cursor = pg.InfiniteLine(angle=90, movable=False,
                                      pen=pg.mkPen(120, 120, 120, 160, width=1, style=Qt.PenStyle.DashLine))
        self.cursor.hide()
        self.plot.addItem(self.cursor, ignoreBounds=True)
        self.scene().sigMouseMoved.connect(self._on_mouse_moved)
        self.rigorous_curve = self.plot.plot(
            [], [], pen=pg.mkPen(SOURCE_COLORS["total"], width=2.2, style=Qt.PenStyle.DashLine),
            connect="finite")
        # The simulated σz of a check: points, their ±2 standard errors, and a note where they differ.
        self.check_bars = pg.ErrorBarItem(x=np.zeros(0), y=np.zeros(0), height=np.zeros(0), beam=0.25,
                                          pen=pg.mkPen(CHECK_COLOR, width=1.5))
        self.check_points = pg.ScatterPlotItem(size=7, pen=pg.mkPen(CHECK_COLOR), brush=pg.mkBrush(CHECK_COLOR))
        self.check_note = pg.TextItem("", color=REQUIREMENT_COLOR, anchor=(1, 0), fill=pg.mkBrush(255, 255, 255, 220))
        for item in (self.check_bars, self.check_points):
            self.plot.addItem(item)
        self.plot.addItem(self.check_note, ignoreBounds=True)  # its extent follows the scale, not the data
        self.check: SimulationCheck | None = None
        self._check_scenario = None
        axis_label(self.plot, "left", "σz (m)")
        self._legend_key: tuple[bool, bool, bool, str] | None = None
        self.fixed_top_m: float | None = None
        """The y range's top (m) when set (two profiles compared on one range); else from the curves."""

    def show_data(self, data: ViewData) -> None:
        self.data = data
        self.cursor.hide()
        profile = data.profile
        is_2d = data.evaluation.is_2d
        for source in SOURCES:
            curve = self.curves[source]
            shown = is_2d or source != "orthogonality"
            if shown:
                curve.setData(profile.distance_km, profile.sources_m[source])
            else:
                curve.setData([], [])
        if self.check is not None and data.scenario != self._check_scenario:
            self.clear_check()
        rigorous = profile.rigorous_m
        self.rigorous_curve.setData([] if rigorous is None else profile.distance_km,
                                    [] if rigorous is None else rigorous)
        key = (is_2d, rigorous is not None, self.check is not None,
               self.requirement_text(data.scenario.required_sigma_z_m))
        if self._legend_key != key:
            self._show_legend(*key)
        self._legend_key = key
        self.curves["total"].setData(profile.distance_km, profile.total_m)
        self.requirement.setValue(data.scenario.required_sigma_z_m)
        axis_label(self.plot, "bottom", profile.axis_label)
        set_title(self.plot, "σz profile along x at mid y (Eq. 11)" if is_2d
                  else "σz profile across track (Fig. 4)")
        shown = profile.total_m if rigorous is None else np.concatenate([profile.total_m, rigorous])
        finite = shown[np.isfinite(shown)]
        top = max(float(finite.max()) if finite.size else 0.0, data.scenario.required_sigma_z_m)
        self.plot.setRange(xRange=(profile.distance_km[0], profile.distance_km[-1]),
                           yRange=(0.0, top * LEGEND_HEADROOM if self.fixed_top_m is None else self.fixed_top_m),
                           padding=0.02)

    @staticmethod
    def requirement_text(required_m: float) -> str:
        return f"required {required_m:g} m"

    def readout_at(self, x_km: float) -> str:
        """σz and each source at the profile sample nearest ``x_km``, or "" off the profile."""
        data = self.data
        if data is None or data.profile.distance_km.size == 0:
            return ""
        distance = data.profile.distance_km
        if not distance[0] <= x_km <= distance[-1]:
            return ""
        i = int(np.argmin(np.abs(distance - x_km)))
        where = f"{data.profile.axis_label.split(',')[0].split(' (')[0]} {distance[i]:.2f} km"
        total = float(data.profile.total_m[i])
        if not np.isfinite(total):
            return f"profile at {where}: no stereo geometry"
        parts = " · ".join(f"{SOURCE_LABELS[s]} {float(data.profile.sources_m[s][i]):.0f}" for s in SOURCES
                           if data.evaluation.is_2d or s != "orthogonality")
        return f"profile at {where}:  σz {total:.1f} m  ({parts} m)"

    def hover_at(self, x_km: float) -> str:
        """Mark ``x_km`` on the profile and announce its read-out ("" and no mark off the profile)."""
        text = self.readout_at(x_km)
        self.cursor.setVisible(bool(text))
        if text:
            self.cursor.setValue(x_km)
        self.hovered.emit(text)
        return text

    def leaveEvent(self, event) -> None:  # noqa: N802
        self.cursor.hide()
        self.hovered.emit("")
        super().leaveEvent(event)

    def _on_mouse_moved(self, scene_pos: QPointF) -> None:
        if not self.plot.getViewBox().sceneBoundingRect().contains(scene_pos):
            self.cursor.hide()
            self.hovered.emit("")
            return
        self.hover_at(self.plot.getViewBox().mapSceneToView(scene_pos).x())

    def clear_data(self) -> None:
        self.data = None
        self.cursor.hide()
        for curve in self.curves.values():
            curve.setData([], [])
        self.rigorous_curve.setData([], [])
        self.clear_check()
        set_title(self.plot, "σz profile: no scenario")

    def show_check(self, check: SimulationCheck, scenario) -> None:
        """Draw a Monte Carlo check of ``scenario`` over the profile (kept until another scenario is shown)."""
        self.check, self._check_scenario = check, scenario
        x = np.array([p.ground_range_m / 1000.0 for p in check.points])
        sigma = np.array([p.monte_carlo_sigma_z_m for p in check.points])
        error = np.array([p.monte_carlo_standard_error_m for p in check.points])
        good = np.isfinite(sigma) & np.isfinite(error)
        self.check_bars.setData(x=x[good], y=sigma[good], height=4.0 * error[good])
        brushes = [pg.mkBrush(REQUIREMENT_COLOR if p.differs else CHECK_COLOR) for p, ok in zip(check.points, good) if ok]
        self.check_points.setData(x=x[good], y=sigma[good], brush=brushes)
        differing = check.differing
        if differing:
            self.check_note.setText(check.short_words())
            (_, x_high), (_, y_high) = self.plot.viewRange()
            self.check_note.setPos(x_high, y_high * 0.74)  # right-aligned, below the legend's rows
        else:
            self.check_note.setText("")
        if self._legend_key is not None:
            with_orthogonality, with_rigorous, _check, requirement = self._legend_key
            self._legend_key = (with_orthogonality, with_rigorous, True, requirement)
            self._show_legend(*self._legend_key)
        self.check_changed.emit()

    @property
    def check_scenario(self):
        """The scenario of the check drawn (None without one)."""
        return self._check_scenario

    def clear_check(self) -> None:
        """Remove a check's points from the profile."""
        shown = self.check is not None
        self.check = self._check_scenario = None
        self.check_bars.setData(x=np.zeros(0), y=np.zeros(0), height=np.zeros(0))
        self.check_points.setData(x=[], y=[])
        self.check_note.setText("")
        if shown:
            self.check_changed.emit()

    def _show_legend(self, with_orthogonality: bool, with_rigorous: bool, with_check: bool, requirement: str) -> None:
        """Show the legend of these rows (built the first time), its requirement row reading ``requirement``."""
        rows = (with_orthogonality, with_rigorous, with_check)
        legend = self._legends.get(rows)
        if legend is None:
            # A legend of its own for each set of rows: a hidden row would still take its space.
            legend = self.legend if not self._legends else pg.LegendItem(**LEGEND_STYLE)
            if legend is not self.legend:
                legend.setParentItem(self.plot.vb)
            legend.clear()
            for source in ("total", *SOURCES):
                if source != "orthogonality" or with_orthogonality:
                    legend.addItem(self.curves[source], SOURCE_LABELS[source])
            if with_rigorous:
                legend.addItem(self.rigorous_curve, RIGOROUS_LABEL)
            if with_check:
                legend.addItem(self.check_points, CHECK_LABEL)
            legend.addItem(self.requirement_key, requirement)
            self._legends[rows] = legend
        if legend is not self.legend:
            self.legend.hide()
            legend.show()
            self.legend = legend
        label = legend.items[-1][1]
        if label.text != requirement:
            label.setText(requirement)

    def legend_texts(self) -> list[str]:
        """The legend's entries, in order."""
        return [label.text for _sample, label in self.legend.items]
