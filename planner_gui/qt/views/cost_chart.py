"""Cost against accuracy of every scenario, with the Pareto front (Graham's Figure 6)."""

from __future__ import annotations

import math

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QWidget, QVBoxLayout

from ...core.pareto import pareto_front_order
from .style import TEXT_COLOR, axis_label, paper_plot, set_title

POINT_COLOR = "#0072B2"
FRONT_COLOR = "#D55E00"
SELECTED_COLOR = "#222222"
MAX_TITLE_NAME = 30
"""Characters of the selected scenario's name in the title (the tooltip has it all)."""


def pareto_front(points: list[tuple[str, float, float]]) -> list[int]:
    """Rows of the non-dominated points, cheapest first (:func:`planner_gui.core.pareto.non_dominated`).

    Parameters
    ----------
    points
        (name, mean σz in m, relative cost) per scenario, in table order.
    """
    costs = np.array([cost for _, _, cost in points], dtype=float)
    sigmas = np.array([sigma for _, sigma, _ in points], dtype=float)
    return [int(row) for row in pareto_front_order(costs, sigmas)]


def label_groups(points: list[tuple[str, float, float]], x_share: float = 0.04,
                 y_share: float = 0.035) -> list[tuple[list[int], tuple[float, float]]]:
    """Rows whose points lie within a small share of the axis spans of each other.

    Returns (rows, (cost, σz) of the first) per group, so that one label
    names them all instead of several labels printed over each other.
    """
    finite = [(row, cost, sigma) for row, (_, sigma, cost) in enumerate(points)
              if math.isfinite(sigma) and math.isfinite(cost)]
    if not finite:
        return []
    costs = [c for _, c, _ in finite]
    sigmas = [s for _, _, s in finite]
    dx = max(max(costs) - min(costs), 1e-9) * x_share
    dy = max(max(sigmas) - min(sigmas), 1e-9) * y_share
    groups: list[tuple[list[int], tuple[float, float]]] = []
    for row, cost, sigma in finite:
        for rows, (gx, gy) in groups:
            if abs(cost - gx) <= dx and abs(sigma - gy) <= dy:
                rows.append(row)
                break
        else:
            groups.append(([row], (cost, sigma)))
    return groups


class CostAccuracyChart(QWidget):
    """Scatter of relative cost (x) against mean σz (y), Pareto front as a line.

    Signals
    -------
    scenario_clicked(int)
        The table row of a clicked point.
    """

    scenario_clicked = Signal(int)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.plot_widget = pg.PlotWidget()
        self.plot = paper_plot(self.plot_widget, "Cost vs accuracy (Fig. 6)")
        self.plot.setMenuEnabled(False)
        axis_label(self.plot, "bottom", "relative cost (normal stereo = 1)")
        axis_label(self.plot, "left", "mean σz over the region (m)")
        legend = self.plot.addLegend(offset=(-8, 8), labelTextColor=TEXT_COLOR,
                                     brush=pg.mkBrush(255, 255, 255, 210))
        self.front_line = pg.PlotDataItem(pen=pg.mkPen(FRONT_COLOR, width=2, style=Qt.PenStyle.DashLine))
        self.plot.addItem(self.front_line)
        self.scatter = pg.ScatterPlotItem(size=11, brush=pg.mkBrush(POINT_COLOR), hoverable=True, tip=self._tip,
                                          hoverPen=pg.mkPen(SELECTED_COLOR, width=2))
        self.scatter.sigClicked.connect(self._on_clicked)
        self.plot.addItem(self.scatter)
        # The front's points, drawn above the other dots (and above the front's line).
        self.front_scatter = pg.ScatterPlotItem(size=12, brush=pg.mkBrush(FRONT_COLOR), hoverable=True,
                                                tip=self._tip, hoverPen=pg.mkPen(SELECTED_COLOR, width=2))
        self.front_scatter.sigClicked.connect(self._on_clicked)
        self.front_scatter.setZValue(3)
        self.front_line.setZValue(2)
        self.plot.addItem(self.front_scatter)
        self.selected_marker = pg.ScatterPlotItem(size=22, symbol="o", brush=None,
                                                  pen=pg.mkPen(SELECTED_COLOR, width=2.5))
        self.selected_marker.setZValue(4)
        self.plot.addItem(self.selected_marker)
        legend.addItem(self.scatter, "scenario (table row)")
        legend.addItem(self.front_scatter, "Pareto front (non-dominated)")
        legend.addItem(self.selected_marker, "selected")
        self.labels: list[pg.TextItem] = []
        self.points: list[tuple[str, float, float]] = []
        self.front_rows: list[int] = []
        self.selected: int | None = None
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.plot_widget)

    def set_points(self, points: list[tuple[str, float, float]], selected: int | None) -> None:
        """Show (name, mean σz m, relative cost) per scenario in table order; highlight ``selected``."""
        self.points = list(points)
        self.selected = selected
        self.front_rows = pareto_front(self.points)
        front = set(self.front_rows)
        spots, front_spots = [], []
        for label in self.labels:
            self.plot.removeItem(label)
        self.labels = []
        for row, (name, sigma, cost) in enumerate(self.points):
            if not (math.isfinite(sigma) and math.isfinite(cost)):
                continue
            spot = {"pos": (cost, sigma), "data": row, "pen": pg.mkPen("w", width=1), "symbol": "o"}
            (front_spots if row in front else spots).append(spot)
        for rows, (cost, sigma) in label_groups(self.points):
            # Points that (nearly) coincide share one label, "4, 7", set off to the right.
            # An em space in front: a fixed offset clear of the dot, whatever the label's length.
            label = pg.TextItem("\u2003" + ", ".join(str(r + 1) for r in rows), color=TEXT_COLOR, anchor=(0, 0.5))
            label.setPos(cost, sigma)
            label.setZValue(5)
            self.plot.addItem(label)
            self.labels.append(label)
        self.scatter.setData(spots)
        self.front_scatter.setData(front_spots)
        front_xy = np.array([(self.points[r][2], self.points[r][1]) for r in self.front_rows], dtype=float)
        if len(front_xy):
            self.front_line.setData(front_xy[:, 0], front_xy[:, 1])
        else:
            self.front_line.setData([], [])
        if selected is not None and 0 <= selected < len(self.points) and \
                math.isfinite(self.points[selected][1]) and math.isfinite(self.points[selected][2]):
            _, sigma, cost = self.points[selected]
            self.selected_marker.setData([cost], [sigma])
            name = self.points[selected][0]
            short = name if len(name) <= MAX_TITLE_NAME else name[:MAX_TITLE_NAME - 1] + "…"
            set_title(self.plot, f"Cost vs accuracy (Fig. 6) · <b>{selected + 1}.</b> {_escape(short)}")
        else:
            self.selected_marker.setData([], [])
            set_title(self.plot, "Cost vs accuracy (Fig. 6)")
        self.plot.autoRange(padding=0.12)

    def _tip(self, x: float, y: float, data: object) -> str:
        row = int(data)
        name = self.points[row][0] if 0 <= row < len(self.points) else ""
        front = " (Pareto front)" if row in self.front_rows else ""
        return f"{row + 1}. {name}{front}\nrelative cost {x:.2f}, mean σz {y:.0f} m"

    def _on_clicked(self, _item: pg.ScatterPlotItem, spots, _event) -> None:
        if len(spots):
            self.scenario_clicked.emit(int(spots[0].data()))


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
