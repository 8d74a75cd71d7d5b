"""σz across track, one curve per error source and the total (Graham's Figure 4)."""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt

from ...core.elevation_error import SOURCES
from ..compute import ViewData
from .style import REQUIREMENT_COLOR, SOURCE_COLORS, SOURCE_LABELS, SOURCE_STYLES, axis_label, paper_plot, set_title


class SigmaProfile(pg.PlotWidget):
    """Profile of σz and of the σz each source alone gives, metres against km."""

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        self.plot = paper_plot(self, "σz profile")
        self.plot.setMenuEnabled(False)
        # Two rows across the top; show_data leaves head room above the curves for it.
        self.legend = self.plot.addLegend(offset=(6, 4), labelTextColor="#333333", colCount=2,
                                          brush=pg.mkBrush(255, 255, 255, 230), verSpacing=-6)
        self.curves: dict[str, pg.PlotDataItem] = {}
        for source in (*SOURCES, "total"):
            # One source dashed so that range and vertical, close in value, stay apart in grey print too.
            self.curves[source] = self.plot.plot(
                [], [], pen=pg.mkPen(SOURCE_COLORS[source], width=3 if source == "total" else 1.8,
                                     style=SOURCE_STYLES.get(source, Qt.PenStyle.SolidLine)),
                name=SOURCE_LABELS[source], connect="finite",  # NaN: no stereo geometry, a gap
            )
            self.curves[source].setDownsampling(auto=True, method="peak")
        self.requirement = pg.InfiniteLine(
            angle=0, pen=pg.mkPen(REQUIREMENT_COLOR, width=1.5, style=Qt.PenStyle.DotLine),
            label="required {value:g} m",
            labelOpts={"color": REQUIREMENT_COLOR, "position": 0.98, "anchors": [(1, 1), (1, 1)]},
        )
        self.plot.addItem(self.requirement)
        axis_label(self.plot, "left", "σz (m)")
        self._legend_2d: bool | None = None

    def show_data(self, data: ViewData) -> None:
        profile = data.profile
        is_2d = data.evaluation.is_2d
        for source in SOURCES:
            curve = self.curves[source]
            shown = is_2d or source != "orthogonality"
            if shown:
                curve.setData(profile.distance_km, profile.sources_m[source])
            else:
                curve.setData([], [])
        if self._legend_2d is not is_2d:
            self._fill_legend(is_2d)
            self._legend_2d = is_2d
        self.curves["total"].setData(profile.distance_km, profile.total_m)
        self.requirement.setValue(data.scenario.required_sigma_z_m)
        axis_label(self.plot, "bottom", profile.axis_label)
        set_title(self.plot, "σz profile along x at mid y (Eq. 11)" if is_2d
                  else "σz profile across track (Fig. 4)")
        finite = profile.total_m[np.isfinite(profile.total_m)]
        top = max(float(finite.max()) if finite.size else 0.0, data.scenario.required_sigma_z_m)
        self.plot.setRange(xRange=(profile.distance_km[0], profile.distance_km[-1]),
                           yRange=(0.0, top * 1.45), padding=0.02)

    def clear_data(self) -> None:
        for curve in self.curves.values():
            curve.setData([], [])
        set_title(self.plot, "σz profile: no scenario")

    def _fill_legend(self, with_orthogonality: bool) -> None:
        # Rebuilt rather than hidden: a hidden legend row still takes its space.
        self.legend.clear()
        for source in ("total", *SOURCES):
            if source != "orthogonality" or with_orthogonality:
                self.legend.addItem(self.curves[source], SOURCE_LABELS[source])
