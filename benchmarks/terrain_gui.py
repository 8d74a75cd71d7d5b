"""The app with a 1000 × 1000 DEM: the terrain map computed in the worker while the UI stays free (issue 10,
item 8).

Run from the repository root (no display needed)::

    QT_QPA_PLATFORM=offscreen python benchmarks/terrain_gui.py [--size 1000] [--repeat 3]

Writes a project like the benchmark of `benchmarks/terrain_speed.py` (synthetic relief on 30 m cells in
UTM 16N, a Deflate GeoTIFF, the block filling it but for the swaths' margins, same side with four lines per
point), opens the main window on it and, for each scenario shown on the Terrain tab, measures:

- *to drawn*: from asking the terrain map for the scenario to its picture being drawn (the DEM read, σz and
  the masks computed in the worker, the RGBA picture, the UI thread's hand-over);
- *UI max gap*: a QTimer ticks every 5 ms on the UI thread all the while; the longest gap between ticks
  (compare the idle baseline printed first) says whether keystrokes would wait;
- *cancel*: from `cancel()` a moment into a computation to the worker having stopped.

Baseline measured in the same run: `evaluate_terrain` of the same scenario called directly (no window).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import planner_gui.qt  # noqa: E402,F401  (PySide6 before pyqtgraph)
from PySide6.QtCore import QElapsedTimer, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from planner_gui.geo.crs import to_wgs84  # noqa: E402
from planner_gui.project.fileformat import load  # noqa: E402
from planner_gui.project.terrain import project_dem, scenario_terrain  # noqa: E402
from planner_gui.qt.main_window import MainWindow  # noqa: E402
from terrain_speed import CRS, _write_geotiff, scenario_and_block, synthetic_dem  # noqa: E402


def write_project(folder: Path, size: int) -> Path:
    dem = synthetic_dem(size, 30.0)
    _write_geotiff(folder / "dem.tif", dem)
    scenario, block = scenario_and_block(dem)
    e0, n0, e1, n1 = block.frame.polygon_en.bounds
    lon, lat = to_wgs84(CRS, [e0, e1, e1, e0], [n0, n0, n1, n1])
    rows = [scenario.to_dict() | {"name": f"Same side, n = 4, altitude {altitude:,.0f} m", "altitude_m": altitude}
            for altitude in (5000.0, 5200.0, 5400.0)]
    project = {"name": "Terrain benchmark", "currency": "USD", "block": {
        "polygon": [[float(a), float(b)] for a, b in zip(lon, lat)], "heading_deg": 0.0, "crs": CRS,
        "terrain": {"path": "dem.tif"}}}
    path = folder / "terrain-benchmark.json"
    path.write_text(json.dumps({"format": "stereo-radar-plan", "version": 2, "project": project,
                                "scenarios": rows}))
    return path


class GapMeter:
    """The longest wait between ticks of a 5 ms timer on the UI thread."""

    def __init__(self) -> None:
        self.timer = QTimer()
        self.timer.setInterval(5)
        self.timer.timeout.connect(self._tick)
        self.clock = QElapsedTimer()
        self.longest = 0

    def start(self) -> None:
        self.longest = 0
        self.clock.start()
        self.timer.start()

    def _tick(self) -> None:
        self.longest = max(self.longest, self.clock.restart())

    def stop(self) -> int:
        self.timer.stop()
        return self.longest


def wait_until(app: QApplication, condition, timeout_s: float = 120.0) -> None:
    deadline = time.perf_counter() + timeout_s
    while not condition():
        if time.perf_counter() > deadline:
            raise TimeoutError("the terrain map did not finish")
        app.processEvents()
        time.sleep(0.001)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    app = QApplication.instance() or QApplication(sys.argv)
    with tempfile.TemporaryDirectory() as folder:
        path = write_project(Path(folder), args.size)
        project = load(path)
        dem = project_dem(project, path)
        direct = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            scenario_terrain(project, 0, dem)
            direct.append(time.perf_counter() - start)
        window = MainWindow(str(path))
        window.resize(1600, 1000)
        window.show()
        view = window.terrain_map
        wait_until(app, lambda: view.data is not None)  # the window opens on the terrain map
        view.wait(30_000)
        # The table's terrain column computes every scenario in its own thread: done before the baseline.
        wait_until(app, lambda: window.document.terrain.wait(0.01))
        for _ in range(50):
            app.processEvents()
        meter = GapMeter()
        meter.start()
        idle_start = time.perf_counter()
        while time.perf_counter() - idle_start < 0.5:
            app.processEvents()
            time.sleep(0.001)
        idle_gap = meter.stop()
        drawn, gaps = [], []
        for k in range(args.repeat):
            row = 1 + k % 2
            before = view.data
            meter.start()
            start = time.perf_counter()
            view.show_scenario(window.document.project, window.files.path, row)
            wait_until(app, lambda: view.data is not before)
            drawn.append(time.perf_counter() - start)
            gaps.append(meter.stop())
        cancels = []
        for k in range(args.repeat):
            view.show_scenario(window.document.project, window.files.path, k % 3)
            started = time.perf_counter()
            while time.perf_counter() - started < 0.1:
                app.processEvents()
            start = time.perf_counter()
            view.cancel()
            view.wait(30_000)
            cancels.append(time.perf_counter() - start)
        window.close()
        app.processEvents()
    print(f"Terrain map, {args.size} × {args.size} DEM (30 m), {args.repeat} runs (medians)")
    print(f"  evaluate_terrain alone        {statistics.median(direct):6.2f} s")
    print(f"  to drawn in the window        {statistics.median(drawn):6.2f} s "
          f"({statistics.median(drawn) / statistics.median(direct):.1f} × alone)")
    print(f"  UI max gap while computing    {statistics.median(gaps):6.0f} ms (idle baseline {idle_gap} ms)")
    print(f"  cancel to stopped             {statistics.median(cancels) * 1000:6.0f} ms")


if __name__ == "__main__":
    main()
