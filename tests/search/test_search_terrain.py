"""The search with terrain (SPEC §13): the ranked plans re-checked and re-ranked over the Jacksboro DEM."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from planner_gui.core.plan_error import PlanError
from planner_gui.project import fileformat
from planner_gui.project.scenario import FIELD_NAMES, Scenario
from planner_gui.project.terrain import project_dem, scenario_terrain
from planner_gui.resources import resources_dir
from planner_gui.search.optimiser import SearchBounds, search
from planner_gui.search.terrain import over_terrain
from planner_gui.terrain.dem import Dem

EXAMPLE = resources_dir() / "examples" / "terrain-jacksboro.json"


@pytest.fixture(scope="module")
def jacksboro():
    project = fileformat.load(EXAMPLE)
    return project, project_dem(project, EXAMPLE)


def terrain_share(project, dem, scenario) -> float:
    """The plan's share within the requirement over the DEM, as `evaluate --json` gives it."""
    alone = dataclasses.replace(project, scenarios=[scenario])
    return scenario_terrain(alone, 0, dem).figures.share_within_requirement


def test_terrain_drops_the_flat_best_and_the_new_best_meets_the_requirement_over_the_dem(jacksboro):
    project, dem = jacksboro
    flat = search(project.scenarios[0], project.bid, SearchBounds(within=1.0))
    checked = over_terrain(flat, project.block, dem, project.bid.run_in_m)
    # The flat best (opposite side, far apart) meets 30 m everywhere on the flat block, not over the ridges.
    assert flat.best.block_share_within_requirement == 1.0
    assert terrain_share(project, dem, flat.best.scenario) < 1.0
    best = checked.best
    assert best is not None and best.scenario != flat.best.scenario
    assert terrain_share(project, dem, best.scenario) == pytest.approx(1.0, abs=1e-12)
    assert best.block_share_within_requirement == pytest.approx(1.0, abs=1e-12)
    assert best.bid_total > flat.best.bid_total
    # Re-ranked: cheapest first; every kept plan passes over the DEM; the ones cheaper than the best do not.
    totals = [p.bid_total for p in checked.plans]
    assert totals == sorted(totals)
    for plan in checked.plans:
        assert terrain_share(project, dem, plan.scenario) >= 1.0 - 1e-12
    assert checked.binding == "terrain"
    assert flat.best.scenario.name in checked.binding_words and "DEM" in checked.binding_words
    assert all(p in checked.plans for p in checked.pareto)


def test_when_terrain_drops_every_plan_the_reason_says_so(jacksboro):
    project, dem = jacksboro
    flat = search(project.scenarios[0], project.bid, SearchBounds(modes=("opposite-side",), within=1.0))
    assert flat.best is not None
    checked = over_terrain(flat, project.block, dem, project.bid.run_in_m)
    assert checked.best is None and checked.pareto == ()
    assert "over the DEM" in checked.reason and flat.best.scenario.name in checked.reason
    best_share = max(terrain_share(project, dem, p.scenario) for p in flat.plans)
    assert checked.best_share == pytest.approx(best_share, abs=1e-12)


def test_a_plan_the_terrain_keeps_is_unchanged_but_for_its_figures(jacksboro):
    project, dem = jacksboro
    flat = search(project.scenarios[0], project.bid, SearchBounds(within=0.9))
    checked = over_terrain(flat, project.block, dem, project.bid.run_in_m)
    assert checked.best.scenario == flat.best.scenario  # > 99 % over the DEM: it stays the best
    assert checked.binding == flat.binding
    assert checked.best.block_share_within_requirement == pytest.approx(
        terrain_share(project, dem, flat.best.scenario), abs=1e-12)


def test_plans_whose_swaths_leave_the_dem_are_named_and_left_out_the_others_checked(jacksboro):
    # The DEM cut to the block's latitudes (± about 1.5 km): the parallel plans' swaths lie east and west
    # of the block, inside it; the right angle's crossing set looks north from below the block: outside.
    project, dem = jacksboro
    centres = dem.y0 - (np.arange(dem.shape[0]) + 0.5) * dem.dy
    rows = np.flatnonzero((centres > 36.515) & (centres < 36.665))
    cut = Dem(dem.heights_m[rows[0]:rows[-1] + 1], dem.x0, dem.y0 - rows[0] * dem.dy, dem.dx, dem.dy, dem.crs,
              path="cut.asc")
    flat = search(project.scenarios[0], project.bid, SearchBounds(within=1.0))
    crossing = [p for p in flat.plans if p.scenario.mode == "right-angle"]
    assert crossing and min(p.bid_total for p in crossing) < flat.plans[-1].bid_total
    checked = over_terrain(flat, project.block, cut, project.bid.run_in_m)
    assert checked.best is not None and all(p.scenario.mode != "right-angle" for p in checked.plans)
    assert "could not be checked over the DEM" in checked.binding_words
    assert "cut.asc: the DEM does not cover the block and the lines' swaths" in checked.binding_words
    with pytest.raises(PlanError):  # a DEM that covers no plan: nothing to check
        west = Dem(dem.heights_m[:, :40], dem.x0, dem.y0, dem.dx, dem.dy, dem.crs, path="west.asc")
        over_terrain(flat, project.block, west, project.bid.run_in_m)


def test_optimise_on_a_terrain_project_ranks_over_the_dem():
    result = subprocess.run([sys.executable, "-m", "planner_gui", "optimise", str(EXAMPLE), "--json"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["binding"] == "terrain"
    assert data["best"]["block_share_within_requirement"] == pytest.approx(1.0, abs=1e-12)
    assert data["best"]["mode"] == "parallel" and data["best"]["look"] == "same-side"
    # Each plan re-checked over the DEM carries its figures there, as `evaluate --json` gives them.
    project = fileformat.load(EXAMPLE)
    dem = project_dem(project, EXAMPLE)
    for plan in [data["best"]] + data["pareto"]:
        scenario = Scenario.create(**{k: plan[k] for k in FIELD_NAMES if k in plan})
        expected = scenario_terrain(dataclasses.replace(project, scenarios=[scenario]), 0, dem).figures
        assert plan["terrain"]["le90_m"] == pytest.approx(expected.le90_m, rel=1e-9)
        assert plan["terrain"]["share_shadow"] == pytest.approx(expected.share_shadow, abs=1e-12)
        assert plan["terrain"]["share_within_requirement"] == pytest.approx(plan["block_share_within_requirement"],
                                                                            abs=1e-12)


def test_the_best_after_the_overview_screen_is_a_full_resolution_brute_forces(jacksboro, monkeypatch):
    # SPEC §19: every ranked plan screened on an overview, the finalists checked at full resolution; the best
    # must be the one a check of every plan at full resolution finds (the cheapest that reaches the share
    # over the DEM, ties on the lower mean σz there).
    import planner_gui.search.terrain as terrain

    from planner_gui.terrain.evaluate import evaluate_terrain

    project, dem = jacksboro
    monkeypatch.setattr(terrain, "SCREEN_CELLS", 3_000)  # the Jacksboro block's 24,000 cells: a 1/2 overview
    for within in (1.0, 0.9):
        flat = search(project.scenarios[0], project.bid, SearchBounds(within=within))
        screened = over_terrain(flat, project.block, dem, project.bid.run_in_m, keep=1)
        assert screened.overview_factor == 2 and screened.screened == len(flat.plans) >= 20
        assert 1 <= screened.checked < len(flat.plans)  # the screen spared full checks
        passing = []
        for plan in flat.plans:
            try:
                figures = evaluate_terrain(plan.scenario, project.block, dem, project.bid.run_in_m).figures
            except PlanError:  # its swaths leave the DEM: left out by both
                continue
            if figures.share_within_requirement >= within - 1e-12:
                passing.append((plan.bid_total, figures.mean_sigma_z_m, plan.scenario))
        assert passing, within
        assert screened.best.scenario == min(passing, key=lambda item: item[:2])[2]
        assert screened.best.terrain.share_within_requirement >= within - 1e-12


def test_the_screens_overview_holds_at_least_screen_cells_of_the_block(jacksboro, monkeypatch):
    # The Jacksboro block's cells by hand: its polygon's area over the DEM's cell.  The screen takes the finest
    # overview that leaves at most 4 × SCREEN_CELLS of them (the one rule of `terrain.overview.overview_factor`),
    # so more than SCREEN_CELLS when it takes one.
    import planner_gui.search.terrain as terrain
    from planner_gui.terrain.grid import block_cells
    from planner_gui.terrain.overview import overview

    project, dem = jacksboro
    east, north = dem.cell_size_m()
    cells = project.block.frame.polygon_en.area / (east * north)
    assert 20_000 < cells < 30_000  # the docs' 24,000
    # k is the smallest with cells ≤ 4 SCREEN_CELLS k²: 1 down to cells / 4, 2 down to cells / 16, 3 to / 36.
    quarter, sixteenth, thirty_sixth = (math.ceil(cells / d) for d in (4, 16, 36))
    for screen_cells, expected in ((10_000, 1), (quarter, 1), (quarter - 1, 2), (3_000, 2), (sixteenth, 2),
                                   (sixteenth - 1, 3), (thirty_sixth, 3), (thirty_sixth - 1, 4)):
        monkeypatch.setattr(terrain, "SCREEN_CELLS", screen_cells)
        k = terrain.screen_factor(dem, project.block)
        assert k == expected, screen_cells
        if k > 1:  # counted on the overview itself: at least SCREEN_CELLS, about, as the ground is not flat
            held = block_cells(overview(dem, k), project.block)[0].size
            assert held == pytest.approx(cells / k**2, rel=0.05) and held > 0.95 * screen_cells


def test_an_overview_is_the_mean_of_its_cells_finite_heights():
    from planner_gui.terrain.overview import overview

    z = np.array([[1, 2, 3, 4, 5], [5, 6, np.nan, 8, 9], [9, 9, 9, 9, 9]], dtype=np.float32)
    coarse = overview(Dem(z, 100.0, 200.0, 10.0, 10.0, "EPSG:32616"), 2)
    # (1+2+5+6)/4, (3+4+8)/3, 5/1 (the padding is no height); (9+9)/2, (9+9)/2, 9.
    np.testing.assert_allclose(coarse.heights_m, [[3.5, 5.0, 7.0], [9.0, 9.0, 9.0]])
    assert (coarse.x0, coarse.y0, coarse.dx, coarse.dy) == (100.0, 200.0, 20.0, 20.0)


def test_optimise_says_how_many_plans_it_checked_over_the_dem():
    result = subprocess.run([sys.executable, "-m", "planner_gui", "optimise", str(EXAMPLE)], capture_output=True,
                            text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    # The Jacksboro block's 24,000 cells are fewer than an overview would be worth: every plan checked in full.
    line = next(line for line in result.stdout.splitlines() if line.startswith("over the DEM: "))
    assert line.endswith("checked at full resolution") and "screened" not in line


def test_progress_rises_through_the_screen_and_the_checks_to_one(jacksboro, monkeypatch):
    # Issue 24, item 8: with terrain the bar sat still for seconds; it now moves within each plan's evaluation
    # (the screen on the overview the first half, the checks the rest) and ends at 1 even when the checks stop
    # early at `keep` plans.
    import planner_gui.search.terrain as terrain

    project, dem = jacksboro
    monkeypatch.setattr(terrain, "SCREEN_CELLS", 3_000)  # a 1/2 overview, as above
    flat = search(project.scenarios[0], project.bid, SearchBounds(within=0.9))
    seen: list[float] = []
    screened = over_terrain(flat, project.block, dem, project.bid.run_in_m, progress=seen.append, keep=1)
    assert screened.overview_factor == 2 and screened.checked < len(flat.plans)
    assert seen[0] == 0.0 and seen[-1] == 1.0
    assert all(b >= a - 1e-12 for a, b in zip(seen, seen[1:]))
    screening = [f for f in seen if 0.0 < f < 0.5]
    # More reports than plans screened: the bar moves inside a plan's evaluation, not only between plans.
    assert len(set(screening)) > len(flat.plans)
    assert max(f for f in seen if f < 1.0) > 0.5  # the checks at full resolution reported too


def test_over_a_dem_too_large_to_hold_the_search_finds_the_held_dems_best(jacksboro, monkeypatch):
    # SPEC §19: a DEM beyond one read is screened on an overview GDAL reads under the plans' ground and its
    # finalists checked by windows; the best is the held DEM's, with the same figures.
    import planner_gui.search.terrain as terrain
    from planner_gui.terrain.source import DemFile

    project, dem = jacksboro
    tif = resources_dir() / "examples" / "terrain" / "jacksboro.tif"
    monkeypatch.setattr(terrain, "SCREEN_CELLS", 3_000)
    flat = search(project.scenarios[0], project.bid, SearchBounds(within=0.9))
    held = over_terrain(flat, project.block, dem, project.bid.run_in_m, keep=2)
    windowed = over_terrain(flat, project.block, DemFile(str(tif)), project.bid.run_in_m, keep=2)
    assert windowed.overview_factor == held.overview_factor == 2 and windowed.screened == held.screened
    assert windowed.best.scenario == held.best.scenario
    for name in ("share_within_requirement", "share_shadow", "share_layover"):
        assert getattr(windowed.best.terrain, name) == pytest.approx(getattr(held.best.terrain, name), abs=1e-12)
    assert windowed.best.terrain.le90_m == pytest.approx(held.best.terrain.le90_m, rel=1e-6)
