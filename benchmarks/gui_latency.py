"""Latency of the live views: from a committed edit to the heatmap showing the new image.

Run from the repository root (no display needed)::

    QT_QPA_PLATFORM=offscreen python benchmarks/gui_latency.py [--edits 20] [--grids 256 512 1024]

For each right-angle grid size it edits the scenario ``--edits`` times (a new
altitude each time) and measures, per edit:

- *to rendered*: `ScenarioViewsPanel.show_scenario` → its ``rendered`` signal,
  i.e. the worker evaluated the scenario and the UI thread gave every view its
  data (ImageItem.setImage done);
- *heatmap painted* (the goal's measure): the same plus a synchronous repaint
  of the heatmap, where the ImageItem maps σz through the colour map;
- *all painted*: the same plus repainting every other plot of the panel too
  (profile, plan, budget), i.e. the whole panel up to date;
- *UI max gap*: a QTimer ticks every 5 ms on the UI thread all the while; the
  longest gap between ticks while the worker computes (before the redraw starts)
  shows whether the UI thread stays free to take keystrokes (compare the idle
  baseline printed below the table).  *redraw* is the UI-thread time of handing
  the new data to the views.

Baselines measured in the same run, at the same grid: a plain
``evaluate(scenario, N)`` call, the worker's whole job (`prepare_view_data`),
and a bare ``ImageItem.setImage`` of a precomputed float32 array plus a repaint
of a heatmap of the same size.  The goal (issue 3) is a median ≤ 33 ms at 512².
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import planner_gui.qt  # noqa: E402,F401  (PySide6 before pyqtgraph)
import numpy as np  # noqa: E402
import pyqtgraph as pg  # noqa: E402
from PySide6.QtCore import QEventLoop, Qt, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from planner_gui.core.evaluation import evaluate  # noqa: E402
from planner_gui.project.scenario import Scenario  # noqa: E402
from planner_gui.qt.compute import prepare_view_data  # noqa: E402
from planner_gui.qt.views.panel import ScenarioViewsPanel  # noqa: E402

GOAL_MS = 33.0


def median_ms(samples: list[float]) -> float:
    return 1000.0 * statistics.median(samples)


def time_call(function, repeats: int) -> list[float]:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return times


class Ticker:
    """Timestamps of a 5 ms UI-thread timer."""

    def __init__(self) -> None:
        self.ticks: list[float] = []
        self.timer = QTimer()
        self.timer.setTimerType(Qt.TimerType.PreciseTimer)
        self.timer.setInterval(5)
        self.timer.timeout.connect(lambda: self.ticks.append(time.perf_counter()))
        self.timer.start()

    def max_gap(self, start: float, stop: float) -> float:
        """Longest stretch in [start, stop] with no tick, seconds."""
        inside = [start] + [t for t in self.ticks if start < t < stop] + [stop]
        return max(b - a for a, b in zip(inside, inside[1:]))


def wait_rendered(app: QApplication, panel: ScenarioViewsPanel, timeout_ms: int = 20_000) -> None:
    loop = QEventLoop()
    panel.rendered.connect(loop.quit)
    guard = QTimer()
    guard.setSingleShot(True)
    guard.timeout.connect(loop.quit)
    guard.start(timeout_ms)
    loop.exec()
    panel.rendered.disconnect(loop.quit)
    if not guard.isActive():
        raise RuntimeError("no rendered signal within the timeout")
    guard.stop()


def repaint_views(panel: ScenarioViewsPanel) -> None:
    """Paint every plot of the panel now (GraphicsView viewports are painted on their own)."""
    for view in panel.findChildren(pg.GraphicsView):
        view.viewport().repaint()


def run_events(app: QApplication, msecs: float) -> None:
    end = time.perf_counter() + msecs / 1000.0
    while time.perf_counter() < end:
        app.processEvents()
        time.sleep(0.0005)


def bench_grid(app: QApplication, grid: int, edits: int, ticker: Ticker) -> dict[str, float]:
    base = Scenario.create(name="benchmark, right angle", mode="right-angle", spacing_m=37_000.0)
    panel = ScenarioViewsPanel(grid=grid)
    panel.resize(900, 850)
    panel.show()
    panel.show_scenario(base)
    wait_rendered(app, panel)
    repaint_views(panel)
    run_events(app, 50)

    to_rendered, to_heatmap, to_pixels, gaps, redraws = [], [], [], [], []
    for i in range(edits):
        scenario = base.with_changes(altitude_m=12_000.0 + 50.0 * (i + 1))
        start = time.perf_counter()
        panel.show_scenario(scenario)
        wait_rendered(app, panel)
        rendered = time.perf_counter()
        panel.heatmap.viewport().repaint()
        heatmap_painted = time.perf_counter()
        repaint_views(panel)
        painted = time.perf_counter()
        assert panel.data is not None and panel.data.scenario == scenario
        to_rendered.append(rendered - start)
        to_heatmap.append(heatmap_painted - start)
        to_pixels.append(painted - start)
        redraws.append(panel.last_redraw_s)
        gaps.append(ticker.max_gap(start, rendered - panel.last_redraw_s))
        # Let the event loop settle (late update requests) so the next edit starts idle.
        run_events(app, 30)
    panel.shutdown()
    panel.close()
    panel.deleteLater()

    evaluate_times = time_call(lambda: evaluate(base, grid), edits)
    prepare_times = time_call(lambda: prepare_view_data(base, grid), edits)
    image = np.ascontiguousarray(evaluate(base, grid).sigma_z_m, dtype=np.float32)
    levels = (0.0, float(image.max()))
    bare = pg.PlotWidget()
    bare.resize(450, 420)
    item = pg.ImageItem(axisOrder="row-major")
    item.setColorMap(pg.colormap.get("viridis"))
    bare.addItem(item)
    bare.show()
    app.processEvents()

    def set_and_paint() -> None:
        item.setImage(image, autoLevels=False, levels=levels)
        bare.viewport().repaint()

    set_image_times = time_call(set_and_paint, edits)
    bare.close()
    bare.deleteLater()
    app.processEvents()
    return {
        "grid": grid,
        "to_rendered": median_ms(to_rendered),
        "to_heatmap": median_ms(to_heatmap),
        "p90_heatmap": 1000.0 * float(np.percentile(to_heatmap, 90)),
        "to_pixels": median_ms(to_pixels),
        "redraw": median_ms(redraws),
        "max_gap": 1000.0 * max(gaps),
        "median_gap": median_ms(gaps),
        "evaluate": median_ms(evaluate_times),
        "prepare": median_ms(prepare_times),
        "set_image": median_ms(set_image_times),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--edits", type=int, default=20)
    parser.add_argument("--grids", type=int, nargs="+", default=[256, 512, 1024])
    args = parser.parse_args(argv)
    app = QApplication.instance() or QApplication(sys.argv[:1])
    ticker = Ticker()
    idle_start = time.perf_counter()
    run_events(app, 1000)
    idle_gap_ms = 1000.0 * ticker.max_gap(idle_start, time.perf_counter())
    rows = [bench_grid(app, grid, args.edits, ticker) for grid in args.grids]

    print(f"\nLive-view latency, right-angle heatmap, median of {args.edits} edits "
          f"({os.cpu_count()} cores, Qt platform {app.platformName()})\n")
    header = ("grid", "to rendered", "heatmap paint", "p90 heatmap", "all painted", "redraw (UI)",
              "UI gap med/max", "evaluate()", "worker job", "bare setImage", "heat/eval+img", "heat/job+img")
    print(" | ".join(f"{h:>13}" for h in header))
    print("-+-".join("-" * 13 for _ in header))
    for r in rows:
        cells = (
            f"{r['grid']}²",
            f"{r['to_rendered']:.1f} ms", f"{r['to_heatmap']:.1f} ms", f"{r['p90_heatmap']:.1f} ms",
            f"{r['to_pixels']:.1f} ms", f"{r['redraw']:.1f} ms", f"{r['median_gap']:.0f}/{r['max_gap']:.0f} ms",
            f"{r['evaluate']:.1f} ms", f"{r['prepare']:.1f} ms", f"{r['set_image']:.1f} ms",
            f"{r['to_heatmap'] / (r['evaluate'] + r['set_image']):.2f}×",
            f"{r['to_heatmap'] / (r['prepare'] + r['set_image']):.2f}×",
        )
        print(" | ".join(f"{c:>13}" for c in cells))
    for r in rows:
        if r["grid"] == 512:
            verdict = "meets" if r["to_heatmap"] <= GOAL_MS else "MISSES"
            print(f"\n512²: median {r['to_heatmap']:.1f} ms from show_scenario to the heatmap painted — "
                  f"{verdict} the {GOAL_MS:g} ms goal ({r['to_pixels']:.1f} ms with every view painted).")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"Load average during the run: {load:.2f} on {os.cpu_count()} cores (other work skews the numbers).")
    print("UI gap: longest pause of a 5 ms UI-thread timer while the worker computes, median and max "
          f"over the edits (≈5 ms: the UI thread stays free); idle, the longest pause in 1 s was "
          f"{idle_gap_ms:.1f} ms in this run.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
