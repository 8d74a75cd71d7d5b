"""Speed of the cheapest-plan search (SPEC §13) against one plain `evaluate` per candidate, in the same run.

Run:  python benchmarks/search_speed.py [--repeats 3] [--plain 300] [--baseline DIR [--baseline-python PY]]

The default search of the bundled example (every mode, altitudes 3–12 km in 500 m steps, n up to 6, the
100 m requirement over the whole block: what ``planner-gui optimise`` runs with its default options) is
timed ``--repeats`` times; its candidates per second are set against ``evaluate()`` plus ``bid_cost()``
called once per candidate on ``--plain`` candidates of the same search space (what a loop over the
candidates would cost).  ``--baseline DIR`` times the same search of another version of the planner (a
checkout, e.g. ``git worktree add /tmp/main main``) in the same run, its runs interleaved with this one's so
that both see the same load, with ``--baseline-python`` (a venv with that version's dependencies; default:
this interpreter).  Goals (issue 18): at least 50,000 candidates a second, and the default search in at
most 2 s.  The machine is shared and noisy: read the ratios, not the milliseconds; the CPU seconds (the
search's process, every thread) say how much work it was whatever the load.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

from planner_gui.core.cost import bid_cost
from planner_gui.core.evaluation import evaluate
from planner_gui.core.plan_error import PlanError
from planner_gui.project import fileformat
from planner_gui.resources import example_project_path
from planner_gui.search import engine
from planner_gui.search.optimiser import SearchBounds, search

GOAL_CANDIDATES_PER_S = 50_000
GOAL_SECONDS = 2.0


def plain_candidates(base, count: int, seed: int = 1975) -> list:
    """``count`` valid candidates drawn from the search's space (modes, n, altitudes, spacings)."""
    rng = np.random.default_rng(seed)
    shapes = [dict(mode="parallel", look="same-side"), dict(mode="parallel", look="opposite-side"),
              dict(mode="right-angle")]
    found = []
    while len(found) < count:
        shape = dict(shapes[rng.integers(len(shapes))])
        altitude = float(rng.choice(np.arange(3_000.0, 12_001.0, 500.0)))
        spacing = float(rng.uniform(1_000.0, 2 * (base.near_range_m + base.swath_m)))
        if shape["mode"] == "parallel" and shape["look"] == "same-side":
            shape.update(coverage=int(rng.integers(2, 7)), reduction=str(rng.choice(["all", "best-pair"])))
        try:
            found.append(base.with_changes(**shape, altitude_m=altitude, spacing_m=spacing))
        except PlanError:
            continue
    return found


# One default search, timed by the version under test itself (its result's seconds) and by the CPU clock.
_BASELINE_RUN = """
import json, time
from planner_gui.project import fileformat
from planner_gui.resources import example_project_path
from planner_gui.search.optimiser import SearchBounds, search
project = fileformat.load(example_project_path())
cpu = time.process_time()
result = search(project.scenarios[0], project.bid, SearchBounds())
print(json.dumps({"seconds": result.seconds, "cpu": time.process_time() - cpu, "candidates": result.candidates,
                  "best": result.best.scenario.name if result.best else None}))
"""


def baseline_run(directory: str, python: str) -> dict:
    """The default search of the planner checked out in ``directory``, in its own process."""
    env = {**os.environ, "PYTHONPATH": os.path.abspath(directory)}
    out = subprocess.run([python, "-c", _BASELINE_RUN], cwd=directory, env=env, capture_output=True, text=True,
                         check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--plain", type=int, default=300, help="candidates for the plain evaluate loop")
    parser.add_argument("--baseline", help="a checkout of another version of the planner, timed in the same run")
    parser.add_argument("--baseline-python", default=sys.executable, help="the interpreter for --baseline")
    args = parser.parse_args()
    project = fileformat.load(example_project_path())
    base = project.scenarios[0]

    runs, cpus, baseline = [], [], []
    for _ in range(args.repeats):
        if args.baseline:
            baseline.append(baseline_run(args.baseline, args.baseline_python))
        cpu = time.process_time()
        result = search(base, project.bid, SearchBounds())
        cpus.append(time.process_time() - cpu)
        runs.append((result.seconds, result.candidates))
    seconds = statistics.median(s for s, _ in runs)
    candidates = runs[0][1]
    rate = candidates / seconds

    # The same search with every candidate evaluated on all its samples (no screen).
    strides = engine.SCREEN_STRIDES
    engine.SCREEN_STRIDES = ()
    unscreened = search(base, project.bid, SearchBounds())
    engine.SCREEN_STRIDES = strides

    sample = plain_candidates(base, args.plain)
    start = time.perf_counter()
    for scenario in sample:
        evaluate(scenario).block.share_within_requirement
        bid_cost(scenario, project.bid).total
    plain_rate = len(sample) / (time.perf_counter() - start)

    best = result.best
    print(f"default search: {candidates:,} candidates in {seconds:.2f} s (median of {args.repeats}; "
          f"{statistics.median(cpus):.2f} s of CPU) = {rate:,.0f} candidates/s")
    if baseline:
        base_seconds = statistics.median(b["seconds"] for b in baseline)
        base_cpu = statistics.median(b["cpu"] for b in baseline)
        base_rate = baseline[0]["candidates"] / base_seconds
        print(f"baseline ({args.baseline}): {baseline[0]['candidates']:,} candidates in {base_seconds:.2f} s "
              f"({base_cpu:.2f} s of CPU) = {base_rate:,.0f} candidates/s; best: {baseline[0]['best']}")
        print(f"against the baseline: {base_seconds / seconds:.2f}x the speed ({base_cpu / statistics.median(cpus):.2f}x "
              f"in CPU), {rate / base_rate:.2f}x the candidates/s")
    print(f"without the screen (every sample of every candidate): {unscreened.candidates:,} in "
          f"{unscreened.seconds:.2f} s = {unscreened.candidates / unscreened.seconds:,.0f} candidates/s")
    print(f"plain evaluate + bid_cost per candidate: {plain_rate:,.0f} candidates/s")
    print(f"ratio: {rate / plain_rate:.1f}x ({unscreened.candidates / unscreened.seconds / plain_rate:.1f}x "
          "without the screen)")
    print(f"best: {best.scenario.name if best else None}, {best.bid_total:,.0f}" if best else "best: none")
    print(f"goal {GOAL_CANDIDATES_PER_S:,} candidates/s: {'met' if rate >= GOAL_CANDIDATES_PER_S else 'MISSED'}; "
          f"goal default search < {GOAL_SECONDS:g} s: {'met' if seconds < GOAL_SECONDS else 'MISSED'}")


if __name__ == "__main__":
    main()
