"""Plan view of the flight lines, their swaths and the stereo overlap, to scale (km)."""

from __future__ import annotations

import pyqtgraph as pg
from PySide6.QtCore import QRectF, Qt
from PySide6.QtWidgets import QGraphicsRectItem

from ..compute import FlightLine, PlanLayout, ViewData
from .style import REGION_COLOR, TEXT_COLOR, axis_label, paper_plot, set_title

LINE_COLORS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00")


class PlanView(pg.GraphicsLayoutWidget):
    """Plan (top) and, for parallel modes, an across-track cross-section (bottom), both 1:1."""

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        self.setBackground("w")
        self.plan = self.addPlot(row=0, col=0)
        self.section = self.addPlot(row=1, col=0)
        for plot in (self.plan, self.section):
            _paper(plot)
            plot.setAspectLocked(True)
            plot.setMenuEnabled(False)
        self.ci.layout.setRowStretchFactor(0, 3)
        self.ci.layout.setRowStretchFactor(1, 1)
        axis_label(self.plan, "left", "along track (km)")
        axis_label(self.plan, "bottom", "across track (km)")
        axis_label(self.section, "bottom", "across track (km)")
        axis_label(self.section, "left", "altitude (km)")
        self.layout_shown: PlanLayout | None = None

    def show_data(self, data: ViewData) -> None:
        layout = data.plan
        if layout == self.layout_shown:
            return
        self.layout_shown = layout
        self.plan.clear()
        self.section.clear()
        self._show_section(not layout.right_angle)
        if layout.right_angle:
            self._draw_right_angle(layout)
        else:
            self._draw_parallel(layout)
        set_title(self.plan, f"Plan, to scale · <span style='color:{REGION_COLOR}'>▭ region evaluated</span>")
        self.plan.autoRange(padding=0.04)
        self.section.autoRange(padding=0.06)

    def _show_section(self, visible: bool) -> None:
        # Removed from the layout, not hidden, so that the plan gets the whole height.
        present = self.section in self.ci.items
        if visible and not present:
            self.ci.addItem(self.section, row=1, col=0)
            self.ci.layout.setRowStretchFactor(1, 1)
        elif not visible and present:
            self.ci.removeItem(self.section)

    def clear_data(self) -> None:
        self.layout_shown = None
        self._show_section(True)
        self.plan.clear()
        self.section.clear()
        set_title(self.plan, "Plan: no scenario")

    def _draw_parallel(self, layout: PlanLayout) -> None:
        y0, y1 = layout.region_y_km
        margin = 0.15 * (y1 - y0)
        stacked = len({line.position_km for line in layout.lines}) < len(layout.lines)
        for k, line in enumerate(layout.lines):
            color = LINE_COLORS[k % len(LINE_COLORS)]
            lo, hi = sorted(line.swath_km)
            self.plan.addItem(_rect(lo, y0 - margin, hi - lo, y1 - y0 + 2 * margin, color, 40))
            dash = Qt.PenStyle.DashLine if stacked and k else Qt.PenStyle.SolidLine
            self.plan.plot([line.position_km] * 2, [y0 - margin, y1 + margin],
                           pen=pg.mkPen(color, width=2.5, style=dash))
            self.plan.addItem(pg.ArrowItem(pos=(line.position_km, y1 + margin), angle=90, headLen=12,
                                           brush=color, pen=pg.mkPen(color)))
            # Stacked lines share a track: each label drops one text line below the previous.
            self.plan.addItem(_text(f"{line.label} {'→' if line.look > 0 else '←'} {line.altitude_km:g} km",
                                    line.position_km, y1 + margin, color,
                                    anchor=(-0.05, -1.1 * k if stacked else 0.0)))
            self._draw_section_line(layout, line, color)
        rx0, rx1 = layout.region_x_km
        self.plan.addItem(_rect(rx0, y0, rx1 - rx0, y1 - y0, REGION_COLOR, 55, outline=True))
        self.section.plot([rx0, rx1], [layout.terrain_km] * 2, pen=pg.mkPen(REGION_COLOR, width=5))
        lo = min(min(*l.swath_km, l.position_km) for l in layout.lines)
        hi = max(max(l.swath_km) for l in layout.lines)
        self.section.plot([lo, hi], [layout.terrain_km] * 2, pen=pg.mkPen("#8c6d46", width=1.5))
        set_title(self.section, "Cross-section, to scale: rays to the region's edges")
        axis_label(self.plan, "bottom", "across track (km)")
        axis_label(self.plan, "left", "along track (km)")

    def _draw_section_line(self, layout: PlanLayout, line: FlightLine, color: str) -> None:
        rx0, rx1 = layout.region_x_km
        for edge in (rx0, rx1):
            self.section.plot([line.position_km, edge], [line.altitude_km, layout.terrain_km],
                              pen=pg.mkPen(color, width=1))
        self.section.plot([line.position_km], [line.altitude_km], pen=None, symbol="o",
                          symbolBrush=color, symbolPen=pg.mkPen("w"), symbolSize=9)

    def _draw_right_angle(self, layout: PlanLayout) -> None:
        set_lines = [l for l in layout.lines if l.axis == "y"], [l for l in layout.lines if l.axis == "x"]
        extent_lo = min(l.position_km for l in layout.lines)
        extent_hi = max(max(l.swath_km) for l in layout.lines)
        margin = 0.05 * (extent_hi - extent_lo)
        lo, hi = extent_lo - margin, extent_hi + margin
        for color, lines in zip(LINE_COLORS[:2], set_lines):
            for line in lines:
                s0, s1 = line.swath_km
                if line.axis == "y":
                    self.plan.addItem(_rect(s0, lo, s1 - s0, hi - lo, color, 18))
                    self.plan.plot([line.position_km] * 2, [lo, hi], pen=pg.mkPen(color, width=2.5))
                    self.plan.addItem(_text(line.label, line.position_km, hi, color, anchor=(-0.1, 0.0)))
                else:
                    self.plan.addItem(_rect(lo, s0, hi - lo, s1 - s0, color, 18))
                    self.plan.plot([lo, hi], [line.position_km] * 2, pen=pg.mkPen(color, width=2.5))
                    self.plan.addItem(_text(line.label, hi, line.position_km, color, anchor=(1.1, 1.0)))
        rx0, rx1 = layout.region_x_km
        ry0, ry1 = layout.region_y_km
        self.plan.addItem(_rect(rx0, ry0, rx1 - rx0, ry1 - ry0, REGION_COLOR, 70, outline=True))
        axis_label(self.plan, "bottom", "x (km)   set A along y, looks +x · set B along x, looks +y")
        axis_label(self.plan, "left", "y (km)")

def _paper(plot: pg.PlotItem) -> None:
    for name in ("left", "bottom"):
        axis = plot.getAxis(name)
        axis.setPen(pg.mkPen(TEXT_COLOR))
        axis.setTextPen(pg.mkPen(TEXT_COLOR))
    plot.showGrid(x=True, y=True, alpha=0.12)


def _rect(x: float, y: float, w: float, h: float, color: str, alpha: int,
          outline: bool = False) -> QGraphicsRectItem:
    item = QGraphicsRectItem(QRectF(x, y, w, h))
    fill = pg.mkColor(color)
    fill.setAlpha(alpha)
    item.setBrush(pg.mkBrush(fill))
    item.setPen(pg.mkPen(color, width=2) if outline else pg.mkPen(None))
    return item


def _text(text: str, x: float, y: float, color: str,
          anchor: tuple[float, float] = (0.5, 1.0)) -> pg.TextItem:
    item = pg.TextItem(text, color=color, anchor=anchor)
    item.setPos(x, y)
    return item
