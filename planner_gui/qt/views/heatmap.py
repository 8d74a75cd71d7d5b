"""σz in plan view: over the block (each point from its nearest line) or over the evaluation region
(Graham's Figure 8; Figure 4's overlap as a strip)."""

from __future__ import annotations

import math

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt, Signal

from ..compute import BlockImage, ViewData
from .style import COLOR_MAP, REQUIREMENT_COLOR, SOURCE_LABELS, TEXT_COLOR, axis_label, paper_plot, set_title


EXTENTS = ("block", "region")
"""What a parallel mode's heatmap covers: the block (B × L, default) or the stereo region (the paper's Fig. 4)."""
NO_STEREO_RGBA = (150, 150, 150, 255)
HATCH_ROWS = 96


class SigmaHeatmap(pg.PlotWidget):
    """Heatmap of σz (m) over the block or the region, km axes, fixed colour levels and the requirement contour.

    Parallel modes show the block by default (`set_extent`): σz across it from
    each point's nearest line, stretched along its length, ground without stereo
    hatched grey.  Right angle always shows its region, the cell the block repeats.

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
        self.gap_item = pg.ImageItem(axisOrder="row-major")  # hatched grey where the block has no stereo
        self.gap_item.setZValue(5)
        self.plot.addItem(self.gap_item)
        self.contour = pg.PlotDataItem(pen=pg.mkPen(REQUIREMENT_COLOR, width=2), connect="finite")
        self.contour.setZValue(10)
        self.plot.addItem(self.contour)
        self.extent = "block"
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

    def set_extent(self, extent: str) -> None:
        """Show a parallel mode over the ``"block"`` or over its stereo ``"region"`` (right angle: always its region)."""
        if extent not in EXTENTS:
            raise ValueError(f"extent must be one of {EXTENTS}")
        self.extent = extent
        if self.data is not None:
            self.show_data(self.data)

    def shown_block(self) -> BlockImage | None:
        """The block image on show, or None when the region is shown."""
        if self.data is None or self.extent != "block":
            return None
        return self.data.block_image

    def show_data(self, data: ViewData) -> None:
        """Draw one scenario's prepared data."""
        self.data = data
        levels = self.levels()
        self.color_bar.setLevels(levels)
        block = self.shown_block()
        req = data.scenario.required_sigma_z_m
        legend = f"<span style='color:{REQUIREMENT_COLOR}'>━ {req:g} m</span>"
        if block is not None:
            self._show_block(block, levels, legend)
            return
        self.gap_item.clear()
        self.image_item.setImage(data.image, autoLevels=False, levels=levels)
        self.image_item.setRect(QRectF(*data.rect_km))
        self.contour.setData(*data.contour_km)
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

    def _show_block(self, block: BlockImage, levels: tuple[float, float], legend: str) -> None:
        rect = QRectF(*block.rect_km)
        self.image_item.setImage(block.image, autoLevels=False, levels=levels)
        self.image_item.setRect(rect)
        if block.no_stereo.any():
            self.gap_item.setImage(_hatch(block.no_stereo[0]), autoLevels=False, levels=(0, 255))
            self.gap_item.setRect(rect)
        else:
            self.gap_item.clear()
        self.contour.setData(*block.contour_km)
        gaps = " · <span style='color:#777'>▨ no stereo</span>" if block.gaps_km else ""
        # Short: the colour bar's unit shares the title row.  The tooltip says what the block view is.
        set_title(self.plot, f"σz over the block {legend}{gaps}")
        where = "located block" if block.located else "block"
        axis_label(self.plot, "bottom", f"across the {where} (km)")
        axis_label(self.plot, "left", f"along the {where} (km)")
        x0, y0, w, h = block.rect_km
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
        locked = None if levels is None else (float(levels[0]), float(levels[1]))
        if locked == self.locked_levels:  # asked on every change of the table: redraw only when they move
            return
        self.locked_levels = locked
        if self.data is not None:
            self.show_data(self.data)

    def clear_data(self) -> None:
        """Show nothing (no scenario selected)."""
        self.data = None
        self.hide_crosshair()
        self.image_item.clear()
        self.gap_item.clear()
        self.contour.setData([], [])
        set_title(self.plot, "σz: no scenario")

    def image_data(self) -> np.ndarray:
        """The float32 array the image shows (rows y/along track, columns x); empty if none.

        Parallel modes give one row (stretched along the block or the strip).
        Cells with no stereo geometry (or, over the block, no stereo) hold the
        upper colour level.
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
        x0, y0, w, h = data.rect_km if self.shown_block() is None else self.shown_block().rect_km
        if not (x0 <= x_km <= x0 + w and y0 <= y_km <= y0 + h):
            return ""
        ev = data.evaluation
        block = self.shown_block()
        if block is not None:
            return _block_readout(block, x_km, y_km)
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


def _hatch(no_stereo: np.ndarray) -> np.ndarray:
    """An RGBA overlay, ``HATCH_ROWS`` high: diagonal grey hatching over the columns without stereo."""
    columns = no_stereo.size
    rows, cols = np.mgrid[0:HATCH_ROWS, 0:columns]
    # Diagonal steps: one column step per few rows (cells are stretched, the stripes with them).
    period = max(2, columns // 96)
    stripes = ((cols // period + rows // 3) % 4) == 0
    overlay = np.zeros((HATCH_ROWS, columns, 4), dtype=np.uint8)
    overlay[:, no_stereo] = (205, 205, 205, 255)
    overlay[stripes & no_stereo[np.newaxis, :]] = NO_STEREO_RGBA
    return np.ascontiguousarray(overlay)


def _block_readout(block: BlockImage, x_km: float, y_km: float) -> str:
    """Read-out at a position over the block: its nearest line's ground range, σz and the sources."""
    step = block.rect_km[2] / block.across_km.size
    column = min(max(int(x_km / step), 0), block.across_km.size - 1)
    where = f"across {x_km:.2f} km, along {y_km:.1f} km"
    if block.no_stereo[0, column]:
        return f"{where}: no stereo (beyond where the nearest line's pair reaches)"
    ground = block.ground_range_km[column]
    parts = " · ".join(f"{SOURCE_LABELS[s]} {v[column]:.0f}" for s, v in block.sources_m.items()
                       if s in SOURCE_LABELS and s not in ("total", "orthogonality"))
    sigma = float(block.image[0, column])
    return f"{where} (G {ground:.2f} km from its nearest line):  σz {sigma:.1f} m  ({parts} m)"
