"""Plan view of the flight lines, their swaths and the stereo overlap, to scale (km).

Parallel modes: the plan strip sits over a cross-section (across track against
altitude) on one shared across-track axis in km; the cross-section states its
vertical scale factor.  Right angle: one plan locked 1:1.
"""

from __future__ import annotations

from typing import Callable, Generic, TypeVar

import pyqtgraph as pg
from PySide6.QtCore import QRectF, Qt, QTimer
from PySide6.QtWidgets import QGraphicsItem, QGraphicsRectItem

from ..compute import PlanLayout, ViewData
from .style import REGION_COLOR, TEXT_COLOR, axis_label, let_title_shrink, set_title

LINE_COLORS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00")
TERRAIN_COLOR = "#8C6D46"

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


MAX_WIDTH = 100_000.0
FIT_MARGIN = 4


class PlanView(pg.GraphicsLayoutWidget):
    """Plan (top) and, for parallel modes, an across-track cross-section (bottom).

    Parallel: line 1 flies along track at across-track 0 and looks toward +x
    (see `planner_gui.qt.compute.plan_layout`); swaths are shaded in each line's
    colour and the region evaluated (the stereo overlap) is outlined in red.
    """

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        self.setBackground("w")
        self.plan = self.addPlot(row=0, col=0)
        self.section = self.addPlot(row=1, col=0)
        for plot in (self.plan, self.section):
            _paper(plot)
            plot.setMenuEnabled(False)
            plot.getAxis("left").setWidth(48)  # equal widths keep the shared x axis aligned
        self.ci.layout.setRowStretchFactor(0, 1)
        self.ci.layout.setRowStretchFactor(1, 1)
        self.ci.layout.setVerticalSpacing(0)
        axis_label(self.section, "bottom", "across track (km)")
        axis_label(self.section, "left", "alt. (km)")
        self.rects = _Pool(self.plan, lambda: QGraphicsRectItem())
        self.lines = _Pool(self.plan, pg.PlotDataItem)
        self.arrows = _Pool(self.plan, lambda: pg.ArrowItem(angle=90, headLen=12))
        self.texts = _Pool(self.plan, pg.TextItem)
        self.rays = _Pool(self.section, pg.PlotDataItem)
        self.section_texts = _Pool(self.section, pg.TextItem)
        self.pools = (self.rects, self.lines, self.arrows, self.texts, self.rays, self.section_texts)
        self.layout_shown: PlanLayout | None = None
        self._fit_timer = QTimer(self)
        self._fit_timer.setSingleShot(True)
        self._fit_timer.setInterval(0)
        self._fit_timer.timeout.connect(self._fit_square)
        self.section.getViewBox().sigResized.connect(self._update_exaggeration)
        self.section.getViewBox().sigRangeChanged.connect(self._update_exaggeration)

    def show_data(self, data: ViewData) -> None:
        layout = data.plan
        if layout == self.layout_shown:
            return
        self.layout_shown = layout
        for pool in self.pools:
            pool.begin()
        self._set_mode(layout.right_angle)
        if layout.right_angle:
            self._draw_right_angle(layout)
        else:
            self._draw_parallel(layout)
        for pool in self.pools:
            pool.end()
        self._fit_timer.start()

    def _set_mode(self, right_angle: bool) -> None:
        """Right angle: one true-scale plan.  Parallel: plan over a cross-section, sharing
        the across-track axis; along track is a symbolic strip, so the plan is not locked 1:1."""
        self._show_section(not right_angle)
        self.plan.setAspectLocked(right_angle)
        self.section.setXLink(None if right_angle else self.plan)
        self.plan.getAxis("left").setStyle(showValues=right_angle)
        if right_angle:
            self.plan.showAxis("bottom")
        else:
            self.plan.hideAxis("bottom")  # the cross-section below carries the shared axis

    def _update_exaggeration(self) -> None:
        layout = self.layout_shown
        if layout is None or layout.right_angle:
            return
        x_km_per_px, y_km_per_px = self.section.getViewBox().viewPixelSize()
        if y_km_per_px > 0:
            unused = "" if all(line.reduced for line in layout.lines) else " · dotted: not reduced"
            set_title(self.section, f"Cross-section, rays to the region{unused} · "
                                    f"vertical ×{x_km_per_px / y_km_per_px:.1f}")

    def resizeEvent(self, event) -> None:  # noqa: N802
        super().resizeEvent(event)
        if hasattr(self, "_fit_timer"):
            self._fit_timer.start()  # after the layout has settled (and never during teardown)

    def _fit_square(self) -> None:
        """Right angle is drawn 1:1 in a square: the plot keeps a square view box, so the
        axes span the drawing instead of the empty sides of a wide, low pane."""
        if getattr(self, "centralWidget", None) is None:
            return  # closing: pyqtgraph has let go of its items
        layout = self.layout_shown
        if layout is None or not layout.right_angle:
            self.plan.setMaximumWidth(MAX_WIDTH)
            return
        box_height = self.plan.getViewBox().geometry().height()
        if box_height <= 0:
            return
        # Around the view box: the left axis (fixed width) and the layout's margins.
        self.plan.setMaximumWidth(box_height + self.plan.getAxis("left").width() + 2 * FIT_MARGIN)

    def clear_data(self) -> None:
        self.layout_shown = None
        for pool in self.pools:
            pool.begin()
            pool.end()
        set_title(self.plan, "Plan: no scenario")
        set_title(self.section, "Cross-section")

    def _show_section(self, visible: bool) -> None:
        # Removed from the layout, not hidden, so that the plan gets the whole height.
        present = self.section in self.ci.items
        if visible and not present:
            self.ci.addItem(self.section, row=1, col=0)
            self.ci.layout.setRowStretchFactor(1, 1)
        elif not visible and present:
            self.ci.removeItem(self.section)

    # -- drawing ---------------------------------------------------------------------

    def _rect(self, x: float, y: float, w: float, h: float, color: str, alpha: int,
              outline: bool = False) -> None:
        item = self.rects.take()
        item.setRect(QRectF(x, y, w, h))
        fill = pg.mkColor(color)
        fill.setAlpha(alpha)
        item.setBrush(pg.mkBrush(fill))
        item.setPen(pg.mkPen(color, width=2) if outline else pg.mkPen(None))
        item.setZValue(-10 if not outline else -5)

    def _line(self, xs: list[float], ys: list[float], color: str, width: float = 2.5,
              style: Qt.PenStyle = Qt.PenStyle.SolidLine) -> None:
        item = self.lines.take()
        item.setData(xs, ys)
        item.setPen(pg.mkPen(color, width=width, style=style))

    def _text(self, text: str, x: float, y: float, color: str, anchor: tuple[float, float]) -> None:
        item = self.texts.take()
        item.setText(text, color=color)
        item.setAnchor(anchor)
        item.setPos(x, y)

    def _draw_parallel(self, layout: PlanLayout) -> None:
        y0, y1 = layout.region_y_km
        margin = 0.1 * (y1 - y0)
        stacked = len({line.position_km for line in layout.lines}) < len(layout.lines)
        rx0, rx1 = layout.region_x_km
        terrain = layout.terrain_km
        for k, line in enumerate(layout.lines):
            color = LINE_COLORS[k % len(LINE_COLORS)]
            lo, hi = sorted(line.swath_km)
            self._rect(lo, y0 - margin, hi - lo, y1 - y0 + 2 * margin, color, 40)
            dash = Qt.PenStyle.DashLine if stacked and k else Qt.PenStyle.SolidLine
            self._line([line.position_km] * 2, [y0 - margin, y1 + margin], color, style=dash)
            arrow = self.arrows.take()
            arrow.setStyle(brush=pg.mkBrush(color), pen=pg.mkPen(color))
            arrow.setPos(line.position_km, y1 + margin)
            # Cross-section: the aircraft and its rays to the region's near and far edges.
            ray = self.rays.take()
            ray.setData([rx0, line.position_km, rx1], [terrain, line.altitude_km, terrain])
            ray.setPen(pg.mkPen(color, width=1, style=Qt.PenStyle.SolidLine if line.reduced
                                else Qt.PenStyle.DotLine))
            ray.setSymbol(None)
            aircraft = self.rays.take()
            aircraft.setData([line.position_km], [line.altitude_km], pen=None, symbol="o",
                             symbolBrush=color, symbolPen=pg.mkPen("w"), symbolSize=9)
            label = self.section_texts.take()
            label.setText(f"{k + 1}: {line.altitude_km:g} km", color=color)
            label.setAnchor((-0.1, 0.9) if line.look > 0 else (1.1, 0.9))  # above, toward its swath
            label.setPos(line.position_km, line.altitude_km)
        self._rect(rx0, y0, rx1 - rx0, y1 - y0, REGION_COLOR, 55, outline=True)
        # Short labels (line numbers and look direction), one per track: stacked lines share one.
        tracks: dict[float, list[int]] = {}
        for k, line in enumerate(layout.lines):
            tracks.setdefault(line.position_km, []).append(k)
        for position, members in tracks.items():
            look = layout.lines[members[0]].look
            text = ", ".join(str(k + 1) for k in members) + (" →" if look > 0 else " ←")
            color = LINE_COLORS[members[0] % len(LINE_COLORS)]
            self._text(text, position, y1 + margin, color, anchor=(-0.15 if look > 0 else 1.15, 0.0))
        lo = min(min(*line.swath_km, line.position_km) for line in layout.lines)
        hi = max(max(*line.swath_km, line.position_km) for line in layout.lines)
        ground = self.rays.take()
        ground.setData([lo, hi], [terrain, terrain], pen=pg.mkPen(TERRAIN_COLOR, width=1.5), symbol=None)
        overlap = self.rays.take()
        overlap.setData([rx0, rx1], [terrain, terrain], pen=pg.mkPen(REGION_COLOR, width=5), symbol=None)
        set_title(self.plan, f"Plan: lines, swaths · <span style='color:{REGION_COLOR}'>▭ region evaluated</span>")
        axis_label(self.plan, "left", "")
        top = max(line.altitude_km for line in layout.lines)
        pad = 0.04 * (hi - lo)
        self.plan.setRange(xRange=(lo - pad, hi + pad), yRange=(y0 - margin, y1 + 3 * margin), padding=0)
        self.section.setRange(yRange=(terrain - 0.05 * (top - terrain), top + 0.6 * (top - terrain)), padding=0)
        self._update_exaggeration()

    def _draw_right_angle(self, layout: PlanLayout) -> None:
        extent_lo = min(line.position_km for line in layout.lines)
        extent_hi = max(max(line.swath_km) for line in layout.lines)
        margin = 0.05 * (extent_hi - extent_lo)
        lo, hi = extent_lo - margin, extent_hi + margin
        for line in layout.lines:
            color = LINE_COLORS[0] if line.axis == "y" else LINE_COLORS[1]
            s0, s1 = line.swath_km
            if line.axis == "y":
                self._rect(s0, lo, s1 - s0, hi - lo, color, 18)
                self._line([line.position_km] * 2, [lo, hi], color)
                self._text(line.label, line.position_km, hi, color, anchor=(-0.1, 0.0))
            else:
                self._rect(lo, s0, hi - lo, s1 - s0, color, 18)
                self._line([lo, hi], [line.position_km] * 2, color)
                self._text(line.label, hi, line.position_km, color, anchor=(1.1, 1.0))
        rx0, rx1 = layout.region_x_km
        ry0, ry1 = layout.region_y_km
        self._rect(rx0, ry0, rx1 - rx0, ry1 - ry0, REGION_COLOR, 70, outline=True)
        altitude = layout.lines[0].altitude_km
        # The drawing's own extent (autoRange would also count the labels' text and pad far out).
        self.plan.setRange(xRange=(lo, hi), yRange=(lo, hi), padding=0.02)
        set_title(self.plan, f"Plan, 1:1 · <span style='color:{REGION_COLOR}'>▭ region</span>")
        axis_label(self.plan, "bottom", f"x (km) · A along y, B along x · {altitude:g} km")
        axis_label(self.plan, "left", "y (km)")


def _paper(plot: pg.PlotItem) -> None:
    let_title_shrink(plot.titleLabel)
    for name in ("left", "bottom"):
        axis = plot.getAxis(name)
        axis.setPen(pg.mkPen(TEXT_COLOR))
        axis.setTextPen(pg.mkPen(TEXT_COLOR))
    plot.showGrid(x=True, y=True, alpha=0.12)
