"""Terrain by windows (SPEC §19): the windowed σz and masks are the whole grid's, cell for cell, and the figures
summed over the windows are the whole grid's figures.

The whole-grid route (`evaluate_terrain` without a window) is the reference: it is itself checked against the
paper's equations and hand-drawn rays in test_evaluate.py.  The DEMs are rough (random hills), so shadow and
layover fall across many windows' edges.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner_gui.core.plan_error import PlanError
from planner_gui.geo.located import make_block
from planner_gui.project.scenario import Scenario
from planner_gui.terrain.dem import Dem
from planner_gui.terrain.evaluate import OUTSIDE, SHADOW, LAYOVER, TerrainCancelled, evaluate_terrain
from rough_terrain import CRS, RING, SAME_SIDE, rough_dem

from planner_gui.terrain.windows import (ArraySink, FigureSums, WindowPart, evaluate_by_windows, plan_windows,
                                         run_windows)

def whole_and_windowed(scenario, block, dem, side_nodes):
    whole = evaluate_terrain(scenario, block, dem)
    sink = ArraySink()
    windowed = evaluate_by_windows(scenario, block, dem, sink=sink, side_nodes=side_nodes)
    plan = windowed.plan
    # The canvas's corner on the whole DEM's grid.
    row0 = round((dem.y0 - plan.reference.y0) / dem.dy) + plan.canvas[0]
    col0 = round((plan.reference.x0 - dem.x0) / dem.dx) + plan.canvas[1]
    rows, cols = plan.canvas[2], plan.canvas[3]
    mask = np.full((rows, cols), OUTSIDE, dtype=np.uint8)
    sigma = np.full((rows, cols), np.nan, dtype=np.float32)
    r0, c0 = max(row0, 0), max(col0, 0)
    r1, c1 = min(row0 + rows, dem.shape[0]), min(col0 + cols, dem.shape[1])
    mask[r0 - row0:r1 - row0, c0 - col0:c1 - col0] = whole.mask[r0:r1, c0:c1]
    sigma[r0 - row0:r1 - row0, c0 - col0:c1 - col0] = whole.sigma_z_m[r0:r1, c0:c1]
    assert np.count_nonzero(mask != OUTSIDE) == np.count_nonzero(whole.mask != OUTSIDE)  # the canvas holds all
    return whole, windowed, (sigma, mask), sink


@pytest.mark.parametrize("mode, heading", [
    (dict(), 0.0), (dict(), 33.0), (dict(look="opposite-side", spacing_m=9000.0), 0.0),
    (dict(mode="right-angle", spacing_m=4000.0, sigma_ortho_deg=0.1), 20.0),
    (dict(combination="paper", coverage=3, spacing_m=1500.0), 0.0)])
def test_windowed_sigma_and_masks_are_the_whole_grids_cell_for_cell(mode, heading):
    scenario = Scenario.create(**{**SAME_SIDE, **mode})
    block = make_block(RING, heading_deg=heading, crs=CRS)
    whole, windowed, (sigma, mask), sink = whole_and_windowed(scenario, block, rough_dem(), side_nodes=23)
    assert windowed.windows >= 9  # the block (about 6 × 7 km) in windows of 23 cells of 60 m
    codes = set(np.unique(mask)) - {OUTSIDE}
    assert {SHADOW, LAYOVER} <= codes | {c & 3 for c in codes}  # the rough DEM does shadow and lay over
    np.testing.assert_array_equal(sink.mask, mask)
    # The same float32 σz: the same cells, lines and heights in the same formulas.
    np.testing.assert_array_equal(np.isnan(sink.sigma_z_m), np.isnan(sigma))
    np.testing.assert_allclose(sink.sigma_z_m, sigma, rtol=1e-6, equal_nan=True)
    w, f = whole.figures, windowed.figures
    assert f.cells == w.cells
    for name in ("share_within_requirement", "share_shadow", "share_layover", "share_no_stereo"):
        assert getattr(f, name) == pytest.approx(getattr(w, name), abs=1e-12), name
    # The whole grid's figures come from σz in float64, the windows' from the float32 grids they write.
    assert f.mean_sigma_z_m == pytest.approx(w.mean_sigma_z_m, rel=2e-7)
    assert f.le90_m == pytest.approx(w.le90_m, rel=2e-7)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(side=st.integers(min_value=7, max_value=140), seed=st.integers(min_value=0, max_value=50),
       heading=st.floats(min_value=0.0, max_value=179.0))
def test_any_window_size_gives_the_whole_grid(side, seed, heading):
    scenario = Scenario.create(**SAME_SIDE)
    block = make_block(RING, heading_deg=heading, crs=CRS)
    whole, windowed, (sigma, mask), sink = whole_and_windowed(scenario, block, rough_dem(seed), side)
    np.testing.assert_array_equal(sink.mask, mask)
    np.testing.assert_allclose(sink.sigma_z_m, sigma, rtol=1e-6, equal_nan=True)
    # The RMSEz summed over the windows is the whole grid's (float32 σz in the windows, float64 whole).
    assert windowed.figures.rmse_z_m == pytest.approx(whole.figures.rmse_z_m, rel=2e-7)


def test_windows_on_a_dem_in_degrees_weigh_cells_by_their_ground():
    scenario = Scenario.create(**SAME_SIDE)
    block = make_block(RING, heading_deg=10.0, crs=CRS)
    cell = 0.0006
    west, east, south, north = -84.42, -84.10, 36.45, 36.71
    rows, cols = round((north - south) / cell), round((east - west) / cell)
    rng = np.random.default_rng(3)
    z = np.kron(rng.uniform(0, 800, size=(rows // 6 + 1, cols // 6 + 1)), np.ones((6, 6)))[:rows, :cols]
    dem = Dem(z.astype(np.float32), west, north, cell, cell, "EPSG:4326")
    whole = evaluate_terrain(scenario, block, dem)
    windowed = evaluate_by_windows(scenario, block, dem, side_nodes=30)
    w, f = whole.figures, windowed.figures
    assert f.cells == w.cells and windowed.windows > 4
    for name in ("share_within_requirement", "share_shadow", "share_layover", "share_no_stereo"):
        assert getattr(f, name) == pytest.approx(getattr(w, name), abs=1e-9), name
    assert f.mean_sigma_z_m == pytest.approx(w.mean_sigma_z_m, rel=1e-7)
    assert f.le90_m == pytest.approx(w.le90_m, rel=1e-7)
    # RMSEz: √(Σ cos φ σz² / Σ cos φ) over the visible cells, by hand from the whole grid.
    rows, _cols = np.nonzero(whole.mask == 0)
    sigma = whole.sigma_z_m[whole.mask == 0].astype(np.float64)
    weight = np.cos(np.radians(north - (rows + 0.5) * cell))
    by_hand = math.sqrt(float(np.sum(weight * sigma**2) / np.sum(weight)))
    assert f.rmse_z_m == pytest.approx(by_hand, rel=1e-7) and w.rmse_z_m == pytest.approx(by_hand, rel=1e-7)
    assert abs(by_hand - math.sqrt(float(np.mean(sigma**2)))) > 1e-9 * by_hand  # the weights count


def test_the_histogram_le90_past_the_exact_values_is_within_its_bins(monkeypatch):
    # LE90 of a mixture of normals worked out here: 60 % of cells at σ = 2 m, 40 % at 5 m; e solves
    # 0.6·erf(e/(2√2)) + 0.4·erf(e/(5√2)) = 0.9 (bisection).
    import planner_gui.terrain.windows as windows

    monkeypatch.setattr(windows, "EXACT_VALUES", 10)
    sums = FigureSums(required_m=3.0, geographic=False)
    for index, (value, count) in enumerate([(2.0, 600), (5.0, 400)]):
        mask = np.zeros((1, count), dtype=np.uint8)
        sums.add(WindowPart(index, 0.0, 0.0, np.full((1, count), value, np.float32), mask), 1.0)
    lo, hi = 0.0, 50.0
    for _ in range(200):
        mid = (lo + hi) / 2
        if 0.6 * math.erf(mid / (2 * math.sqrt(2))) + 0.4 * math.erf(mid / (5 * math.sqrt(2))) < 0.9:
            lo = mid
        else:
            hi = mid
    figures = sums.figures()
    assert figures.le90_m == pytest.approx(lo, rel=2e-5)
    assert figures.mean_sigma_z_m == pytest.approx(0.6 * 2 + 0.4 * 5)
    assert figures.rmse_z_m == pytest.approx(math.sqrt(0.6 * 2**2 + 0.4 * 5**2))  # √12.4: not the mean, 3.2
    assert figures.share_within_requirement == pytest.approx(0.6)


def test_windows_without_a_visible_cell_have_no_rmsez():
    sums = FigureSums(required_m=3.0, geographic=False)
    mask = np.array([[4, 1, 2, OUTSIDE]], dtype=np.uint8)  # no stereo, shadow, layover, outside
    sums.add(WindowPart(0, 0.0, 0.0, np.full((1, 4), np.nan, np.float32), mask), 1.0)
    figures = sums.figures()
    assert figures.cells == 3 and math.isnan(figures.rmse_z_m) and math.isnan(figures.mean_sigma_z_m)
    assert figures.to_json()["rmse_z_m"] is None


def test_cancel_between_and_inside_windows_stops():
    scenario = Scenario.create(**SAME_SIDE)
    block = make_block(RING, heading_deg=0.0, crs=CRS)
    plan = plan_windows(scenario, block, rough_dem(), side_nodes=40)
    calls = []

    def cancel_after_a_while():
        calls.append(1)
        return len(calls) > 5

    with pytest.raises(TerrainCancelled):
        list(run_windows(plan.jobs, None, cancel_after_a_while))


def test_a_window_the_dem_does_not_cover_is_one_message_naming_the_file():
    scenario = Scenario.create(**SAME_SIDE)
    block = make_block(RING, heading_deg=0.0, crs=CRS)
    dem = rough_dem(margin=500.0)  # under the block, not under the swaths 2–7 km beyond it
    dem = Dem(dem.heights_m, dem.x0, dem.y0, dem.dx, dem.dy, dem.crs, "small.tif")
    with pytest.raises(PlanError, match="small.tif: the DEM does not cover the block and the lines' swaths"):
        evaluate_by_windows(scenario, block, dem, side_nodes=40)
