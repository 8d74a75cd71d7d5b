"""The equations against hand algebra and hand numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from paper_equations import equation_3, equation_3_parts, equation_11
from planner_gui.core.elevation_error import (
    ErrorBudget,
    equal_altitude_pairs,
    no_stereo_geometry,
    parallel_pair_variances,
    right_angle_variances,
    total_variance,
)
from planner_gui.core.evaluation import evaluate
from planner_gui.project.scenario import Scenario

REALISTIC = ErrorBudget(sigma_range_m=15.0, sigma_across_m=30.0, sigma_vertical_m=30.0,
                        sigma_ortho_rad=math.radians(0.1))


@pytest.mark.parametrize("g1,g2,h", [(9e3, 24e3, 12e3), (31e3, 46e3, 12e3), (12e3, 30.5e3, 6e3)])
def test_general_pair_at_one_altitude_is_equation_3(g1, g2, h):
    variances = parallel_pair_variances(np.array(g1), h, np.array(g2), h, REALISTIC)
    assert float(total_variance(variances)) == pytest.approx(equation_3(g1, g2, h, 15, 30, 30), rel=1e-12)


def test_figure4_near_edge_by_hand():
    # G2 = 9 km, G1 = 24 km, h = 12 km: R2 = 15 km, R1 = √(24² + 12²) km, S = 15 km.
    r1_sq, r2_sq = 24e3**2 + 12e3**2, 15e3**2
    range_part = (9e3**2 * r1_sq + 24e3**2 * r2_sq) / (12e3**2 * 15e3**2) * 15**2
    across_part = 2 * 9e3**2 * 24e3**2 / (12e3**2 * 15e3**2) * 30**2
    vertical_part = (9e3**2 + 24e3**2) / 15e3**2 * 30**2
    hand = math.sqrt(range_part + across_part + vertical_part)
    assert hand == pytest.approx(80.78, abs=0.01)  # the left end of Figure 4's realistic curve
    variances = parallel_pair_variances(np.array(9e3), 12e3, np.array(24e3), 12e3, REALISTIC)
    assert math.sqrt(float(total_variance(variances))) == pytest.approx(hand, rel=1e-12)


def test_right_angle_by_hand_at_x_equal_y_equal_h():
    # x = y = h = 12 km: σz² = (1/4h²)[4h²σR² + 2h⁴σψ² + 2h²σv² + 2h²σa²]
    #                       = σR² + h²σψ²/2 + σv²/2 + σa²/2
    h, psi = 12e3, math.radians(0.1)
    hand = math.sqrt(15**2 + h**2 * psi**2 / 2 + 30**2 / 2 + 30**2 / 2)
    # 225 + 144e6 × (1.7453e-3)² / 2 + 450 + 450 = 225 + 219.3 + 900 = 1344.3 m²
    assert hand == pytest.approx(36.665, abs=0.001)
    variances = right_angle_variances(np.array(h), np.array(h), h, REALISTIC)
    assert math.sqrt(float(total_variance(variances))) == pytest.approx(hand, rel=1e-12)


def test_right_angle_sources_are_the_four_terms_of_equation_11():
    x, y, h = 20e3, 35e3, 12e3
    v = right_angle_variances(np.array(x), np.array(y), h, REALISTIC)
    k = 1 / (4 * h * h)
    assert float(v["range"]) == pytest.approx(k * (x * x + y * y + 2 * h * h) * 15**2)
    assert float(v["orthogonality"]) == pytest.approx(k * 2 * x * x * y * y * math.radians(0.1) ** 2)
    assert float(v["vertical"]) == pytest.approx(k * 2 * h * h * 30**2)
    assert float(v["across"]) == pytest.approx(k * (x * x + y * y) * 30**2)


def test_right_angle_grid_matches_pointwise_equation_11():
    scenario = Scenario.create(mode="right-angle", spacing_m=37_000)
    evaluation = evaluate(scenario, 17)
    h = 12e3
    for i, j in [(0, 0), (3, 11), (16, 16), (16, 0)]:
        x, y = evaluation.x_m[j], evaluation.y_m[i]
        direct = equation_11(x, y, h, 15, math.radians(0.1), 30, 30)
        assert evaluation.sigma_z_m[i, j] == pytest.approx(direct, rel=1e-12)


def test_right_angle_mean_contributions_are_region_means():
    scenario = Scenario.create(mode="right-angle", spacing_m=20_000)
    evaluation = evaluate(scenario, 1024)  # above the 256-sample grid the means are taken on
    h, psi = 12e3, math.radians(0.1)
    axis = 9_000 + (np.arange(1024) + 0.5) * 20_000 / 1024
    x, y = np.meshgrid(axis, axis)
    # Each source alone in Eq. 11: σR√(x² + y² + 2h²)/2h, σa√(x² + y²)/2h, σv·h√2/2h, σψ√2·xy/2h.
    expected = {
        "range": 15 * np.sqrt(x * x + y * y + 2 * h * h) / (2 * h),
        "across": 30 * np.sqrt(x * x + y * y) / (2 * h),
        "vertical": np.full_like(x, 30 * math.sqrt(2) * h / (2 * h)),
        "orthogonality": psi * math.sqrt(2) * x * y / (2 * h),
    }
    for source, mean in evaluation.mean_contributions_m.items():
        assert mean == pytest.approx(float(np.mean(expected[source])), rel=1e-5)


def test_parallel_rays_have_no_stereo_geometry():
    assert bool(no_stereo_geometry(np.array(10e3), 6e3, np.array(20e3), 12e3))
    variances = parallel_pair_variances(np.array([10e3, 14e3]), 6e3, np.array([20e3, 24e3]), 12e3, REALISTIC)
    assert np.isnan(variances["range"][0]) and np.isfinite(variances["range"][1])


def _convergence_deg(g1, h1, g2, h2):
    """Angle between the rays from two lines to a point, from the depression angles."""
    return abs(math.degrees(math.atan2(h1, g1) - math.atan2(h2, g2)))


LOW_NEAR_HIGH_FAR = dict(altitude_m=6_000, altitude2_m=12_000, spacing_m=10_000, near_range_m=9_000)


def test_weakly_convergent_points_are_reported_not_divided_by():
    # Line 1 at 6 km, line 2 10 km farther at 12 km: the rays to G1 = 10 km coincide.
    scenario = Scenario.create(**LOW_NEAR_HIGH_FAR)
    evaluation = evaluate(scenario, 270)  # cell centres every 100 m from 9.05 km
    weak = [_convergence_deg(g, 6e3, g + 10e3, 12e3) < 1.0 for g in evaluation.x_m]
    assert 0 < sum(weak) < 270
    assert np.array_equal(np.isnan(evaluation.sigma_z_m), np.array(weak))
    assert evaluation.no_geometry_points == sum(weak)
    assert evaluation.no_geometry_share == pytest.approx(sum(weak) / 270)
    finite = evaluation.sigma_z_m[~np.array(weak)]
    assert evaluation.mean_sigma_z_m == pytest.approx(float(np.mean(finite)))
    assert evaluation.max_sigma_z_m >= float(np.max(finite))
    assert evaluation.share_within_requirement == pytest.approx(np.count_nonzero(finite <= 100) / 270)


def test_region_mean_does_not_depend_on_the_sampling_near_a_singular_point():
    scenario = Scenario.create(**LOW_NEAR_HIGH_FAR)
    means = [evaluate(scenario, n).mean_sigma_z_m for n in (256, 512, 1024, 4096)]
    assert max(means) / min(means) < 1.03


def test_opposite_side_region_and_spacing():
    scenario = Scenario.create(look="opposite-side", spacing_m=50_000)
    evaluation = evaluate(scenario, 10)
    # Region: G1 ∈ [max(9, 50 − 9 − 37), min(46, 50 − 9)] km = [9, 41] km.
    assert evaluation.x_m[0] == pytest.approx(9_000 + 1_600)
    assert evaluation.x_m[-1] == pytest.approx(41_000 - 1_600)
    g1 = evaluation.x_m[4]
    expected = equation_3(g1, g1 - 50_000, 12e3, 15, 30, 30)
    assert evaluation.sigma_z_m[4] == pytest.approx(math.sqrt(expected), rel=1e-12)


def test_pairs_sharing_their_near_path_are_eq3_each_at_every_height():
    # One near path, three farther ones, a height per point (a DEM under lines at one altitude).

    g1 = np.array([1500.0, 2600.0, 4100.0])
    h = np.array([3900.0, 3550.0, 4210.0])
    partners = [g1 + 2000.0, g1 + 4000.0, g1 - 6000.0]
    budget = ErrorBudget(3.0, 5.0, 4.0)
    for g2, variances in zip(partners, equal_altitude_pairs(g1, h, partners, budget)):
        for k in range(g1.size):
            expected = equation_3_parts(g1[k], g2[k], h[k], 3.0, 5.0, 4.0)
            for source, value in expected.items():
                assert variances[source][k] == pytest.approx(value, rel=1e-12)
