"""The what-if sweep against the scenario built, evaluated and costed point by point here."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner_gui.core.cost import bid_cost
from planner_gui.core.evaluation import evaluate
from planner_gui.core.plan_error import PlanError
from planner_gui.geo.layout import located_plan
from planner_gui.geo.located import make_block
from planner_gui.project import fileformat
from planner_gui.resources import example_project_path
from planner_gui.search.sweep import SweepCancelled, axis_values, default_range, sweep, sweep_fields

RING = [(-122.61, 47.02), (-122.10, 47.02), (-122.10, 47.35), (-122.40, 47.45), (-122.61, 47.35)]


@pytest.fixture(scope="module")
def example():
    return fileformat.load(example_project_path())


def _by_hand(base, bid, x_field, xs, y_field, ys, block=None):
    shape = (len(ys), len(xs))
    share, sigma, total = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
    refused = 0
    for row, y in enumerate(ys):
        for column, x in enumerate(xs):
            try:
                scenario = base.with_changes(**{x_field: x, y_field: y})
            except PlanError:
                refused += 1
                continue
            evaluation = evaluate(scenario)
            sigma[row, column] = evaluation.mean_sigma_z_m
            if block is None:
                share[row, column] = evaluation.block.share_within_requirement
                total[row, column] = bid_cost(scenario, bid).total
            else:
                plan = located_plan(scenario, block, bid.run_in_m)
                share[row, column] = plan.share_within_requirement
                total[row, column] = bid_cost(scenario, bid, totals=(plan.line_count, plan.line_km),
                                              area_km2=block.frame.area_km2).total
    return share, sigma, total, refused


def test_altitude_by_spacing_matches_the_scenarios_one_by_one(example):
    base = example.scenarios[2]  # normal stereo at 12 km, spacing 18.5 km, 100 m required
    xs = np.array([6_000.0, 12_000.0, 18_500.0, 30_000.0, 36_000.0, 40_000.0])  # 40 km: (n − 1)·d ≥ W
    ys = np.array([4_000.0, 8_000.0, 12_000.0, 16_000.0])
    result = sweep(base, example.bid, "spacing_m", xs, "altitude_m", ys)
    share, sigma, total, refused = _by_hand(base, example.bid, "spacing_m", xs, "altitude_m", ys)
    assert result.mean_sigma_z_m.shape == (4, 6)
    np.testing.assert_allclose(result.share_within_requirement, share, rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.mean_sigma_z_m, sigma, rtol=1e-12)
    np.testing.assert_allclose(result.bid_total, total, rtol=1e-12)
    assert refused == 4 and np.isnan(result.bid_total[:, -1]).all()
    assert result.invalid_count == 4
    (reason, count), = result.invalid.items()
    assert count == 4 and reason.startswith("spacing_m:")
    # The base scenario's own point is the table's figures.
    summary_total = bid_cost(base, example.bid).total
    assert result.bid_total[2, 2] == pytest.approx(summary_total, rel=1e-12)
    assert result.mean_sigma_z_m[2, 2] == pytest.approx(evaluate(base).mean_sigma_z_m, rel=1e-12)


def test_a_right_angle_scenario_and_the_requirement_as_an_axis(example):
    base = example.scenarios[22]  # right angle, 12 km
    assert "coverage" not in sweep_fields(base)
    xs = np.array([50.0, 80.0, 100.0, 150.0])
    ys = np.array([9_000.0, 12_000.0, 15_000.0])
    result = sweep(base, example.bid, "required_sigma_z_m", xs, "altitude_m", ys)
    share, sigma, total, refused = _by_hand(base, example.bid, "required_sigma_z_m", xs, "altitude_m", ys)
    assert refused == 0 and result.invalid == {}
    np.testing.assert_allclose(result.share_within_requirement, share, atol=1e-12)
    np.testing.assert_allclose(result.mean_sigma_z_m, sigma, rtol=1e-12)
    np.testing.assert_allclose(result.bid_total, total, rtol=1e-12)
    # A looser requirement never shrinks the share.
    assert np.all(np.diff(result.share_within_requirement, axis=1) >= 0)


def test_over_a_located_block_the_shares_and_bid_are_the_polygons(example):
    block = make_block(RING)
    base = example.scenarios[2]
    xs = np.array([12_000.0, 18_500.0, 25_000.0])
    ys = np.array([9_000.0, 12_000.0])
    result = sweep(base, example.bid, "spacing_m", xs, "altitude_m", ys, block)
    share, sigma, total, _ = _by_hand(base, example.bid, "spacing_m", xs, "altitude_m", ys, block)
    np.testing.assert_allclose(result.share_within_requirement, share, atol=1e-12)
    np.testing.assert_allclose(result.mean_sigma_z_m, sigma, rtol=1e-12)
    np.testing.assert_allclose(result.bid_total, total, rtol=1e-12)
    unlocated = sweep(base, example.bid, "spacing_m", xs, "altitude_m", ys)
    assert not np.allclose(unlocated.bid_total, result.bid_total)


def test_progress_reaches_one_and_cancel_stops(example):
    base = example.scenarios[0]
    seen: list[float] = []
    sweep(base, example.bid, "spacing_m", [10_000.0, 15_000.0], "altitude_m", [6_000.0, 9_000.0, 12_000.0],
          progress=seen.append)
    assert seen == pytest.approx([1 / 3, 2 / 3, 1.0])
    with pytest.raises(SweepCancelled):
        sweep(base, example.bid, "spacing_m", [10_000.0], "altitude_m", [6_000.0], cancelled=lambda: True)


@pytest.mark.parametrize(("x_field", "y_field", "words"), [
    ("spacing_m", "spacing_m", "must differ"),
    ("name", "altitude_m", "cannot be swept"),
    ("sigma_ortho_deg", "altitude_m", "cannot be swept"),  # a parallel scenario has no orthogonality error
])
def test_bad_axes_are_refused_in_words(example, x_field, y_field, words):
    with pytest.raises(PlanError, match=words):
        sweep(example.scenarios[0], example.bid, x_field, [1.0, 2.0], y_field, [3.0, 4.0])


def test_axis_values_are_even_and_whole_for_a_count():
    np.testing.assert_allclose(axis_values("altitude_m", 3_000, 15_000, 5), [3_000, 6_000, 9_000, 12_000, 15_000])
    assert axis_values("coverage", 2, 6, 9).tolist() == [2, 3, 4, 5, 6]
    with pytest.raises(PlanError, match="from 2 to"):
        axis_values("altitude_m", 0, 1, 1)
    with pytest.raises(PlanError, match="finite"):
        axis_values("altitude_m", 0, math.inf, 5)


def test_default_ranges_start_around_the_scenario(example):
    base = example.scenarios[2]  # 12 km, spacing 18.5 km, coverage 2
    assert default_range(base, "altitude_m") == (6_000.0, 18_000.0)
    assert default_range(base, "spacing_m") == (9_250.0, 27_750.0)
    assert default_range(base, "coverage") == (2.0, 6.0)
    stacked = example.scenarios[26]  # spacing 0: two altitudes over one track
    assert stacked.spacing_m == 0.0 and default_range(stacked, "spacing_m") == (0.0, stacked.swath_m)
    low = base.with_changes(altitude_m=15.0)
    assert default_range(low, "altitude_m")[0] == 10.0  # never below the terrain + 10 m
