"""Time the Excel bid export of a 20-scenario project at 256 samples per axis.

Run from the repository root::

    python benchmarks/export_speed.py            # both projects, 3 runs each
    python benchmarks/export_speed.py --runs 1 --resolution 512

Two projects: every scenario right angle (20 × 256² σz grids evaluated; the
grid sheets hold them at `GRID_CAP_2D`² cells), and a mix of parallel and right
angle like a real bid.  Prints the best and the median wall time of each.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from planner_gui.core.cost import BidInputs  # noqa: E402
from planner_gui.export.excel import GRID_CAP_2D, export_workbook  # noqa: E402
from planner_gui.project.project import Project  # noqa: E402
from planner_gui.project.scenario import Scenario  # noqa: E402

SCENARIOS = 20


def right_angle_project() -> Project:
    scenarios = [Scenario.create(name=f"Right angle, d = {d:,.0f} m", mode="right-angle", spacing_m=d)
                 for d in (10_000.0 + 1_350.0 * i for i in range(SCENARIOS))]
    return Project(name="20 right-angle scenarios", bid=BidInputs(), scenarios=scenarios)


def mixed_project() -> Project:
    scenarios = []
    for i in range(SCENARIOS):
        if i % 4 == 3:
            scenarios.append(Scenario.create(name=f"Right angle {i}", mode="right-angle",
                                             spacing_m=18_500.0 + 500.0 * i))
        else:
            n = 2 + i % 3
            scenarios.append(Scenario.create(name=f"Same side n = {n}, {i}", coverage=n,
                                             spacing_m=37_000.0 / n - 100.0 * i,
                                             reduction="all" if i % 2 else "best-pair"))
    return Project(name="20 mixed scenarios", bid=BidInputs(), scenarios=scenarios)


def time_export(project: Project, resolution: int, runs: int) -> list[float]:
    times = []
    with tempfile.TemporaryDirectory() as directory:
        for run in range(runs):
            path = Path(directory) / f"bid-{run}.xlsx"
            start = time.perf_counter()
            export_workbook(project, path, resolution=resolution)
            times.append(time.perf_counter() - start)
            size = path.stat().st_size
    print(f"{project.name:28s} resolution {resolution}: best {min(times):.2f} s, "
          f"median {statistics.median(times):.2f} s over {runs} runs; {size / 1e6:.1f} MB")
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=int, default=256)
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    print(f"grid sheets hold at most {GRID_CAP_2D} × {GRID_CAP_2D} cells per right-angle scenario")
    for project in (right_angle_project(), mixed_project()):
        time_export(project, args.resolution, args.runs)


if __name__ == "__main__":
    main()
