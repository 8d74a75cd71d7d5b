"""Shared look of the plots: white paper background, source colours, colour map."""

from __future__ import annotations

import weakref

import pyqtgraph as pg
from PySide6.QtCore import Qt

from ...core.elevation_error import SOURCES

COLOR_MAP = "viridis"
"""Perceptually uniform, readable in grey and by most colour-blind viewers."""

# Okabe–Ito colours, distinguishable with the common colour-vision deficiencies.
SOURCE_COLORS: dict[str, str] = {
    "range": "#0072B2",
    "across": "#E69F00",
    "vertical": "#009E73",
    "orthogonality": "#CC79A7",
    "total": "#222222",
}
SOURCE_STYLES = {"vertical": Qt.PenStyle.DashLine, "orthogonality": Qt.PenStyle.DashDotLine}
"""Line styles besides colour (the rest solid), so no two close curves look alike."""
SHORT_LABELS: dict[str, str] = {
    "range": "range",
    "across": "across",
    "vertical": "vertical",
    "orthogonality": "orthog.",
    "total": "total σz",
}
SOURCE_LABELS: dict[str, str] = {
    "range": "range σR",
    "across": "across-track nav.",
    "vertical": "vertical nav.",
    "orthogonality": "orthogonality σψ",
    "total": "total",
}
REQUIREMENT_COLOR = "#D62728"
TEXT_COLOR = "#333333"
REGION_COLOR = "#D62728"

assert set(SOURCES) <= set(SOURCE_COLORS)


def paper_plot(widget: pg.PlotWidget, title: str = "") -> pg.PlotItem:
    """Give a plot a white background, dark axes and a small title; returns its PlotItem."""
    widget.setBackground("w")
    plot = widget.getPlotItem()
    for name in ("left", "bottom", "right", "top"):
        axis = plot.getAxis(name)
        axis.setPen(pg.mkPen(TEXT_COLOR))
        axis.setTextPen(pg.mkPen(TEXT_COLOR))
    if title:
        set_title(plot, title)
    plot.showGrid(x=True, y=True, alpha=0.15)
    let_title_shrink(plot.titleLabel)
    lock_view(plot)
    return plot


def lock_view(plot: pg.PlotItem) -> None:
    """No mouse pan or zoom and no "A" button: each view is fitted to its scenario on every redraw,
    so a stray drag or wheel could only lose that fit (and the wheel then scrolls what holds the plot)."""
    plot.setMouseEnabled(x=False, y=False)
    plot.hideButtons()
    plot.setMenuEnabled(False)


def exaggeration_text(factor: float) -> str:
    """A cross-section's vertical scale against its horizontal one, said as an exaggeration."""
    if not factor > 0:
        return ""
    if abs(factor - 1.0) < 0.05:
        return "true scale (no vertical exaggeration)"
    return f"vertical exaggeration ×{factor:.1f}"


# Setting a title or label re-lays out the whole plot: skip it when the text is unchanged.
_shown_text: "weakref.WeakKeyDictionary[pg.PlotItem, dict[str, str]]" = weakref.WeakKeyDictionary()


def _changed(plot: pg.PlotItem, key: str, text: str) -> bool:
    shown = _shown_text.setdefault(plot, {})
    if shown.get(key) == text:
        return False
    shown[key] = text
    return True


def let_title_shrink(label: pg.LabelItem) -> None:
    """A title asks for its text's width but needs none: a long one must never widen
    the plot past its view (pyqtgraph's LabelItem makes its text width the minimum)."""

    def update_min() -> None:
        bounds = label.itemRect()
        label.setMinimumWidth(0)
        label.setMinimumHeight(bounds.height())
        label._sizeHint = {
            Qt.SizeHint.MinimumSize: (0, bounds.height()),
            Qt.SizeHint.PreferredSize: (bounds.width(), bounds.height()),
            Qt.SizeHint.MaximumSize: (-1, -1),
            Qt.SizeHint.MinimumDescent: (0, 0),
        }
        label.updateGeometry()

    label.updateMin = update_min
    update_min()


def apply_ranges(view: pg.GraphicsView) -> None:
    """Apply the ranges just set on ``view``'s plots now.  pyqtgraph applies a range when it next paints;
    what follows from it (the curves' downsampling, the axes' ticks) then asks for a second paint of the
    plot, 2–5 ms more on the UI thread an edit.  Applied here, one paint draws the same picture."""
    for item in view.scene().items():
        if isinstance(item, pg.ViewBox):
            item.prepareForPaint()


def set_title(plot: pg.PlotItem, title: str) -> None:
    """Set a plot's small dark title (no-op when unchanged)."""
    if _changed(plot, "title", title):
        plot.setTitle(title, color=TEXT_COLOR, size="10pt")


def axis_label(plot: pg.PlotItem, side: str, text: str) -> None:
    """Set an axis label (no-op when unchanged)."""
    if _changed(plot, side, text):
        plot.setLabel(side, text, color=TEXT_COLOR)
