"""Cost against accuracy of every scenario, with the Pareto front (Graham's Figure 6), in money.

x is the bid total (the table's "Bid total": over the located block when there is one) or, as an option,
the relative cost of Table 1; y is the mean σz over the region.  A scenario that meets the requirement over
the whole block is drawn in one colour and one that does not in another; a cross marks a plan whose lines
leave part of the block without stereo; the selected row's requirement is a horizontal line.  Labels
name the table rows; points that coincide on screen share one label, and labels are placed, in pixels,
where they cover no other label and no point (a label with no room left is hidden: the point's tooltip
still names it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt, QTimer, Signal
from PySide6.QtWidgets import QComboBox, QHBoxLayout, QLabel, QVBoxLayout, QWidget

from ...core.pareto import pareto_front_order
from ...textformat import percent, relative_cost_text
from .style import REQUIREMENT_COLOR, TEXT_COLOR, apply_ranges, axis_label, paper_plot, set_title
from .lazy_tab import LazyTab

PASS_COLOR = "#009E73"
FAIL_COLOR = "#E69F00"
FRONT_COLOR = "#0072B2"
SELECTED_COLOR = "#222222"
GAP_COLOR = "#222222"
MAX_TITLE_NAME = 30
"""Characters of the selected scenario's name in the title (the tooltip has it all)."""
POINT_SIZE = 11
COINCIDE_PX = 6.0
"""Points closer than this on screen share one label."""
LABEL_GAP_PX = 4.0
X_AXES = ("bid_total", "relative_cost")


@dataclass(frozen=True)
class ChartPoint:
    """One scenario on the chart (the table's computed columns of its row)."""

    name: str
    mean_sigma_z_m: float
    relative_cost: float
    bid_total: float
    required_sigma_z_m: float
    share_within_requirement: float
    stereo_share: float

    @property
    def passes(self) -> bool:
        """The whole block is within the requirement (the search's feasibility, SPEC §13)."""
        return self.share_within_requirement >= 1.0

    @property
    def has_stereo_gaps(self) -> bool:
        return not self.stereo_share >= 1.0

    def x(self, axis: str) -> float:
        return self.bid_total if axis == "bid_total" else self.relative_cost


def pareto_front(points: list[ChartPoint], axis: str = "bid_total") -> list[int]:
    """Rows of the non-dominated points in cost (``axis``) and mean σz, cheapest first
    (:func:`planner_gui.core.pareto.non_dominated`)."""
    costs = np.array([p.x(axis) for p in points], dtype=float)
    sigmas = np.array([p.mean_sigma_z_m for p in points], dtype=float)
    return [int(row) for row in pareto_front_order(costs, sigmas)]


def _finite(point: ChartPoint, axis: str) -> bool:
    return math.isfinite(point.mean_sigma_z_m) and math.isfinite(point.x(axis))


def label_groups(positions: list[tuple[int, float, float]], within_px: float = COINCIDE_PX
                 ) -> list[tuple[list[int], tuple[float, float]]]:
    """Rows whose points lie within ``within_px`` pixels of the first of a group: one label names them all.

    Parameters
    ----------
    positions
        (row, x, y) of each point in pixels (scene coordinates).

    Returns
    -------
    list of (rows, (x, y) of the group's first point)
    """
    groups: list[tuple[list[int], tuple[float, float]]] = []
    for row, x, y in positions:
        for rows, (gx, gy) in groups:
            if math.hypot(x - gx, y - gy) <= within_px:
                rows.append(row)
                break
        else:
            groups.append(([row], (x, y)))
    return groups


def place_labels(anchors: list[tuple[float, float]], sizes: list[tuple[float, float]],
                 obstacles: list[QRectF], bounds: QRectF) -> list[QRectF | None]:
    """Rectangles for labels of ``sizes`` near ``anchors`` that overlap no obstacle, no other label
    and stay within ``bounds`` (all in pixels); None where no such place was found.

    Candidates are tried right, left, above, below and on the diagonals of the anchor, at growing
    distances; the first that fits is kept (greedy, in the order given).
    """
    # Plain (left, top, right, bottom) floats: QRectF's calls through the bindings were most of a layout.
    def edges(rect: QRectF) -> tuple[float, float, float, float]:
        return rect.left(), rect.top(), rect.right(), rect.bottom()

    def overlap(a: tuple[float, float, float, float], b: tuple[float, float, float, float]) -> bool:
        return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]  # QRectF.intersects: an area shared

    blocked = [edges(o) for o in obstacles]
    b_left, b_top, b_right, b_bottom = edges(bounds)
    placed: list[tuple[float, float, float, float]] = []
    out: list[QRectF | None] = []
    for (ax, ay), (width, height) in zip(anchors, sizes):
        found = None
        for distance in (POINT_SIZE / 2 + 2, POINT_SIZE + 6, 2 * POINT_SIZE + 8, 3 * POINT_SIZE + 12,
                         4 * POINT_SIZE + 16, 6 * POINT_SIZE + 20):
            candidates = (
                (ax + distance, ay - height / 2), (ax - distance - width, ay - height / 2),
                (ax - width / 2, ay - distance - height), (ax - width / 2, ay + distance),
                (ax + distance, ay - distance - height), (ax + distance, ay + distance),
                (ax - distance - width, ay - distance - height), (ax - distance - width, ay + distance),
            )
            for left, top in candidates:
                right, bottom = left + width, top + height
                if not (b_left <= left and right <= b_right and b_top <= top and bottom <= b_bottom):
                    continue
                padded = (left - 1, top - 1, right + 1, bottom + 1)
                if any(overlap(padded, other) for other in placed) or any(overlap(padded, o) for o in blocked):
                    continue
                found = (left, top, right, bottom)
                break
            if found is not None:
                break
        out.append(None if found is None else QRectF(found[0], found[1], width, height))
        if found is not None:
            placed.append(found)
    return out


class CostAccuracyChart(LazyTab):
    """Scatter of the bid total (or relative cost) against mean σz, the Pareto front as a line.

    Signals
    -------
    scenario_clicked(int)
        The table row of a clicked point.
    """

    scenario_clicked = Signal(int)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.currency = ""
        self.axis = "bid_total"
        self.x_choice = QComboBox()
        self.x_choice.setObjectName("costAxis")
        self.x_choice.addItem("Bid total (money)", "bid_total")
        self.x_choice.addItem("Relative cost (normal stereo = 1)", "relative_cost")
        self.x_choice.setToolTip("The chart's x axis: the bid in money (default) or Table 1's relative cost")
        self.x_choice.currentIndexChanged.connect(lambda _i: self.set_axis(self.x_choice.currentData()))
        self.plot_widget = pg.PlotWidget()
        self.plot = paper_plot(self.plot_widget, "Cost vs accuracy (Fig. 6)")
        axis_label(self.plot, "left", "mean σz over the region (m)")
        self.front_line = pg.PlotDataItem(pen=pg.mkPen(FRONT_COLOR, width=2, style=Qt.PenStyle.DashLine))
        self.front_line.setZValue(2)
        self.plot.addItem(self.front_line)
        self.requirement_line = pg.InfiniteLine(angle=0, movable=False,
                                                pen=pg.mkPen(REQUIREMENT_COLOR, width=1.5,
                                                             style=Qt.PenStyle.DotLine))
        self.requirement_line.setZValue(1)
        self.plot.addItem(self.requirement_line)
        self.pass_scatter = self._scatter(PASS_COLOR)
        self.fail_scatter = self._scatter(FAIL_COLOR)
        # The front's points: a ring around each (their fill still says pass or fail).
        self.front_scatter = pg.ScatterPlotItem(size=POINT_SIZE + 7, symbol="o", brush=None,
                                                pen=pg.mkPen(FRONT_COLOR, width=2))
        self.front_scatter.setZValue(4)
        self.plot.addItem(self.front_scatter)
        self.gap_scatter = pg.ScatterPlotItem(size=POINT_SIZE - 2, symbol="x", brush=pg.mkBrush(GAP_COLOR),
                                              pen=None)
        self.gap_scatter.setZValue(5)
        self.plot.addItem(self.gap_scatter)
        self.selected_marker = pg.ScatterPlotItem(size=POINT_SIZE + 14, symbol="o", brush=None,
                                                  pen=pg.mkPen(SELECTED_COLOR, width=2.5))
        self.selected_marker.setZValue(6)
        self.plot.addItem(self.selected_marker)
        # The marks drawn over the dots take the click on them: they pass on their row.
        for overlay in (self.front_scatter, self.gap_scatter, self.selected_marker):
            overlay.sigClicked.connect(self._on_clicked)
        # The legend is below the plot, not over it: the labels and points keep the whole plot.
        self.legend = QLabel(
            f"<span style='color:{PASS_COLOR}'>●</span> meets the requirement over the block &nbsp; "
            f"<span style='color:{FAIL_COLOR}'>●</span> does not &nbsp; ✕ stereo over part of the block only "
            f"(⚠ after the row) &nbsp; <span style='color:{FRONT_COLOR}'>◯ ┄</span> Pareto front &nbsp; "
            f"<span style='color:{REQUIREMENT_COLOR}'>┈</span> required σz (selected row)")
        self.legend.setWordWrap(True)
        self.legend.setStyleSheet(f"color: {TEXT_COLOR};")
        self.labels: list[pg.TextItem] = []
        self.leaders: list[pg.PlotDataItem] = []
        """Thin lines from a point to its label where the label had to go farther than beside it."""
        self.label_rows: list[list[int]] = []
        self._label_pool: list[pg.TextItem] = []
        self._leader_pool: list[pg.PlotDataItem] = []
        """Labels and leaders added to the plot once and reused (hidden when not needed): creating and adding
        pyqtgraph items was most of a layout's 65–85 ms (issue 24, item 16)."""
        self._label_sizes: dict[str, tuple[float, float]] = {}
        self._measure = pg.TextItem("", color=TEXT_COLOR, anchor=(0, 0))  # sizes a label; never shown
        self._laid_out: tuple | None = None
        """What the last layout was made from: the same again lays nothing out."""
        self.points: list[ChartPoint] = []
        self.front_rows: list[int] = []
        self.selected: int | None = None
        self._labels_stale = False
        self._points_stale = False
        """`set_points` behind another tab: the points are drawn when the chart is shown."""
        self._layout_timer = QTimer(self)
        self._layout_timer.setSingleShot(True)
        self._layout_timer.setInterval(0)
        self._layout_timer.timeout.connect(self.layout_labels)
        view = self.plot.getViewBox()
        view.sigResized.connect(self._layout_timer.start)
        view.sigRangeChanged.connect(self._layout_timer.start)
        top = QHBoxLayout()
        top.setContentsMargins(4, 2, 4, 0)
        top.addWidget(QLabel("x axis:"))
        top.addWidget(self.x_choice)
        top.addStretch(1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        layout.addLayout(top)
        layout.addWidget(self.plot_widget, 1)
        layout.addWidget(self.legend)
        self._label_axis()

    def _scatter(self, color: str) -> pg.ScatterPlotItem:
        scatter = pg.ScatterPlotItem(size=POINT_SIZE, brush=pg.mkBrush(color), pen=pg.mkPen("w", width=1),
                                     hoverable=True, tip=self._tip, hoverPen=pg.mkPen(SELECTED_COLOR, width=2))
        scatter.setZValue(3)
        scatter.sigClicked.connect(self._on_clicked)
        self.plot.addItem(scatter)
        return scatter

    def _label_axis(self) -> None:
        if self.axis == "bid_total":
            unit = f" ({self.currency})" if self.currency else ""
            axis_label(self.plot, "bottom", f"bid total{unit}")
        else:
            axis_label(self.plot, "bottom", "relative cost (normal stereo = 1)")

    def set_axis(self, axis: str) -> None:
        """Plot against ``"bid_total"`` (money) or ``"relative_cost"``."""
        if axis not in X_AXES:
            raise ValueError(f"axis must be one of {X_AXES}, got {axis!r}")
        if axis == self.axis:
            return
        self.axis = axis
        index = X_AXES.index(axis)
        if self.x_choice.currentIndex() != index:
            self.x_choice.setCurrentIndex(index)
        self._label_axis()
        self.set_points(self.points, self.selected, self.currency)

    def set_points(self, points: list[ChartPoint], selected: int | None, currency: str | None = None,
                   basis: str = "the region") -> None:
        """Show one `ChartPoint` per scenario in table order; highlight ``selected``; ``basis`` names what
        the σz is over (the region, or the terrain when the points are a DEM's figures)."""
        axis_label(self.plot, "left", f"mean σz over {basis} (m)")
        if currency is not None and currency != self.currency:
            self.currency = currency
            self._label_axis()
        self.points = list(points)
        self.selected = selected
        self.front_rows = pareto_front(self.points, self.axis)
        if self.window() is not self and not self.isVisibleTo(self.window()):
            self._points_stale = True  # behind another tab: drawn when shown (issue 24, item 16)
            return
        self._draw_points()

    def _draw_points(self) -> None:
        """The scatters, the front, the requirement, the selected row and the range of `points`."""
        self._points_stale = False
        axis, selected = self.axis, self.selected
        front = set(self.front_rows)
        passing, failing, gaps, rings = [], [], [], []
        for row, point in enumerate(self.points):
            if not _finite(point, axis):
                continue
            pos = (point.x(axis), point.mean_sigma_z_m)
            (passing if point.passes else failing).append({"pos": pos, "data": row})
            if point.has_stereo_gaps:
                gaps.append({"pos": pos, "data": row})
            if row in front:
                rings.append({"pos": pos, "data": row})
        self.pass_scatter.setData(passing)
        self.fail_scatter.setData(failing)
        self.gap_scatter.setData(gaps)
        self.front_scatter.setData(rings)
        front_xy = np.array([(self.points[r].x(axis), self.points[r].mean_sigma_z_m) for r in self.front_rows],
                            dtype=float).reshape(-1, 2)
        self.front_line.setData(front_xy[:, 0], front_xy[:, 1])
        requirement = self.requirement_m()
        self.requirement_line.setVisible(requirement is not None)
        if requirement is not None:
            self.requirement_line.setValue(requirement)
        if selected is not None and 0 <= selected < len(self.points) and _finite(self.points[selected], axis):
            point = self.points[selected]
            self.selected_marker.setData([point.x(axis)], [point.mean_sigma_z_m], data=[selected])
            short = point.name if len(point.name) <= MAX_TITLE_NAME else point.name[:MAX_TITLE_NAME - 1] + "…"
            set_title(self.plot, f"Cost vs accuracy (Fig. 6) · <b>{selected + 1}.</b> {_escape(short)}")
        else:
            self.selected_marker.setData([], [])
            set_title(self.plot, "Cost vs accuracy (Fig. 6)")
        self._fit(requirement)
        # The range now, and the labels placed on it in this pass: one paint, not one before the labels
        # and one after (a hidden tab's labels wait until it is shown: 65–85 ms an edit).
        apply_ranges(self.plot_widget)
        self._layout_timer.stop()
        self.layout_labels()

    def requirement_m(self) -> float | None:
        """The required σz drawn: the selected row's, or the one every row shares; None otherwise."""
        if self.selected is not None and 0 <= self.selected < len(self.points):
            value = self.points[self.selected].required_sigma_z_m
            return value if math.isfinite(value) else None
        values = {p.required_sigma_z_m for p in self.points if math.isfinite(p.required_sigma_z_m)}
        return values.pop() if len(values) == 1 else None

    def _fit(self, requirement: float | None) -> None:
        xs = [p.x(self.axis) for p in self.points if _finite(p, self.axis)]
        ys = [p.mean_sigma_z_m for p in self.points if _finite(p, self.axis)]
        if requirement is not None:
            ys.append(requirement)
        if not xs:
            self.plot.autoRange()
            return
        x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
        # Room around the points for their labels (the chart cannot be panned).
        dx = max(x1 - x0, abs(x1) * 0.02, 1e-9) * 0.15
        dy = max(y1 - y0, abs(y1) * 0.05, 1e-9) * 0.12
        self.plot.setXRange(x0 - dx, x1 + dx, padding=0)
        self.plot.setYRange(max(0.0, y0 - dy) if y0 >= 0 else y0 - dy, y1 + dy, padding=0)

    def catch_up(self) -> None:
        """Draw the points set while the chart was behind another tab, and lay its labels out again."""
        if not self.shown():
            return
        if self._points_stale:
            self._draw_points()
        if self._labels_stale:
            self._layout_timer.start()

    def layout_labels(self) -> None:
        """Label the points so that no two labels overlap and no label covers a point (in pixels).

        Only while the chart is visible (its tab hidden: marked stale and done when shown)."""
        if not self.isVisible():
            self._labels_stale = True
            return
        self._labels_stale = False
        view = self.plot.getViewBox()
        bounds = view.sceneBoundingRect()
        if bounds.width() < 10 or bounds.height() < 10:
            self._laid_out = None
            self._show_labels([], [], [])
            return
        positions = []
        for row, point in enumerate(self.points):
            if _finite(point, self.axis):
                scene = view.mapViewToScene(QPointF(point.x(self.axis), point.mean_sigma_z_m))
                positions.append((row, scene.x(), scene.y()))
        # The selected row and the front are labelled first, so that they get the nearest places.
        first = {self.selected, *self.front_rows}
        positions.sort(key=lambda p: (p[0] not in first, p[0]))
        texts_of = [f"{r + 1}{'⚠' if p.has_stereo_gaps else ''}" for r, p in enumerate(self.points)]
        inputs = (tuple((r, round(x, 1), round(y, 1)) for r, x, y in positions), tuple(texts_of),
                  (bounds.x(), bounds.y(), bounds.width(), bounds.height()))
        if inputs == self._laid_out:
            return
        self._laid_out = inputs
        groups = label_groups(positions)
        half = POINT_SIZE / 2 + 1
        obstacles = [QRectF(x - half, y - half, 2 * half, 2 * half) for _, x, y in positions]
        texts, sizes = [], []
        for rows, _ in groups:
            rows.sort()
            text = ", ".join(texts_of[r] for r in rows)
            texts.append(text)
            sizes.append(self._label_size(text))
        rects = place_labels([anchor for _, anchor in groups], sizes, obstacles, bounds)
        placed, rows_placed, leaders = [], [], []
        for (rows, (ax, ay)), text, rect in zip(groups, texts, rects):
            if rect is None:
                continue
            placed.append((text, view.mapSceneToView(rect.topLeft())))
            rows_placed.append(rows)
            near_x, near_y = min(max(ax, rect.left()), rect.right()), min(max(ay, rect.top()), rect.bottom())
            if math.hypot(near_x - ax, near_y - ay) > POINT_SIZE + 2:
                ends = [view.mapSceneToView(QPointF(ax, ay)), view.mapSceneToView(QPointF(near_x, near_y))]
                leaders.append(([p.x() for p in ends], [p.y() for p in ends]))
        self._show_labels(placed, rows_placed, leaders)

    def _label_size(self, text: str) -> tuple[float, float]:
        size = self._label_sizes.get(text)
        if size is None:
            self._measure.setText(text)
            rect = self._measure.textItem.boundingRect()
            size = self._label_sizes[text] = (rect.width(), rect.height())
        return size

    def _label_item(self, index: int) -> pg.TextItem:
        while len(self._label_pool) <= index:
            item = pg.TextItem("", color=TEXT_COLOR, anchor=(0, 0))
            item.setZValue(7)
            item.setVisible(False)
            self.plot.addItem(item, ignoreBounds=True)  # placed in pixels: it must not move the range it fits
            self._label_pool.append(item)
        return self._label_pool[index]

    def _show_labels(self, placed: list, rows: list[list[int]], leaders: list) -> None:
        """Show ``placed`` (text, top-left in data coordinates) and ``leaders`` (xs, ys) on pooled items."""
        for index, (text, top_left) in enumerate(placed):
            item = self._label_item(index)
            if item.textItem.toPlainText() != text:
                item.setText(text)
            if item.pos() != top_left:  # a label that did not move is not laid out again
                item.setPos(top_left)
            if not item.isVisible():
                item.setVisible(True)
        for item in self._label_pool[len(placed):]:
            item.setVisible(False)
        while len(self._leader_pool) < len(leaders):
            leader = pg.PlotDataItem(pen=pg.mkPen("#888888", width=1))
            leader.setZValue(1)
            self.plot.addItem(leader, ignoreBounds=True)
            self._leader_pool.append(leader)
        for leader, (xs, ys) in zip(self._leader_pool, leaders):
            leader.setData(xs, ys)
            leader.setVisible(True)
        for leader in self._leader_pool[len(leaders):]:
            leader.setVisible(False)
        self.labels = self._label_pool[:len(placed)]
        self.label_rows = rows
        self.leaders = self._leader_pool[:len(leaders)]

    def _tip(self, x: float, y: float, data: object) -> str:
        row = int(data)
        if not 0 <= row < len(self.points):
            return ""
        point = self.points[row]
        front = " (Pareto front)" if row in self.front_rows else ""
        verdict = "meets" if point.passes else "does not meet"
        lines = [f"{row + 1}. {point.name}{front}",
                 f"bid {point.bid_total:,.0f} {self.currency}".rstrip() + f", relative cost {relative_cost_text(point.relative_cost)}",
                 f"mean σz {point.mean_sigma_z_m:.1f} m; {verdict} {point.required_sigma_z_m:g} m over the block "
                 f"({percent(point.share_within_requirement)} within)"]
        if point.has_stereo_gaps:
            lines.append(f"⚠ stereo over {percent(point.stereo_share)} of the block")
        return "\n".join(lines)

    def _on_clicked(self, _item: pg.ScatterPlotItem, spots, _event) -> None:
        if len(spots):
            self.scenario_clicked.emit(int(spots[0].data()))


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
