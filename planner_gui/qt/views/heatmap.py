"""σz across the evaluation region in plan view (Graham's Figure 8; Figure 4 as a strip)."""

from __future__ import annotations

import math

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt, Signal

from ..compute import ViewData
from .style import COLOR_MAP, REQUIREMENT_COLOR, SOURCE_LABELS, TEXT_COLOR, axis_label, paper_plot, set_title


class SigmaHeatmap(pg.PlotWidget):
    """Heatmap of σz (m) over the region, km axes, fixed colour levels and the requirement contour.

    Signals
    -------
    hovered(str)
        The read-out under the mouse (position, σz and each source), or "" off the region.
    """

    hovered = Signal(str)

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        self.plot = paper_plot(self, "σz")
        self.plot.setAspectLocked(True)
        self.plot.setMenuEnabled(False)
        self.image_item = pg.ImageItem(axisOrder="row-major")
        self.plot.addItem(self.image_item)
        self.color_bar = pg.ColorBarItem(
            values=(0.0, 1.0), colorMap=COLOR_MAP, interactive=False,
            colorMapMenu=False,
        )
        self.color_bar.setImageItem(self.image_item, insert_in=self.plot)
        self.color_bar.axis.setPen(pg.mkPen(TEXT_COLOR))
        self.color_bar.axis.setTextPen(pg.mkPen(TEXT_COLOR))
        # The colour bar's unit sits above it, not beside it: the profile's "σz (m)" axis is next door.
        self.color_bar_title = pg.LabelItem("σz (m)", color=TEXT_COLOR, size="9pt")
        self.plot.layout.addItem(self.color_bar_title, 0, 5)
        self.contour = pg.PlotDataItem(pen=pg.mkPen(REQUIREMENT_COLOR, width=2), connect="finite")
        self.plot.addItem(self.contour)
        self.data: ViewData | None = None
        self.locked_levels: tuple[float, float] | None = None
        # A crosshair where the read-out is taken (hidden off the region).
        crosshair_pen = pg.mkPen(255, 255, 255, 200, width=1, style=Qt.PenStyle.DashLine)
        self.crosshair = (pg.InfiniteLine(angle=90, movable=False, pen=crosshair_pen),
                          pg.InfiniteLine(angle=0, movable=False, pen=crosshair_pen))
        for line in self.crosshair:
            line.setZValue(20)
            line.hide()
            self.plot.addItem(line, ignoreBounds=True)
        self.scene().sigMouseMoved.connect(self._on_mouse_moved)

    def show_data(self, data: ViewData) -> None:
        """Draw one scenario's prepared data."""
        self.data = data
        levels = self.levels()
        self.color_bar.setLevels(levels)
        self.image_item.setImage(data.image, autoLevels=False, levels=levels)
        self.image_item.setRect(QRectF(*data.rect_km))
        self.contour.setData(*data.contour_km)
        req = data.scenario.required_sigma_z_m
        legend = f"<span style='color:{REQUIREMENT_COLOR}'>━ {req:g} m</span>"
        if data.evaluation.is_2d:
            set_title(self.plot, f"σz over one cell (Eq. 11, Fig. 8) {legend}")
            axis_label(self.plot, "bottom", "x, from set-A line (km)")
            axis_label(self.plot, "left", "y, from set-B line (km)")
        else:
            set_title(self.plot, f"σz over the overlap (strip) {legend}")
            axis_label(self.plot, "bottom", "G, ground range from line 1 (km)")
            axis_label(self.plot, "left", "along track (km)")
        x0, y0, w, h = data.rect_km
        self.plot.setRange(xRange=(x0, x0 + w), yRange=(y0, y0 + h), padding=0.02)

    def levels(self) -> tuple[float, float]:
        """The colour levels in use (m): locked ones, else 0 to a round number above max σz."""
        if self.locked_levels is not None:
            return self.locked_levels
        return (0.0, 1.0) if self.data is None else self.data.levels

    def lock_levels(self, levels: tuple[float, float] | None) -> None:
        """Keep the colour scale at ``levels`` (m) for every scenario, to compare them; None unlocks."""
        if levels is not None and not levels[1] > levels[0]:
            raise ValueError("the upper level must be above the lower")
        self.locked_levels = None if levels is None else (float(levels[0]), float(levels[1]))
        if self.data is not None:
            self.show_data(self.data)

    def clear_data(self) -> None:
        """Show nothing (no scenario selected)."""
        self.data = None
        self.hide_crosshair()
        self.image_item.clear()
        self.contour.setData([], [])
        set_title(self.plot, "σz: no scenario")

    def image_data(self) -> np.ndarray:
        """The float32 array the image shows (rows y/along track, columns x); empty if none.

        Parallel modes give one row (the strip is stretched along track).  Cells
        with no stereo geometry hold the upper colour level.
        """
        image = self.image_item.image
        return np.zeros((0, 0), dtype=np.float32) if image is None else image

    def sigma_z_m(self) -> np.ndarray | None:
        """The core's σz for the shown scenario, its own shape (NaN = no stereo geometry)."""
        return None if self.data is None else self.data.evaluation.sigma_z_m

    def readout_at(self, x_km: float, y_km: float) -> str:
        """Position, σz and each source's contribution at a plan position, or "" off the region."""
        data = self.data
        if data is None:
            return ""
        x0, y0, w, h = data.rect_km
        if not (x0 <= x_km <= x0 + w and y0 <= y_km <= y0 + h):
            return ""
        ev = data.evaluation
        if ev.is_2d:
            values = ev.contributions_at(x_km * 1000.0, y_km * 1000.0)
            where = f"x {x_km:.2f} km, y {y_km:.2f} km"
        else:
            values = ev.contributions_at(x_km * 1000.0)
            where = f"G {x_km:.2f} km (along track {y_km:.1f} km)"
        if not math.isfinite(values["total"]):
            return f"{where}: no stereo geometry"
        parts = " · ".join(
            f"{SOURCE_LABELS[s]} {v:.0f}" for s, v in values.items()
            if s != "total" and (ev.is_2d or s != "orthogonality")
        )
        return f"{where}:  σz {values['total']:.1f} m  ({parts} m)"

    def hover_at(self, x_km: float, y_km: float) -> str:
        """Put the crosshair at a plan position and announce its read-out ("" and no crosshair off the region)."""
        text = self.readout_at(x_km, y_km)
        if text:
            self.crosshair[0].setValue(x_km)
            self.crosshair[1].setValue(y_km)
            for line in self.crosshair:
                line.show()
        else:
            self.hide_crosshair()
        self.hovered.emit(text)
        return text

    def hide_crosshair(self) -> None:
        for line in self.crosshair:
            line.hide()

    def leaveEvent(self, event) -> None:  # noqa: N802
        self.hide_crosshair()
        self.hovered.emit("")
        super().leaveEvent(event)

    def _on_mouse_moved(self, scene_pos: QPointF) -> None:
        if not self.plot.sceneBoundingRect().contains(scene_pos):
            self.hide_crosshair()
            self.hovered.emit("")
            return
        point = self.plot.getViewBox().mapSceneToView(scene_pos)
        self.hover_at(point.x(), point.y())
