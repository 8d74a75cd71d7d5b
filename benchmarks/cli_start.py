"""The command line's start: a one-scenario ``planner-gui evaluate`` against ``python -c pass`` (issue 24, item 14).

Run from the repository root::

    python benchmarks/cli_start.py                     # 15 runs of each, interleaved
    python benchmarks/cli_start.py --runs 30
    python benchmarks/cli_start.py --source /tmp/old   # also another tree's planner_gui (git archive of a commit)

The project is the bundled example's first scenario alone (no located block), written to a temporary file.
Each command runs in a fresh interpreter, the commands interleaved so that a busy machine slows them alike;
the medians are printed, and each as a ratio to ``python -c pass`` measured in the same run.  Also said: which
of pyproj, rasterio, shapely, openpyxl, reportlab and PySide6 the command imported (none should be).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEAVY = ("pyproj", "rasterio", "shapely", "openpyxl", "reportlab", "PySide6")
EVALUATE = ("import sys; from planner_gui.cli import main; code = main(['evaluate', sys.argv[1]]); "
            "print('IMPORTED', [m for m in %r if m in sys.modules], file=sys.stderr); raise SystemExit(code)" % (HEAVY,))


def one_scenario_project(folder: Path) -> Path:
    example = json.loads((ROOT / "resources" / "examples" / "gems-1975.json").read_text(encoding="utf-8"))
    example["scenarios"] = example["scenarios"][:1]
    path = folder / "one-scenario.json"
    path.write_text(json.dumps(example), encoding="utf-8")
    return path


def timed(command: list[str], env: dict[str, str]) -> tuple[float, str]:
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, env=env, cwd=tempfile.gettempdir())
    seconds = time.perf_counter() - started
    if done.returncode != 0:
        raise SystemExit(f"{command}: exit {done.returncode}\n{done.stderr}")
    imported = next((line for line in done.stderr.splitlines() if line.startswith("IMPORTED")), "")
    return seconds, imported


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15)
    parser.add_argument("--source", type=Path, action="append", default=[],
                        help="another tree holding planner_gui/ to time beside this one")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        project = one_scenario_project(Path(folder))
        trees = {"this tree": ROOT, **{str(path): path for path in args.source}}
        cases = {"python -c pass": ([sys.executable, "-c", "pass"], dict(os.environ))}
        for name, tree in trees.items():
            env = {**os.environ, "PYTHONPATH": str(tree)}
            cases[f"evaluate ({name})"] = ([sys.executable, "-c", EVALUATE, str(project)], env)
        times: dict[str, list[float]] = {name: [] for name in cases}
        imported: dict[str, str] = {}
        for _ in range(args.runs):
            for name, (command, env) in cases.items():
                seconds, heavy = timed(command, env)
                times[name].append(seconds)
                imported[name] = heavy
    base = statistics.median(times["python -c pass"])
    print(f"{args.runs} runs each, medians")
    for name, values in times.items():
        median = statistics.median(values)
        print(f"  {name:<40} {median * 1000:7.0f} ms  {median / base:5.2f} × python -c pass  "
              f"{imported.get(name, '')}")


if __name__ == "__main__":
    main()
