"""Speed of the evaluation that runs on every edit, against baselines measured in the same run.

Run:  python benchmarks/core_speed.py [--repeats 7]

Right angle: ``evaluate()`` on N×N grids (256², 1024², 2048²) against (a) one
plain numpy evaluation of Graham's Eq. 11 on a meshgrid of the same size, the
cheapest way to get the σz field alone, and (b) a per-point Python loop over
Eq. 11 timed on a subsample.  Parallel: a 10⁵-point strip (n = 4, all pairs)
against a per-point Python loop over the pair formulas.  The rigorous
combination (SPEC §15) against the paper's over the same points (goal ≤ 3×),
and the Monte Carlo check of 20,000 trials at 25 points.  The machines are
noisy: read the ratios, not the milliseconds.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from planner_gui.core.evaluation import error_budget, evaluate
from planner_gui.core.geometry import sample_points
from planner_gui.core.modes import viewing_mode
from planner_gui.core.rigorous import rigorous_variances_at
from planner_gui.core.simulation import check_by_simulation
from planner_gui.project.scenario import Scenario

LOOP_SAMPLE = 20_000


def best_of(function, repeats: int) -> float:
    """Median wall time of ``function()`` in seconds."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def plain_equation_11(scenario: Scenario, n: int) -> np.ndarray:
    """σz of Eq. 11 on a full meshgrid, written the obvious way."""
    h = scenario.altitude_m - scenario.terrain_m
    axis = np.linspace(scenario.near_range_m, scenario.near_range_m + scenario.spacing_m, n)
    x, y = np.meshgrid(axis, axis)
    sr, sa, sv = scenario.sigma_range_m, scenario.sigma_across_m, scenario.sigma_vertical_m
    psi = math.radians(scenario.sigma_ortho_deg)
    return np.sqrt((x**2 + y**2 + 2 * h**2) * sr**2 + 2 * x**2 * y**2 * psi**2
                   + 2 * h**2 * sv**2 + (x**2 + y**2) * sa**2) / (2 * h)


def loop_equation_11(scenario: Scenario, points: int) -> list[float]:
    h = scenario.altitude_m - scenario.terrain_m
    sr, sa, sv = scenario.sigma_range_m, scenario.sigma_across_m, scenario.sigma_vertical_m
    psi = math.radians(scenario.sigma_ortho_deg)
    side = int(math.sqrt(points))
    out = []
    for i in range(side):
        y = scenario.near_range_m + (i + 0.5) * scenario.spacing_m / side
        for j in range(side):
            x = scenario.near_range_m + (j + 0.5) * scenario.spacing_m / side
            out.append(math.sqrt((x * x + y * y + 2 * h * h) * sr * sr + 2 * x * x * y * y * psi * psi
                                 + 2 * h * h * sv * sv + (x * x + y * y) * sa * sa) / (2 * h))
    return out


def loop_parallel(scenario: Scenario, points: int) -> list[float]:
    h = scenario.altitude_m - scenario.terrain_m
    sr, sa, sv = scenario.sigma_range_m, scenario.sigma_across_m, scenario.sigma_vertical_m
    n, d = scenario.coverage, scenario.spacing_m
    width = scenario.swath_m - (n - 1) * d
    out = []
    for i in range(points):
        g1 = scenario.near_range_m + (i + 0.5) * width / points
        information = 0.0
        for k in range(1, n):
            g2 = g1 + k * d
            r1s, r2s, s = g1 * g1 + h * h, g2 * g2 + h * h, g2 - g1
            var = ((g1 * g1 * r2s + g2 * g2 * r1s) * sr * sr + 2 * g1 * g1 * g2 * g2 * sa * sa) / (h * h * s * s) \
                + (g1 * g1 + g2 * g2) * sv * sv / (s * s)
            information += 1.0 / var
        out.append(math.sqrt(1.0 / information))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    right = Scenario.create(mode="right-angle", spacing_m=37_000)
    loop_time = best_of(lambda: loop_equation_11(right, LOOP_SAMPLE), 3)
    side = int(math.sqrt(LOOP_SAMPLE))
    loop_per_point = loop_time / (side * side)
    print(f"Right angle (Eq. 11), median of {args.repeats}; loop timed on {side * side} points")
    print(f"{'grid':>7} {'evaluate ms':>12} {'plain Eq.11 ms':>15} {'ratio':>6} {'vs loop/pt':>11}")
    for n in (256, 1024, 2048):
        ours = best_of(lambda: evaluate(right, n), args.repeats)
        plain = best_of(lambda: plain_equation_11(right, n), args.repeats)
        speedup = loop_per_point / (ours / (n * n))
        print(f"{n:>5}² {ours * 1e3:12.2f} {plain * 1e3:15.2f} {ours / plain:6.2f} {speedup:10.0f}×")
    strip = Scenario.create(coverage=4, spacing_m=9_250)
    points = 100_000
    ours = best_of(lambda: evaluate(strip, points), args.repeats)
    loop_time = best_of(lambda: loop_parallel(strip, LOOP_SAMPLE), 3)
    speedup = (loop_time / LOOP_SAMPLE) / (ours / points)
    print(f"\nParallel strip n = 4 all pairs, {points} points: evaluate {ours * 1e3:.2f} ms; "
          f"per point {speedup:.0f}× faster than a Python loop (timed on {LOOP_SAMPLE} points)")
    rigorous_against_paper(args.repeats)
    started = time.perf_counter()
    check_by_simulation(strip, trials=20_000, points=25)
    print(f"Monte Carlo check, n = 4, 20,000 trials × 25 points: {time.perf_counter() - started:.2f} s")


def rigorous_against_paper(repeats: int, points: int = 8192) -> None:
    """The rigorous estimate's cost against the paper's combination over the same points (goal ≤ 3×)."""
    print(f"\nRigorous combination against the paper's, {points} points, median of {repeats} (goal ≤ 3×)")
    for n in (3, 4, 8, 20):
        scenario = Scenario.create(coverage=n, spacing_m=37_000 / n * 0.95)
        mode, budget = viewing_mode(scenario), error_budget(scenario)
        x = sample_points(mode.region(scenario), points)
        paper = best_of(lambda: mode.pair_variances_at(scenario, x, budget), repeats * 5)
        rigorous = best_of(lambda: rigorous_variances_at(mode, scenario, x, budget), repeats * 5)
        print(f"  n = {n:>2}: paper {paper * 1e3:7.3f} ms, rigorous {rigorous * 1e3:7.3f} ms, "
              f"ratio {rigorous / paper:4.2f}")


if __name__ == "__main__":
    main()
