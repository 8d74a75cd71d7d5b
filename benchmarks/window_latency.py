"""Latency of the real main window (issue 24, item 16), with the bare panel as the baseline in the same run.

Run from the repository root (no display needed; under ``xvfb-run -s "-screen 0 1366x768x24"`` with
``QT_QPA_PLATFORM=xcb`` for a real window system)::

    QT_QPA_PLATFORM=offscreen python benchmarks/window_latency.py [--edits 5]

For each of three projects — the bundled GEMS example, the same block located (the example's AOI), and
the Jacksboro terrain example (a DEM) — a `MainWindow` at 1366 × 768 is opened and then, ``--edits``
times each:

- *edit shown*: ``model.setData`` of a new altitude → the views panel's ``rendered`` signal (the
  scenario's views drawn), and in the DEM project → the terrain figures of the row ready as well;
- *table figs*: ``model.setData`` → the row's computed columns ready (computed in the table's worker);
- *select*: ``select_row`` of another row → ``rendered``;
- *UI blocked*: the longest pause of a 5 ms UI-thread timer from the edit to everything it set going drawn
  (the views, the table's figures, over a DEM its terrain figures and map), 0.1 s after (the longest of all
  edits, and the median of each edit's longest: a loaded machine makes the first noisy).  The benchmark
  waits in event loops of its own, never sleeping or joining a thread on the UI thread, which would count;
- *UI busy (CPU)*: the most CPU time the UI thread spent between two ticks of that timer over the same
  span: the longest the window's own work held the event loop, which other programs on a loaded machine
  cannot stretch;
- *UI CPU*: the UI thread's CPU time (``time.thread_time``) from the edit to its views and table figures shown:
  the work the edit costs the UI thread, which a loaded machine stretches in wall time but hardly changes;
- *select: blocked*: the longest pause of that timer from selecting another row to its views and map drawn,
  0.1 s after (the longest of all selects);
- *open*: ``MainWindow(project)`` → the first ``rendered`` (and the UI thread's CPU time meanwhile).

The app's `qt.collector.IdleCollector` runs the full garbage collections, as in the app: each edit and select
counts as the user's input (``--collector interpreter`` leaves them to the interpreter, wherever an
allocation tips its count: one inside an edit held the UI thread 64 ms).

Baseline, same run: the bare `ScenarioViewsPanel` (what ``gui_latency.py`` measures) on the same
scenarios, ``show_scenario`` → ``rendered``.  The goal: an edit shown in ≤ 50 ms without a DEM and
≤ 250 ms with one, the UI thread never blocked > 16 ms, opening ≤ 0.5 s.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import planner_gui.qt  # noqa: E402,F401  (PySide6 before pyqtgraph)
from PySide6.QtCore import QEventLoop, QSettings, Qt, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from planner_gui.geo.aoi import read_aoi  # noqa: E402
from planner_gui.geo.located import make_block  # noqa: E402
from planner_gui.project import commands as cmd  # noqa: E402
from planner_gui.project import fileformat  # noqa: E402
from planner_gui.project.terrain import PENDING  # noqa: E402
from planner_gui.qt.collector import IdleCollector  # noqa: E402
from planner_gui.qt.main_window import MainWindow  # noqa: E402
from planner_gui.qt.views.panel import ScenarioViewsPanel  # noqa: E402
from planner_gui.resources import example_project_path, resources_dir  # noqa: E402


class Ticker:
    """Timestamps (wall, and the UI thread's CPU time) of a 5 ms UI-thread timer."""

    def __init__(self) -> None:
        self.ticks: list[float] = []
        self.cpu: list[float] = []
        self.timer = QTimer()
        self.timer.setTimerType(Qt.TimerType.PreciseTimer)
        self.timer.setInterval(5)
        self.timer.timeout.connect(self._tick)
        self.timer.start()

    def _tick(self) -> None:
        self.ticks.append(time.perf_counter())
        self.cpu.append(time.thread_time())

    def max_gap(self, start: float, stop: float) -> float:
        """The longest wall time between ticks from ``start`` to ``stop``."""
        inside = [start] + [t for t in self.ticks if start < t < stop] + [stop]
        return max(b - a for a, b in zip(inside, inside[1:]))

    def max_busy(self, start: float, stop: float) -> float:
        """The most UI-thread CPU time between two ticks from ``start`` to ``stop``: the longest the window's
        own work held the event loop, whatever else the machine ran meanwhile (a loaded machine stretches
        the wall time of the same work)."""
        cpu = [c for t, c in zip(self.ticks, self.cpu) if start < t < stop]
        return max((b - a for a, b in zip(cpu, cpu[1:])), default=0.0)


def wait_for(app: QApplication, signal, timeout_s: float = 20.0) -> None:
    loop = QEventLoop()
    signal.connect(loop.quit)
    guard = QTimer()
    guard.setSingleShot(True)
    guard.timeout.connect(loop.quit)
    guard.start(int(timeout_s * 1000))
    loop.exec()
    signal.disconnect(loop.quit)
    if not guard.isActive():
        raise RuntimeError("timed out")
    guard.stop()


def wait_until(app: QApplication, condition, timeout_s: float = 60.0) -> None:
    """Run the event loop until ``condition()`` (checked every millisecond by a timer of the loop's own: a
    sleep outside the loop would hold the UI thread and count as the window's pause)."""
    if condition():
        return
    loop = QEventLoop()
    poll = QTimer()
    poll.setInterval(1)
    poll.timeout.connect(lambda: condition() and loop.quit())
    guard = QTimer()
    guard.setSingleShot(True)
    guard.timeout.connect(loop.quit)
    poll.start()
    guard.start(int(timeout_s * 1000))
    loop.exec()
    poll.stop()
    if not condition():
        raise RuntimeError("timed out")
    guard.stop()


def settle(app: QApplication, seconds: float) -> None:
    """Run the event loop for ``seconds`` (never sleeping outside it)."""
    loop = QEventLoop()
    QTimer.singleShot(int(seconds * 1000), loop.quit)
    loop.exec()


def projects(folder: Path) -> dict[str, Path]:
    """The three projects: the example, the example's block located, Jacksboro (copied with its DEM)."""
    examples = resources_dir() / "examples"
    located = folder / "located.json"
    project = fileformat.load(example_project_path())
    outer, holes = read_aoi(examples / "aoi" / "block7.geojson")
    fileformat.save(_with_block(project, make_block(outer, holes=holes)), located)
    shutil.copytree(examples / "terrain", folder / "terrain")
    jacksboro = folder / "terrain-jacksboro.json"
    shutil.copy(examples / "terrain-jacksboro.json", jacksboro)
    return {"example": example_project_path(), "located block": located, "Jacksboro (DEM)": jacksboro}


def _with_block(project, block):
    command = cmd.locate_block(project, block)
    return dataclasses.replace(project, block=command.new, bid=command.new_bid)


def median_ms(values: list[float]) -> float:
    return 1000.0 * statistics.median(values)


def bench_window(app: QApplication, path: Path, edits: int, ticker: Ticker, scratch: Path,
                 collector: IdleCollector | None = None) -> dict[str, float]:
    def user_acts() -> None:  # the key press or click an edit or a select comes with (the idle collector's clock)
        if collector is not None:
            collector.touch()

    settings = QSettings(str(scratch / f"{path.stem}.ini"), QSettings.Format.IniFormat)
    user_acts()  # File ▸ Open
    start, start_cpu = time.perf_counter(), time.thread_time()
    window = MainWindow(path, settings=settings, autosave_dir=scratch / "state", recover=False)
    window.resize(1350, 728)
    window.show()
    panel = window.views_panel
    wait_for(app, panel.rendered)
    opened, open_cpu = time.perf_counter() - start, time.thread_time() - start_cpu
    open_gap = ticker.max_gap(start, time.perf_counter())
    terrain = window.document.project.block is not None and "terrain" in window.document.project.block.extra
    if terrain:
        wait_until(app, lambda: window.document.terrain_figures(0) != PENDING)
        window.terrain_map.wait()
    settle(app, 0.3)
    model = window.model
    column = model.column_of("altitude_m")
    shown, figures, gaps, busy, selects, tables, cpu, select_gaps = [], [], [], [], [], [], [], []
    has_summaries = hasattr(model, "summaries")  # the run before the table's worker: computed in data()
    row = 0
    for i in range(edits):
        altitude = model.scenario(row).altitude_m + 10.0 * (i + 1)
        begin, begin_cpu = time.perf_counter(), time.thread_time()
        user_acts()
        model.setData(model.index(row, column), altitude)
        wait_for(app, panel.rendered)
        done = time.perf_counter()
        shown.append(done - begin)
        if has_summaries:
            wait_until(app, lambda: model.summary(row) is not None)
        tables.append(time.perf_counter() - begin)
        cpu.append(time.thread_time() - begin_cpu)
        if terrain:
            wait_until(app, lambda: window.document.terrain_figures(row) != PENDING)
            figures.append(time.perf_counter() - begin)
            wait_until(app, lambda: window.terrain_map.wait(0))  # never a join on the UI thread: it would count
        settle(app, 0.1)
        gaps.append(ticker.max_gap(begin, time.perf_counter()))  # the edit and all it set going (the map too)
        busy.append(ticker.max_busy(begin, time.perf_counter()))
        other = 1 + i % max(1, model.rowCount() - 1)
        begin = time.perf_counter()
        user_acts()
        window.select_row(other)
        wait_for(app, panel.rendered)
        selects.append(time.perf_counter() - begin)
        wait_until(app, lambda: window.terrain_map.wait(0))
        settle(app, 0.1)
        select_gaps.append(ticker.max_gap(begin, time.perf_counter()))
        user_acts()
        window.select_row(row)
        wait_until(app, lambda: panel.data is not None and panel.data.scenario == model.scenario(row), 20.0)
        wait_until(app, lambda: window.terrain_map.wait(0))
        settle(app, 0.1)
    window.undo_stack.setClean()  # no "save the changes?" on close
    window.files.autosave_timer.stop()
    window.files.release()
    panel.shutdown()
    window.terrain_map.shutdown()
    window.whatif.shutdown()
    window.document.terrain.wait(30)
    window.close()
    window.deleteLater()
    settle(app, 0.1)
    return {"open": opened, "open_gap": open_gap, "shown": median_ms(shown),
            "figures": median_ms(figures) if figures else float("nan"), "select": median_ms(selects),
            "table": median_ms(tables),
            "gap": 1000.0 * max(gaps), "gap_median": median_ms(gaps), "busy": 1000.0 * max(busy),
            "cpu": median_ms(cpu), "select_gap": 1000.0 * max(select_gaps),
            "open_cpu": open_cpu}


def bench_panel(app: QApplication, path: Path, edits: int) -> float:
    """The bare panel on the project's first scenario, edited as the window's: show_scenario → rendered."""
    project = fileformat.load(path)
    panel = ScenarioViewsPanel()
    panel.resize(900, 480)
    panel.set_block(project.bid, project.block)
    panel.show()
    base = project.scenarios[0]
    panel.show_scenario(base)
    wait_for(app, panel.rendered)
    times = []
    for i in range(edits):
        scenario = base.with_changes(altitude_m=base.altitude_m + 10.0 * (i + 1))
        begin = time.perf_counter()
        panel.show_scenario(scenario)
        wait_for(app, panel.rendered)
        times.append(time.perf_counter() - begin)
        settle(app, 0.05)
    panel.shutdown()
    panel.close()
    panel.deleteLater()
    return median_ms(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--edits", type=int, default=5)
    parser.add_argument("--only", metavar="WORD", help="only the projects whose name holds WORD (e.g. Jacksboro)")
    parser.add_argument("--collector", choices=("idle", "interpreter"), default="idle",
                        help="who runs the full garbage collections: the app's idle collector (as the app does) "
                             "or the interpreter (wherever an allocation tips the count)")
    args = parser.parse_args(argv)
    app = QApplication.instance() or QApplication(sys.argv[:1])
    ticker = Ticker()
    collector = IdleCollector(app) if args.collector == "idle" else None
    with tempfile.TemporaryDirectory() as folder:
        scratch = Path(folder)
        os.environ["PLANNER_GUI_STATE_DIR"] = str(scratch / "state")
        rows = []
        for name, path in projects(scratch).items():
            if args.only and args.only.lower() not in name.lower():
                continue
            panel_ms = bench_panel(app, path, args.edits)
            window = bench_window(app, path, args.edits, ticker, scratch, collector)
            rows.append((name, panel_ms, window))
    print(f"\nThe main window at 1350 × 728, median of {args.edits} edits ({os.cpu_count()} cores, "
          f"Qt platform {app.platformName()}, load {os.getloadavg()[0]:.2f}; full garbage collections: "
          f"{args.collector})\n")
    header = ("project", "panel (base)", "edit shown", "÷ panel", "table figs", "+ terrain figs", "select row",
              "UI blocked", "blocked median", "UI busy (CPU)", "UI CPU", "select: blocked", "open",
              "open: UI blocked", "open: UI CPU")
    print(" | ".join(f"{h:>15}" for h in header))
    print("-+-".join("-" * 15 for _ in header))
    for name, panel_ms, r in rows:
        cells = (name, f"{panel_ms:.0f} ms", f"{r['shown']:.0f} ms", f"{r['shown'] / panel_ms:.2f}×",
                 f"{r['table']:.0f} ms",
                 "—" if r["figures"] != r["figures"] else f"{r['figures']:.0f} ms", f"{r['select']:.0f} ms",
                 f"{r['gap']:.0f} ms", f"{r['gap_median']:.0f} ms", f"{r['busy']:.0f} ms", f"{r['cpu']:.0f} ms",
                 f"{r['select_gap']:.0f} ms", f"{1000 * r['open']:.0f} ms",
                 f"{1000 * r['open_gap']:.0f} ms", f"{1000 * r['open_cpu']:.0f} ms")
        print(" | ".join(f"{c:>15}" for c in cells))
    print("\nGoal: edit shown ≤ 50 ms without a DEM, ≤ 250 ms with one; UI blocked ≤ 16 ms; open ≤ 500 ms.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
