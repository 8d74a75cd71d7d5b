"""Accuracy standards and the bid cost against hand calculations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from paper_equations import equation_3, equation_11

from planner_gui.core.cost import BidInputs, bid_cost, block_plan, relative_cost
from planner_gui.core.evaluation import evaluate
from planner_gui.core.standards import (
    Z90,
    Z95,
    erf,
    linear_error_of_region,
    sigma_from_contour_interval,
    sigma_from_le90,
    sigma_from_le95,
    sigma_from_requirement,
)
from planner_gui.project.scenario import Scenario


def test_quantiles_are_the_normal_distributions():
    assert math.erf(Z90 / math.sqrt(2)) == pytest.approx(0.90, abs=1e-12)
    assert math.erf(Z95 / math.sqrt(2)) == pytest.approx(0.95, abs=1e-12)


def test_erf_matches_the_standard_library():
    xs = np.linspace(-4, 4, 81)
    np.testing.assert_allclose(erf(xs), [math.erf(x) for x in xs], atol=2e-7)


def test_requirement_conversions():
    # NMAS: a 50 m contour interval needs 90 % within 25 m, σ = 25 / 1.6449 = 15.2 m.
    assert sigma_from_contour_interval(50.0) == pytest.approx(15.198, abs=1e-3)
    assert sigma_from_le90(164.49) == pytest.approx(100.0, rel=1e-4)
    assert sigma_from_le95(196.0) == pytest.approx(100.0, rel=1e-3)
    assert sigma_from_requirement("rmse", 42.0) == 42.0
    assert sigma_from_requirement("contour-interval", 50.0) == pytest.approx(15.198, abs=1e-3)
    assert sigma_from_requirement("le90", 164.49) == pytest.approx(100.0, rel=1e-4)


def test_linear_error_of_a_constant_field_is_z_sigma():
    assert linear_error_of_region(np.full(100, 10.0), 0.90) == pytest.approx(10 * Z90, rel=1e-6)
    assert linear_error_of_region(np.full((7, 7), 3.0), 0.95) == pytest.approx(3 * Z95, rel=1e-6)


def test_points_with_zero_sigma_are_always_inside():
    # Half the points exact: the others must hold 80 % of their errors for LE90 of all.
    sigma = np.array([0.0, 0.0, 10.0, 10.0])
    expected = 10 * math.sqrt(2) * _erfinv(0.8)
    assert linear_error_of_region(sigma, 0.90) == pytest.approx(expected, rel=1e-6)


def _mixture_quantile(sigmas, weights, p: float) -> float:
    """The e with Σ wᵢ·erf(e/(σᵢ√2)) / Σ wᵢ = p, by bisection with math.erf."""
    lo, hi = 0.0, 10.0 * max(sigmas)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        share = sum(w * math.erf(mid / (s * math.sqrt(2))) for s, w in zip(sigmas, weights)) / sum(weights)
        lo, hi = (mid, hi) if share < p else (lo, mid)
    return 0.5 * (lo + hi)


def test_weighted_linear_error_is_the_weighted_mixture():
    # Cells in degrees stand for areas ∝ cos φ: a weight of 3 counts as three equal points.
    sigma = np.array([2.0, 5.0, 9.0])
    weights = np.array([3.0, 1.0, 0.5])
    expected = _mixture_quantile([2.0, 5.0, 9.0], [3.0, 1.0, 0.5], 0.90)
    assert linear_error_of_region(sigma, 0.90, weights) == pytest.approx(expected, rel=2e-6)  # A&S 7.1.26: |Δerf| < 1.5e-7
    repeated = np.array([2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 5.0, 5.0, 9.0])
    assert linear_error_of_region(sigma, 0.90, 2 * weights) == pytest.approx(
        linear_error_of_region(repeated, 0.90), rel=1e-9)


def test_linear_error_of_a_million_points_in_two_groups_is_their_mixture():
    rng = np.random.default_rng(11)
    sigma = np.where(rng.random(1_000_000) < 0.3, 4.0, 12.0)
    weights = np.where(sigma == 4.0, 2.0, 1.0)
    share_small = float(np.mean(sigma == 4.0))
    expected = _mixture_quantile([4.0, 12.0], [share_small, 1.0 - share_small], 0.90)
    assert linear_error_of_region(sigma, 0.90) == pytest.approx(expected, rel=2e-6)  # A&S 7.1.26: |Δerf| < 1.5e-7
    weighted = _mixture_quantile([4.0, 12.0], [2.0 * share_small, 1.0 - share_small], 0.90)
    assert linear_error_of_region(sigma, 0.90, weights) == pytest.approx(weighted, rel=2e-6)


def test_linear_error_of_a_million_spread_sigmas_is_the_integral_over_their_spread():
    # Above 32 768 points σ is grouped in fine bins; the answer must be the mixture's, here σ spread evenly
    # over [5, 15] m: P(|e| < L) = (1/10) ∫ erf(L / (σ√2)) dσ, by Simpson's rule with math.erf.
    sigma = np.linspace(5.0, 15.0, 1_000_000)
    nodes = np.linspace(5.0, 15.0, 2001)
    simpson = np.ones(2001)
    simpson[1:-1:2], simpson[2:-1:2] = 4.0, 2.0

    def share(radius: float) -> float:
        values = [math.erf(radius / (s * math.sqrt(2))) for s in nodes]
        return float(np.dot(simpson, values)) * (nodes[1] - nodes[0]) / 3.0 / 10.0

    lo, hi = 0.0, 100.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if share(mid) < 0.90 else (lo, mid)
    assert linear_error_of_region(sigma, 0.90) == pytest.approx(0.5 * (lo + hi), rel=2e-6)


def _erfinv(p: float) -> float:
    lo, hi = 0.0, 6.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if math.erf(mid) < p else (lo, mid)
    return 0.5 * (lo + hi)


def test_linear_error_of_a_varying_field_matches_sampling_the_errors():
    sigma = np.linspace(20.0, 200.0, 50)
    rng = np.random.default_rng(3)
    errors = rng.normal(0.0, 1.0, (4000, sigma.size)) * sigma
    sampled = float(np.quantile(np.abs(errors), 0.90))
    assert linear_error_of_region(sigma, 0.90) == pytest.approx(sampled, rel=0.01)


def test_share_within_requirement_counts_area():
    scenario = Scenario.create(required_sigma_z_m=200.0)  # Figure 4 realistic
    evaluation = evaluate(scenario, 2000)
    centres = [9_000 + (i + 0.5) * 11 for i in range(2000)]  # 22 km in 2000 cells
    expected = sum(math.sqrt(equation_3(g, g + 15_000, 12e3, 15, 30, 30)) <= 200.0 for g in centres) / 2000
    assert evaluation.share_within_requirement == pytest.approx(expected)
    assert 0.3 < evaluation.share_within_requirement < 0.7


GEMS_BID = BidInputs(block_length_m=100_000, block_width_m=60_000, run_in_m=10_000, ground_speed_kmh=650,
                     turn_time_min=6, transit_time_h=4, hourly_rate=6_000, mobilisation=40_000,
                     reduction_rate_per_km2=10, contingency_pct=10)


def test_bid_of_normal_stereo_by_hand():
    cost = bid_cost(Scenario.create(), GEMS_BID)
    # ⌈60/15⌉ + 1 = 5 lines of 100 km + 10 km run-in: 550 line-km.
    assert cost.lines == 5
    assert cost.line_km == pytest.approx(550.0)
    hours = 550 / 650 + 5 * 6 / 60 + 4
    assert cost.flight_hours == pytest.approx(hours)
    assert cost.collection == pytest.approx(hours * 6_000 + 40_000)
    # 6000 km² × one stereo model × 10 per km².
    assert cost.reduction == pytest.approx(60_000.0)
    assert cost.contingency == pytest.approx(0.1 * (hours * 6_000 + 40_000 + 60_000))
    assert cost.total == pytest.approx(1.1 * (hours * 6_000 + 40_000 + 60_000))


def test_bid_of_redundant_and_right_angle_lines_by_hand():
    four = bid_cost(Scenario.create(coverage=4, spacing_m=9_250), GEMS_BID)
    assert four.lines == math.ceil(60_000 / 9_250) + 3 == 10
    assert four.reduction == pytest.approx(10 * 6_000 * 4 / 2)  # all 4 images: 2 models a km²
    best = bid_cost(Scenario.create(coverage=4, spacing_m=9_250, reduction="best-pair"), GEMS_BID)
    assert best.reduction == pytest.approx(60_000.0)
    right = Scenario.create(mode="right-angle", spacing_m=37_000)
    lines = block_plan(right, GEMS_BID).lines
    # ⌈60/37⌉ + 1 = 3 lines of 100 km and ⌈100/37⌉ + 1 = 4 lines of 60 km.
    assert [(line.set, line.length_m) for line in lines] == [("A", 100_000)] * 3 + [("B", 60_000)] * 4
    assert bid_cost(right, GEMS_BID).line_km == pytest.approx(3 * 110 + 4 * 70)


def test_opposite_side_and_stacked_lines_come_in_pairs_per_strip():
    opposite = Scenario.create(look="opposite-side", spacing_m=55_000)  # region 9–46 km, 37 km wide
    assert block_plan(opposite, GEMS_BID).line_count == 2 * math.ceil(60 / 37)
    stacked = Scenario.create(altitude2_m=6_000, spacing_m=0)
    assert block_plan(stacked, GEMS_BID).line_count == 4
    assert relative_cost(opposite).collection == pytest.approx(37 / (2 * 37))


def _mixture_quantile_by_bisection(sigma: np.ndarray, probability: float) -> float:
    """The region's linear error over every sample, with the standard library's erf."""
    sigma = sigma.ravel()
    lo, hi = 0.0, 10.0 * float(sigma.max())
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        share = sum(math.erf(mid / (s * math.sqrt(2))) for s in sigma) / sigma.size
        lo, hi = (mid, hi) if share < probability else (lo, mid)
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("resolution", [64, 97, 256])
def test_right_angle_le90_matches_the_full_grid(resolution):
    scenario = Scenario.create(mode="right-angle", spacing_m=37_000)
    evaluation = evaluate(scenario, resolution)
    full = _mixture_quantile_by_bisection(evaluate(scenario, 100).sigma_z_m, 0.90)
    # 100² samples of a smooth field resolve the quantile far below the 0.3 % allowed.
    assert evaluation.le90_m == pytest.approx(full, rel=0.003)


def test_right_angle_share_and_extremes_by_brute_force():
    scenario = Scenario.create(mode="right-angle", spacing_m=30_000, near_range_m=2_000, required_sigma_z_m=60)
    evaluation = evaluate(scenario, 40)

    def eq11(x, y):
        return equation_11(x, y, 12e3, 15, math.radians(0.1), 30, 30)

    centres = [2_000 + (i + 0.5) * 750 for i in range(40)]
    values = [eq11(x, y) for y in centres for x in centres]
    assert evaluation.share_within_requirement == pytest.approx(sum(v <= 60 for v in values) / 1600)
    assert 0.1 < evaluation.share_within_requirement < 0.9
    # The extremes are the region's corners (2 km and 32 km), beyond the outermost cell centres.
    assert evaluation.min_sigma_z_m == pytest.approx(eq11(2_000, 2_000))
    assert evaluation.max_sigma_z_m == pytest.approx(eq11(32_000, 32_000))
    assert evaluation.max_sigma_z_m > max(values)


def test_parallel_extremes_include_the_region_edges():
    evaluation = evaluate(Scenario.create(), 8)  # Figure 4: 9–31 km
    assert evaluation.max_sigma_z_m == pytest.approx(395.7, abs=0.1)  # σz at G = 31 km
    assert evaluation.min_sigma_z_m == pytest.approx(80.78, abs=0.01)  # at G = 9 km (hand, above)
