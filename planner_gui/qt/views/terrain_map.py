"""The terrain map: σz over a hillshade of the project's DEM, the masks, the requirement contour, the lines.

The computation (`planner_gui.project.terrain.scenario_terrain`) runs in a worker thread with a progress
bar and a Cancel button; a new request cancels the one running (its cancel flag) and the latest wins.

The worker is a Python thread, not a QThreadPool job: pyproj keeps a PROJ context per thread in a
thread-local, and a pool thread entering Python once per job gets a new thread state each time, which left
pyproj with a freed context on the second job (a crash in CRS()).
"""

from __future__ import annotations

import os
import threading

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QObject, QRectF, Qt, Signal
from PySide6.QtWidgets import QHBoxLayout, QLabel, QProgressBar, QPushButton, QVBoxLayout, QWidget

from ...project.project import Project
from ...project.terrain import TerrainFigureCache, evaluate_alone, result_key, terrain_answer, terrain_path
from ...terrain.source import sampled_words
from ...terrain.evaluate import MASK_WORDS, TerrainCancelled, TerrainResult
from ...terrain.view import MASK_COLORS, TerrainViewData, viridis_rgb
from ...textformat import metres, percent
from ..worker import emit_if_alive, job_outcome, join_all, start_thread
from .style import REQUIREMENT_COLOR, TEXT_COLOR, paper_plot, set_title
from .lazy_tab import LazyTab



LINE_COLOR = "#202020"
STATUS_LINES = 3
"""Lines the status keeps room for (the figures and a windowed map's note wrap to three at 1366 × 768)."""

NO_TERRAIN = ("No terrain. Locate the block (File ▸ Import Area of Interest or Edit Area of Interest), then "
              "File ▸ Set Terrain (DEM)… for σz, shadow and layover over the real ground.")

class _Relay(QObject):
    progress = Signal(int, float)
    finished = Signal(int, object)


class TerrainMapView(LazyTab):
    """The terrain tab.

    Signals
    -------
    hovered(str)
        The read-out under the mouse: position, height, σz and its sources' shares, the mask reason.
    """

    hovered = Signal(str)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("TerrainMap")
        self._threads: list[threading.Thread] = []
        self._relay = _Relay(self)
        self._relay.progress.connect(self._on_progress)
        self._relay.finished.connect(self._on_finished)
        self._generation = 0
        self._cancel: threading.Event | None = None
        self._request: tuple | None = None
        self._shown_request: tuple | None = None
        """The request whose result ``data`` holds (`result_for`)."""
        self.figure_cache: TerrainFigureCache | None = None
        """The window's terrain figures: the map computes the selected row through it (never twice)."""
        self.data: TerrainViewData | None = None

        self.status = QLabel(NO_TERRAIN)
        self.status.setWordWrap(True)
        self.status.setTextFormat(Qt.TextFormat.PlainText)  # "< 1 %" is no tag
        # Room for its longest line's wrap: a status of another height re-laid the plot out, a full redraw
        # of the map each edit (and the map jumped up and down).
        self.status.setMinimumHeight(STATUS_LINES * self.status.fontMetrics().lineSpacing())
        self.status.setAlignment(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignTop)
        self.progress = QProgressBar()
        self.progress.setRange(0, 100)
        self.progress.setMaximumWidth(160)
        self.progress.hide()
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.clicked.connect(self.cancel)
        self.cancel_button.hide()
        # Their room kept while hidden: shown on each edit, they took the status line's width, which wrapped
        # its words again and laid the tab out again.
        for shown_while_computing in (self.progress, self.cancel_button):
            policy = shown_while_computing.sizePolicy()
            policy.setRetainSizeWhenHidden(True)
            shown_while_computing.setSizePolicy(policy)
        top = QHBoxLayout()
        top.addWidget(self.status, 1)
        top.addWidget(self.progress)
        top.addWidget(self.cancel_button)
        self.plot_widget: pg.PlotWidget | None = None
        """Built when the tab is first shown (issue 24, item 16: a hidden tab's plot cost the window's opening)."""
        self._drawn: TerrainViewData | None = None
        """The data the plot shows; `data` is drawn when the tab is shown (never while hidden)."""
        self.readout = QLabel("")
        self.readout.setStyleSheet(f"color: {TEXT_COLOR};")
        self.readout.setMinimumHeight(self.readout.fontMetrics().lineSpacing())  # empty until a hover
        legend = "   ".join(f"<span style='color:rgb{colour}'>■</span> {MASK_WORDS[code].split(' (')[0]}"
                           for code, colour in MASK_COLORS.items())
        self.legend = QLabel(legend + f"   <span style='color:{REQUIREMENT_COLOR}'>━</span> requirement")
        self._layout = layout = QVBoxLayout(self)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addLayout(top)
        layout.addStretch(1)  # where the plot goes once built
        layout.addWidget(self.legend)
        layout.addWidget(self.readout)

    def catch_up(self) -> None:
        """Draw what was computed while the tab was hidden (the window calls it when the tab becomes current)."""
        if self.shown() and self.data is not None and self._drawn is not self.data:
            self._render(self.data)

    def ensure_plot(self) -> None:
        """Build the map's plot (once): the picture, the requirement contour, the lines, the σz colour bar."""
        if self.plot_widget is not None:
            return
        self.plot_widget = pg.PlotWidget()
        self.plot = paper_plot(self.plot_widget, "")
        self.plot.setMenuEnabled(False)
        self.image = pg.ImageItem(axisOrder="row-major")
        self.plot.addItem(self.image)
        self.contour = pg.PlotDataItem(pen=pg.mkPen(REQUIREMENT_COLOR, width=2), connect="finite")
        self.plot.addItem(self.contour)
        # Every line in one item (NaN between lines): one item to lay out and paint, not one a line.
        self.lines_item = pg.PlotDataItem(pen=pg.mkPen(LINE_COLOR, width=1.5), connect="finite")
        self.plot.addItem(self.lines_item)
        self._labels: list[pg.TextItem] = []
        """The lines' numbers, reused between draws (creating items is the slow part)."""
        self.plot.showGrid(x=True, y=True, alpha=0.25)  # the graticule (degrees for a DEM in lon/lat)
        # The σz colour bar. The picture is RGBA (σz, masks and hillshade blended), so the bar is tied to a
        # hidden stand-in image: its levels are the picture's, its colours the picture's five viridis stops.
        stops = np.linspace(0.0, 1.0, 5)
        self.colour_bar = pg.ColorBarItem(values=(0.0, 1.0), interactive=False, width=12,
                                          colorMap=pg.ColorMap(stops, viridis_rgb(stops).astype(np.uint8)))
        self._bar_image = pg.ImageItem()
        self.colour_bar.setImageItem(self._bar_image, insert_in=self.plot)
        self.colour_bar.hide()
        stretch = self._layout.itemAt(1)
        self._layout.removeItem(stretch)
        self._layout.insertWidget(1, self.plot_widget, 1)
        self.plot_widget.show()  # a child added to a shown widget is hidden until shown
        self.plot_widget.scene().sigMouseMoved.connect(self._on_mouse_moved)

    # -- requests ------------------------------------------------------------------------------
    def show_scenario(self, project: Project, project_file: str | os.PathLike[str] | None, row: int | None) -> None:
        """Compute (in the worker) and draw scenario ``row`` of ``project`` over its DEM, if it has one."""
        path = terrain_path(project, project_file)
        if path is None or row is None or not 0 <= row < len(project.scenarios):
            self.cancel()
            self._request = None
            self.data = None
            self._clear_plot()
            self.status.setText(NO_TERRAIN if path is None else "No scenario selected.")
            return
        request = result_key(path, project.scenarios[row], project.block, project.bid.run_in_m)
        if request == self._request:
            return
        self.cancel()
        self._request = request
        self._generation += 1
        generation, cancel = self._generation, threading.Event()
        self._cancel = cancel
        self.status.setText(f"Computing σz over {path.name} …")
        self.progress.setValue(0)
        self.progress.show()
        self.cancel_button.show()
        scenario, block = project.scenarios[row], project.block
        relay = self._relay
        snapshot = Project(name=project.name, bid=project.bid, scenarios=[scenario], block=block)

        cache, project_file = self.figure_cache, project_file

        def work() -> object:
            report = lambda f: emit_if_alive(relay.progress, generation, f)  # noqa: E731
            if cache is not None:  # the window's figures cache keeps this row's figures: one evaluation
                return cache.compute_view(snapshot, project_file, 0, report, cancel.is_set)
            return terrain_answer(evaluate_alone(path, snapshot, report, cancel.is_set), snapshot, "view")

        def job() -> None:
            emit_if_alive(relay.finished, generation, job_outcome(work, TerrainCancelled))

        self._threads = [t for t in self._threads if t.is_alive()] + [start_thread(job, "terrain")]

    def result_for(self, project: Project, project_file: str | os.PathLike[str] | None,
                   row: int | None) -> TerrainResult | None:
        """The terrain result the map shows, when it is scenario ``row``'s of ``project`` as it is now (the
        lines export takes it rather than evaluating the scenario again on the UI thread); else None."""
        path = terrain_path(project, project_file)
        if path is None or row is None or self.data is None or not 0 <= row < len(project.scenarios):
            return None
        request = result_key(path, project.scenarios[row], project.block, project.bid.run_in_m)
        return self.data.result if request == self._shown_request else None

    @property
    def computing(self) -> bool:
        """A scenario is being evaluated for the map."""
        return self._cancel is not None

    def cancel(self) -> None:
        """Raise the running computation's cancel flag."""
        if self._cancel is not None:
            self._cancel.set()
            self._cancel = None
            self._request = None
            self.progress.hide()
            self.cancel_button.hide()
            self.status.setText("Cancelled.")

    def shutdown(self) -> None:
        """Stop the computation and wait for the worker (the window is closing)."""
        self.cancel()
        self.wait(5_000)

    def wait(self, msecs: int = -1) -> bool:
        """Block until the workers are idle (shutdown, tests); False if one is still running after ``msecs``."""
        return join_all(list(self._threads), msecs)

    # -- results -------------------------------------------------------------------------------
    def _on_progress(self, generation: int, fraction: float) -> None:
        if generation == self._generation:
            self.progress.setValue(int(round(100 * fraction)))

    def _on_finished(self, generation: int, outcome: object) -> None:
        if generation != self._generation:
            return
        self.progress.hide()
        self.cancel_button.hide()
        self._cancel = None
        if outcome is None:
            return
        if isinstance(outcome, BaseException):
            self._request = None
            self.status.setText(f"Terrain refused: {outcome}")
            return
        assert isinstance(outcome, TerrainViewData)
        self.draw(outcome)
        self._shown_request = self._request

    def draw(self, data: TerrainViewData) -> None:
        """Show prepared terrain view data: the figures at once, the picture now if the tab is shown, else
        when it is (`catch_up`)."""
        self.data = data
        f = data.result.figures
        self.status.setText(
            f"mean σz {metres(f.mean_sigma_z_m)} m, LE90 {metres(f.le90_m)} m; "
            f"{percent(f.share_within_requirement)} within "
            f"{data.required_m:g} m; shadow {percent(f.share_shadow)}, layover {percent(f.share_layover)}, "
            f"no stereo {percent(f.share_no_stereo)}; colours {data.levels[0]:.1f}–{data.levels[1]:.1f} m"
            + (f"; evaluated by windows, {sampled_words(data.result.sampled)}" if data.result.sampled > 1 else ""))
        if self.shown():
            self._render(data)

    def _render(self, data: TerrainViewData) -> None:
        """The picture (one setImage of the worker's uint8 RGBA), the contour, the lines and their numbers."""
        self.ensure_plot()
        self._drawn = data
        self.image.setImage(data.rgba, autoLevels=False, levels=(0, 255))
        self.image.setRect(QRectF(*data.rect))
        self.plot.setAspectLocked(True, ratio=1.0 / data.aspect)
        self.contour.setData(*data.contour)
        self.colour_bar.setLevels(data.levels)
        self.colour_bar.show()
        self.lines_item.setData(*_joined(data.lines))
        while len(self._labels) < len(data.lines):
            label = pg.TextItem("", color=LINE_COLOR, anchor=(0.5, 1.0))
            self.plot.addItem(label, ignoreBounds=True)
            self._labels.append(label)
        for label, (number, x, y) in zip(self._labels, data.lines):
            label.setText(str(number))
            label.setPos(float(x[0]), float(y[0]))
            label.setVisible(True)
        for label in self._labels[len(data.lines):]:
            label.setVisible(False)
        set_title(self.plot, f"σz over the terrain ({data.result.figures.cells:,} DEM cells)")
        rect = data.rect
        self.plot.setRange(xRange=(rect[0], rect[0] + rect[2]), yRange=(rect[1], rect[1] + rect[3]), padding=0.02)

    def _clear_plot(self) -> None:
        self._drawn = None
        if self.plot_widget is None:
            return
        self.image.clear()
        self.contour.setData([], [])
        self.lines_item.setData([], [])
        for label in self._labels:
            label.setVisible(False)

    def _on_mouse_moved(self, position) -> None:
        if self.data is None or self.plot_widget is None or not self.plot.sceneBoundingRect().contains(position):
            return
        point = self.plot.vb.mapSceneToView(position)
        text = self.data.describe(point.x(), point.y())
        self.readout.setText(text)
        self.hovered.emit(text)


def _joined(lines: tuple[tuple[int, np.ndarray, np.ndarray], ...]) -> tuple[np.ndarray, np.ndarray]:
    """Every line's x and y in one pair of arrays, NaN between lines (drawn with ``connect="finite"``)."""
    if not lines:
        return np.empty(0), np.empty(0)
    gap = np.array([np.nan])
    xs = np.concatenate([part for _n, x, _y in lines for part in (np.asarray(x, float), gap)][:-1])
    ys = np.concatenate([part for _n, _x, y in lines for part in (np.asarray(y, float), gap)][:-1])
    return xs, ys
