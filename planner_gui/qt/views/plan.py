"""Plan view of the whole block: every flight line of the plan, its swaths and the stereo coverage, 1:1 (km).

The data come from `planner_gui.viewdata.block_view` (the core's flight plan);
this module only draws.  Set A lines run up the page (along the block), the
crossing set B of right angle across it; a line's number sits at its end with
an arrow toward the ground it images, above (set A) or right of (set B) the block.  Ground of the block without the stereo
combination is hatched in the warning colour.
"""

from __future__ import annotations

from typing import Callable, Generic, TypeVar

import pyqtgraph as pg
from PySide6.QtCore import QRectF, Qt
from PySide6.QtWidgets import QGraphicsItem, QGraphicsRectItem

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
            self.plot.addItem(item)
            self.items.append(item)
        item = self.items[self.used]
        self.used += 1
        item.setVisible(True)
        return item

    def end(self) -> None:
        for item in self.items[self.used:]:
            item.setVisible(False)


class PlanView(pg.GraphicsLayoutWidget):
    """The block to scale with every line of the plan (one plot, aspect locked 1:1)."""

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
        self.pools = (self.rects, self.lines, self.texts)
        self.layout_shown: BlockView | None = None

    def show_data(self, data: ViewData) -> None:
        view = data.plan
        if view == self.layout_shown:
            return
        self.layout_shown = view
        for pool in self.pools:
            pool.begin()
        self._draw(view)
        for pool in self.pools:
            pool.end()

    def clear_data(self) -> None:
        self.layout_shown = None
        for pool in self.pools:
            pool.begin()
            pool.end()
        set_title(self.plan, "Block plan: no scenario")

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
        item = self.lines.take()
        item.setData(xs, ys)
        item.setPen(pg.mkPen(color, width=width, style=style))

    def _text(self, text: str, x: float, y: float, color: str, anchor: tuple[float, float]) -> None:
        item = self.texts.take()
        item.setText(text, color=color)
        item.setAnchor(anchor)
        item.setPos(x, y)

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
                self._text(f"{line.number}{arrow}", x0, max(before, after), color, anchor=(0.5, 1.0))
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
                self._text(f"{line.number}{arrow}", max(before, after), y0, color, anchor=(0.0, 0.5))
                lo_x, hi_x = min(lo_x, before, after), max(hi_x, before, after)
                lo_y, hi_y = min(lo_y, y0, s0), max(hi_y, y0, s1)
        if plan is None:
            summary = view.message
        else:
            summary = f"{plan.line_count} lines, {plan.line_km:,.0f} line-km"
            if len(plan.lines) > MAX_DRAWN_LINES:
                summary += " (too many to draw one by one)"
        gap = f" · <span style='color:{GAP_COLOR}'>▨ no stereo</span>" if view.gaps_km else ""
        set_title(self.plan, f"Block plan, 1:1 · {summary} · "
                             f"<span style='color:{STEREO_COLOR}'>▭ stereo</span>{gap}")
        # Room above and to the right for the line numbers.
        pad = 0.04 * max(hi_x - lo_x, hi_y - lo_y)
        self.plan.setRange(xRange=(lo_x - pad, hi_x + 3 * pad), yRange=(lo_y - pad, hi_y + 3 * pad), padding=0)


def _paper(plot: pg.PlotItem) -> None:
    let_title_shrink(plot.titleLabel)
    for name in ("left", "bottom"):
        axis = plot.getAxis(name)
        axis.setPen(pg.mkPen(TEXT_COLOR))
        axis.setTextPen(pg.mkPen(TEXT_COLOR))
    plot.showGrid(x=True, y=True, alpha=0.12)


__all__ = ["PlanView", "REGION_COLOR"]
