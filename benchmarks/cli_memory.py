"""Peak memory of ``planner-gui evaluate --json`` against the number of right-angle scenarios.

Run:  python benchmarks/cli_memory.py [--counts 100 1000 5000] [--resolution 256]

Each count runs in a fresh child process (the command exactly as a user runs it,
output sent to the null device); the peak is the child's maximum resident set
size (``resource.getrusage(RUSAGE_CHILDREN).ru_maxrss`` read by a wrapper around
just that one child), so it includes Python, numpy and the loaded project.
Goal (issue 13, item 17): 5,000 right-angle scenarios at the default
resolution under 500 MB.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

GOAL_MB = 500
GOAL_COUNT = 5_000

# Runs the command in a grandchild and prints that grandchild's peak RSS in kB (Linux: ru_maxrss is kB).
MEASURE = """
import resource, subprocess, sys
with open(sys.argv[1], "w") as sink:
    code = subprocess.call([sys.executable, "-m", "planner_gui", *sys.argv[2:]], stdout=sink)
print(code, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
"""


def right_angle_project(count: int, folder: Path) -> Path:
    """A project file of ``count`` right-angle scenarios (the GEMS geometry, altitudes varied)."""
    scenarios = [{"name": f"Right angle {i}", "mode": "right-angle", "look": "same-side",
                  "altitude_m": 8_000 + (i % 50) * 100, "near_range_m": 9_000, "swath_m": 37_000,
                  "spacing_m": 15_000} for i in range(count)]
    path = folder / f"right-angle-{count}.json"
    path.write_text(json.dumps({"format": "stereo-radar-plan", "version": 1, "project": {"name": "Memory"},
                                "scenarios": scenarios}), encoding="utf-8")
    return path


def peak_mb(project: Path, resolution: int) -> tuple[int, float, float]:
    """(exit status, peak resident MB, seconds) of one ``evaluate --json`` run."""
    start = time.perf_counter()
    result = subprocess.run([sys.executable, "-c", MEASURE, os.devnull, "evaluate", str(project), "--json",
                             "--resolution", str(resolution)], capture_output=True, text=True, check=True)
    seconds = time.perf_counter() - start
    code, kilobytes = result.stdout.split()
    return int(code), int(kilobytes) / 1024, seconds


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", type=int, nargs="+", default=[10, 100, 1_000, GOAL_COUNT])
    parser.add_argument("--resolution", type=int, default=256)
    args = parser.parse_args()
    print(f"evaluate --json, right-angle scenarios at --resolution {args.resolution}")
    print(f"{'scenarios':>10}  {'peak MB':>8}  {'seconds':>8}  exit")
    met = True
    with tempfile.TemporaryDirectory() as folder:
        for count in args.counts:
            code, megabytes, seconds = peak_mb(right_angle_project(count, Path(folder)), args.resolution)
            print(f"{count:>10,}  {megabytes:>8.0f}  {seconds:>8.1f}  {code}")
            if count >= GOAL_COUNT and (megabytes >= GOAL_MB or code != 0):
                met = False
    print(f"goal: {GOAL_COUNT:,} scenarios under {GOAL_MB} MB peak: {'met' if met else 'NOT met'}")
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
