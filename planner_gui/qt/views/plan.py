"""Plan view of the whole block: every flight line of the plan, its swaths and the stereo coverage, 1:1 (km).

The data come from `planner_gui.viewdata.block_view` (the core's flight plan);
this module only draws.  Set A lines run up the page (along the block), the
crossing set B of right angle across it; a line's number sits at its end with
an arrow toward the ground it images, above (set A) or right of (set B) the block.  Ground of the block without the stereo
combination is hatched in the warning colour.
"""

from __future__ import annotations

import math
from typing import Callable, Generic, TypeVar

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt, Signal
from PySide6.QtGui import QFont, QFontMetricsF, QPainterPath
from PySide6.QtWidgets import QGraphicsItem, QGraphicsPathItem, QGraphicsRectItem

from ...geo.crs import to_wgs84
from ...textformat import percent
from ...viewdata import MapView
from ..compute import BlockView, ViewData
from .style import REGION_COLOR, TEXT_COLOR, axis_label, let_title_shrink, set_title

SET_COLORS = {"A": "#0072B2", "B": "#E69F00"}
STEREO_COLOR = "#009E73"
GAP_COLOR = "#D62728"
BLOCK_COLOR = "#333333"
MAX_DRAWN_LINES = 400
"""More lines than this are drawn as their swaths only (labels would be unreadable)."""

Item = TypeVar("Item", bound=QGraphicsItem)


class _Pool(Generic[Item]):
    """Graphics items of one kind, reused between redraws (creating them is the slow part)."""

    def __init__(self, plot: pg.PlotItem, factory: Callable[[], Item]) -> None:
        self.plot, self.factory = plot, factory
        self.items: list[Item] = []
        self.used = 0

    def begin(self) -> None:
        self.used = 0

    def take(self) -> Item:
        if self.used == len(self.items):
            item = self.factory()
            # A text's extent in data units follows the scale: it must never move the range it is drawn in.
            self.plot.addItem(item, ignoreBounds=isinstance(item, pg.TextItem))
            self.items.append(item)
        item = self.items[self.used]
        self.used += 1
        item.setVisible(True)
        return item

    def end(self) -> None:
        for item in self.items[self.used:]:
            item.setVisible(False)


class PlanView(pg.GraphicsLayoutWidget):
    """The block to scale with every line of the plan (one plot, aspect locked 1:1).

    With a located block it is a map in the planning CRS (easting/northing, km): the polygon, every line
    numbered with an arrow toward the ground it images, the swaths, the stereo coverage, ground without
    stereo in the warning colour, a scale bar, grid north, the block's figures, and a hover read-out in
    latitude/longitude and E/N (signal ``hovered``).
    """

    hovered = Signal(str)

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        self.setBackground("w")
        self.plan = self.addPlot(row=0, col=0)
        _paper(self.plan)
        self.plan.setMenuEnabled(False)
        self.plan.setAspectLocked(True)
        axis_label(self.plan, "bottom", "across the block (km)")
        axis_label(self.plan, "left", "along (km)")
        self.rects = _Pool(self.plan, lambda: QGraphicsRectItem())
        self.lines = _Pool(self.plan, pg.PlotDataItem)
        self.texts = _Pool(self.plan, pg.TextItem)
        self.paths = _Pool(self.plan, lambda: QGraphicsPathItem())
        self.pools = (self.rects, self.lines, self.texts, self.paths)
        self.layout_shown: BlockView | None = None
        self._batches: dict[tuple[str, float, Qt.PenStyle], tuple[list[float], list[float]]] = {}
        """The lines of one redraw by pen: one item a pen (NaN between lines), not one a line (issue 24, item 16:
        the items' layout and paint were most of a redraw)."""
        self.plan.scene().sigMouseMoved.connect(self._hover)
        self._numbers: list[tuple] = []
        self.plan.getViewBox().sigResized.connect(self._thin_numbers)
        self.plan.getViewBox().sigRangeChanged.connect(self._thin_numbers)
        # The map's figures and grid north: a caption row under the plot, never over the lines (issue 24
        # item 10: inside the view, the aspect lock could leave the lines' ends under it); no row without a map.
        self.map_figures = self.addLabel("", row=1, col=0, justify="left", color=BLOCK_COLOR, size="8pt")
        self._show_caption(False)

    def show_data(self, data: ViewData) -> None:
        view = data.plan
        if view == self.layout_shown:
            return
        self.layout_shown = view
        for pool in self.pools:
            pool.begin()
        self._numbers = []
        self._show_caption(view.map is not None)
        self._batches = {}
        if view.map is not None:
            self._draw_map(view.map)
        else:
            self._draw(view)
        self._flush_lines()
        for pool in self.pools:
            pool.end()

    def clear_data(self) -> None:
        self.layout_shown = None
        self._numbers = []
        self._show_caption(False)
        for pool in self.pools:
            pool.begin()
            pool.end()
        set_title(self.plan, "Block plan: no scenario")

    def _show_caption(self, shown: bool) -> None:
        """The map's caption row: its height when shown, none when not (a hidden item keeps its row)."""
        self.map_figures.setVisible(shown)
        self.map_figures.setMaximumHeight(1_000.0 if shown else 0.0)
        self.map_figures.setMinimumHeight(0.0)

    # -- drawing ---------------------------------------------------------------------

    def _rect(self, x: float, y: float, w: float, h: float, color: str, alpha: int,
              outline: str | None = None, hatch: bool = False) -> None:
        item = self.rects.take()
        item.setRect(QRectF(x, y, w, h))
        fill = pg.mkColor(color)
        fill.setAlpha(alpha)
        brush = pg.mkBrush(fill)
        if hatch:
            brush.setStyle(Qt.BrushStyle.BDiagPattern)
        item.setBrush(brush)
        item.setPen(pg.mkPen(outline, width=2) if outline else pg.mkPen(None))
        item.setZValue(-5 if outline else -10)

    def _line(self, xs: list[float], ys: list[float], color: str, width: float = 2.0,
              style: Qt.PenStyle = Qt.PenStyle.SolidLine) -> None:
        xs_all, ys_all = self._batches.setdefault((color, width, style), ([], []))
        if xs_all:
            xs_all.append(math.nan)
            ys_all.append(math.nan)
        xs_all.extend(xs)
        ys_all.extend(ys)

    def _flush_lines(self) -> None:
        """Draw the lines `_line` collected: one pooled item a pen."""
        for (color, width, style), (xs, ys) in self._batches.items():
            item = self.lines.take()
            item.setData(np.asarray(xs, float), np.asarray(ys, float), connect="finite",
                         pen=pg.mkPen(color, width=width, style=style))
        self._batches = {}

    def _text(self, text: str, x: float, y: float, color: str, anchor: tuple[float, float]) -> pg.TextItem:
        item = self.texts.take()
        item.setText(text, color=color)
        item.setAnchor(anchor)
        item.setPos(x, y)
        return item

    def _draw(self, view: BlockView) -> None:
        width, length = view.width_km, view.length_km
        for x0, x1 in view.stereo_km:
            self._rect(x0, 0.0, x1 - x0, length, STEREO_COLOR, 45)
        for x0, x1 in view.gaps_km:
            self._rect(x0, 0.0, x1 - x0, length, GAP_COLOR, 160, hatch=True)
        self._rect(0.0, 0.0, width, length, BLOCK_COLOR, 0, outline=BLOCK_COLOR)
        lo_x, hi_x, lo_y, hi_y = 0.0, width, 0.0, length
        plan = view.plan
        drawn = plan.lines if plan is not None and len(plan.lines) <= MAX_DRAWN_LINES else ()
        km = 1 / 1000.0
        numbers: list[tuple] = []  # (position across its set, set, text, x, y, colour, anchor)
        for line in drawn:
            color = SET_COLORS.get(line.set, TEXT_COLOR)
            (x0, y0), (x1, y1) = line.endpoints_xy()
            x0, y0, x1, y1 = x0 * km, y0 * km, x1 * km, y1 * km
            s0, s1 = (v * km for v in line.swath_across_m())
            run_in, run_out = line.run_in_m * km, line.run_out_m * km
            if line.set == "A":
                self._rect(s0, 0.0, s1 - s0, length, color, 14)
                ys = sorted((y0, y1))
                self._line([x0, x0], ys, color)
                before, after = y0 - line.direction * run_in, y1 + line.direction * run_out
                self._line([x0, x0], [before, y0], color, 1.0, Qt.PenStyle.DashLine)
                self._line([x0, x0], [y1, after], color, 1.0, Qt.PenStyle.DashLine)
                arrow = "→" if line.ground_look > 0 else "←"
                numbers.append((x0, "A", f"{line.number}{arrow}", x0, max(before, after), color, (0.5, 1.0)))
                lo_x, hi_x = min(lo_x, x0, s0), max(hi_x, x0, s1)
                lo_y, hi_y = min(lo_y, before, after), max(hi_y, before, after)
            else:
                self._rect(0.0, s0, width, s1 - s0, color, 14)
                xs = sorted((x0, x1))
                self._line(xs, [y0, y0], color)
                before, after = x0 - line.direction * run_in, x1 + line.direction * run_out
                self._line([before, x0], [y0, y0], color, 1.0, Qt.PenStyle.DashLine)
                self._line([x1, after], [y0, y0], color, 1.0, Qt.PenStyle.DashLine)
                arrow = "↑" if line.ground_look > 0 else "↓"
                numbers.append((y0, "B", f"{line.number}{arrow}", max(before, after), y0, color, (0.0, 0.5)))
                lo_x, hi_x = min(lo_x, before, after), max(hi_x, before, after)
                lo_y, hi_y = min(lo_y, y0, s0), max(hi_y, y0, s1)
        if plan is None:
            summary = view.message
        else:
            summary = f"{plan.line_count} lines, {plan.line_km:,.0f} line-km"
            if len(plan.lines) > MAX_DRAWN_LINES:
                summary += " (too many to draw one by one)"
        gap = f" · <span style='color:{GAP_COLOR}'>▨ no stereo</span>" if view.gaps_km else ""
        axis_label(self.plan, "bottom", "across the block (km)")
        axis_label(self.plan, "left", "along (km)")
        set_title(self.plan, f"Block plan, 1:1 · {summary} · "
                             f"<span style='color:{STEREO_COLOR}'>▭ stereo</span>{gap}")
        # Room above and to the right for the line numbers.
        pad = 0.04 * max(hi_x - lo_x, hi_y - lo_y)
        self.plan.setRange(xRange=(lo_x - pad, hi_x + 3 * pad), yRange=(lo_y - pad, hi_y + 3 * pad), padding=0)
        self._draw_numbers(numbers, (hi_x - lo_x + 4 * pad, hi_y - lo_y + 4 * pad))

    def _draw_numbers(self, numbers: list[tuple], _extent_km: tuple[float, float] | None = None) -> None:
        """Draw every line's number; `_thin_numbers` then shows those that do not overlap (again whenever
        the view is resized: the aspect lock decides the scale only then)."""
        self._numbers = [(number, self._text(*number[2:6], anchor=number[6])) for number in numbers]
        self._thin_numbers()

    def _thin_numbers(self, *_args) -> None:
        """In flying order, hide a number whose label box (about "00→" wide, a line high, at the view's
        scale) would touch one already shown; the first stays, and the last rather than its near neighbour."""
        numbers = getattr(self, "_numbers", [])
        if not numbers:
            return
        px_x, px_y = self.plan.getViewBox().viewPixelSize()
        metrics = QFontMetricsF(QFont())  # a TextItem's font
        room = ((metrics.horizontalAdvance("00→") + 4) * abs(px_x), (metrics.height() + 2) * abs(px_y))

        def apart(a: tuple, b: tuple) -> bool:
            return abs(a[3] - b[3]) >= room[0] or abs(a[4] - b[4]) >= room[1]

        kept: list[tuple] = []
        for number, _item in numbers:
            if all(apart(number, other) for other in kept):
                kept.append(number)
        last = numbers[-1][0]
        if last not in kept:
            kept = [n for n in kept if n is kept[0] or apart(n, last)]
            if apart(kept[0], last):
                kept.append(last)
        shown = {id(n) for n in kept}
        for number, item in numbers:
            item.setVisible(id(number) in shown)

    # -- the located block as a map ------------------------------------------------------

    def _path(self, polygons, color: str, alpha: int, outline: str | None = None, hatch: bool = False,
              z: float = -10) -> None:
        for rings in polygons:
            path = QPainterPath()
            path.setFillRule(Qt.FillRule.OddEvenFill)
            for ring in rings:
                path.moveTo(QPointF(*ring[0]))
                for point in ring[1:]:
                    path.lineTo(QPointF(*point))
                path.closeSubpath()
            item = self.paths.take()
            item.setPath(path)
            fill = pg.mkColor(color)
            fill.setAlpha(alpha)
            brush = pg.mkBrush(fill)
            if hatch:
                brush.setStyle(Qt.BrushStyle.BDiagPattern)
            item.setBrush(brush)
            pen = pg.mkPen(outline, width=2) if outline else pg.mkPen(None)
            pen.setCosmetic(True)
            item.setPen(pen)
            item.setZValue(z)

    def _draw_map(self, view: MapView) -> None:
        self._path(view.stereo_km, STEREO_COLOR, 55, z=-12)
        self._path(view.gaps_km, GAP_COLOR, 170, hatch=True, z=-11)
        self._path(view.swaths_km, SET_COLORS["A"], 12, z=-13)
        self._path([view.polygon_km], BLOCK_COLOR, 0, outline=BLOCK_COLOR, z=-5)
        xs = [p[0] for ring in view.polygon_km for p in ring]
        ys = [p[1] for ring in view.polygon_km for p in ring]
        drawn = view.lines if len(view.lines) <= MAX_DRAWN_LINES else ()
        numbers: list[tuple] = []
        for line in drawn:
            color = SET_COLORS.get(line.set, TEXT_COLOR)
            (e0, n0), (e1, n1) = line.start_km, line.end_km
            self._line([e0, e1], [n0, n1], color)
            length = max(((e1 - e0) ** 2 + (n1 - n0) ** 2) ** 0.5, 1e-9)
            tip = 0.06 * length
            mid = ((e0 + e1) / 2, (n0 + n1) / 2)
            lx, ly = line.look_vector
            self._line([mid[0], mid[0] + tip * lx], [mid[1], mid[1] + tip * ly], color, 1.5)
            numbers.append((0.0, line.set, f"{line.number}", e1, n1, color, (0.5, 0.5)))
            xs += [e0, e1]
            ys += [n0, n1]
        lo_x, hi_x, lo_y, hi_y = min(xs), max(xs), min(ys), max(ys)
        span = max(hi_x - lo_x, hi_y - lo_y, 1e-6)
        pad = 0.05 * span
        self.plan.setRange(xRange=(lo_x - pad, hi_x + pad), yRange=(lo_y - 3 * pad, hi_y + 4 * pad), padding=0)
        self._draw_numbers(numbers, (hi_x - lo_x + 2 * pad, hi_y - lo_y + 7 * pad))
        # Scale bar (a round length near a fifth of the width) and grid north, in map units.
        bar = _round_length(0.2 * (hi_x - lo_x + 2 * pad))
        x0, y0 = lo_x, lo_y - 2 * pad
        self._line([x0, x0 + bar], [y0, y0], BLOCK_COLOR, 3.0)
        self._text(f"{bar:g} km", x0 + 1.05 * bar, y0, BLOCK_COLOR, anchor=(0.0, 0.5))  # beside it, not up on the lines
        self.map_figures.setText(f"{view.area_km2:,.1f} km² · {len(view.lines)} lines · {view.line_km:,.0f} line-km"
                                 f" · {view.flight_hours:,.1f} h · stereo {percent(view.stereo_share)} · ▲ N: grid north up")
        gap = f" · <span style='color:{GAP_COLOR}'>▨ no stereo</span>" if view.gaps_km else ""
        set_title(self.plan, f"Map, {view.crs}, lines at {view.heading_deg:.0f}° (grid north up) · "
                             f"<span style='color:{STEREO_COLOR}'>▭ stereo</span>{gap}")
        axis_label(self.plan, "bottom", f"easting (km, {view.crs})")
        axis_label(self.plan, "left", "northing (km)")

    def _hover(self, position) -> None:
        view = self.layout_shown
        if view is None or view.map is None or not self.plan.sceneBoundingRect().contains(position):
            return
        point = self.plan.getViewBox().mapSceneToView(position)
        self.hovered.emit(self.readout_at(point.x(), point.y()))

    def readout_at(self, easting_km: float, northing_km: float) -> str:
        """Latitude/longitude and easting/northing of a map point (km in the planning CRS)."""
        view = self.layout_shown
        if view is None or view.map is None:
            return ""
        lon, lat = to_wgs84(view.map.crs, easting_km * 1000.0, northing_km * 1000.0)
        return (f"{abs(lat):.5f}° {'N' if lat >= 0 else 'S'}, {abs(lon):.5f}° {'E' if lon >= 0 else 'W'} · "
                f"E {easting_km:,.3f} km, N {northing_km:,.3f} km ({view.map.crs})")


def _round_length(length_km: float) -> float:
    """1, 2 or 5 × 10^k km, no more than ``length_km``."""
    if length_km <= 0:
        return 1.0
    decade = 10 ** math.floor(math.log10(length_km))
    return max(step * decade for step in (1, 2, 5) if step * decade <= length_km)


def _paper(plot: pg.PlotItem) -> None:
    let_title_shrink(plot.titleLabel)
    for name in ("left", "bottom"):
        axis = plot.getAxis(name)
        axis.setPen(pg.mkPen(TEXT_COLOR))
        axis.setTextPen(pg.mkPen(TEXT_COLOR))
    plot.showGrid(x=True, y=True, alpha=0.12)


__all__ = ["PlanView", "REGION_COLOR"]
