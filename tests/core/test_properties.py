"""Properties the error model must have for any valid scenario (Hypothesis)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from planner_gui.core.elevation_error import ErrorBudget, SOURCES, parallel_pair_variances, total_variance
from planner_gui.core.evaluation import evaluate, parallel_variances
from planner_gui.core.plan_error import PlanError
from planner_gui.project.scenario import Scenario

sigmas = st.floats(0.5, 100.0)
heights = st.floats(1_000.0, 20_000.0)


@st.composite
def same_side_scenarios(draw, coverage=None):
    n = draw(st.integers(2, 6)) if coverage is None else coverage
    swath = draw(st.floats(10_000.0, 60_000.0))
    spacing = draw(st.floats(0.05, 0.95)) * swath / (n - 1)
    return Scenario.create(
        altitude_m=draw(heights), near_range_m=draw(st.floats(0.0, 30_000.0)), swath_m=swath,
        spacing_m=spacing, coverage=n, reduction=draw(st.sampled_from(["all", "best-pair"])),
        sigma_range_m=draw(sigmas), sigma_across_m=draw(sigmas), sigma_vertical_m=draw(sigmas),
    )


@st.composite
def any_scenarios(draw):
    kind = draw(st.sampled_from(["same", "opposite", "two-alt", "right"]))
    if kind == "same":
        return draw(same_side_scenarios())
    base = dict(altitude_m=draw(heights), near_range_m=draw(st.floats(1_000.0, 20_000.0)),
                swath_m=draw(st.floats(10_000.0, 50_000.0)), sigma_range_m=draw(sigmas),
                sigma_across_m=draw(sigmas), sigma_vertical_m=draw(sigmas))
    if kind == "opposite":
        lo, hi = 2 * base["near_range_m"], 2 * (base["near_range_m"] + base["swath_m"])
        return Scenario.create(look="opposite-side", spacing_m=lo + draw(st.floats(0.05, 0.95)) * (hi - lo), **base)
    if kind == "two-alt":
        spacing = draw(st.one_of(st.just(0.0), st.floats(0.01, 0.9))) * base["swath_m"]
        return Scenario.create(altitude2_m=base["altitude_m"] * draw(st.floats(0.3, 0.8)),
                               spacing_m=spacing, **base)
    return Scenario.create(mode="right-angle", spacing_m=draw(st.floats(0.1, 1.0)) * base["swath_m"],
                           sigma_ortho_deg=draw(st.floats(0.0, 0.5)), **base)


@settings(max_examples=60, deadline=None)
@given(any_scenarios(), st.floats(0.1, 10.0))
def test_sigma_z_scales_linearly_with_the_whole_error_budget(scenario, factor):
    changes = dict(
        sigma_range_m=scenario.sigma_range_m * factor,
        sigma_across_m=scenario.sigma_across_m * factor,
        sigma_vertical_m=scenario.sigma_vertical_m * factor,
    )
    if scenario.viewing_mode.applies("sigma_ortho_deg"):  # right angle only
        changes["sigma_ortho_deg"] = min(45.0, scenario.sigma_ortho_deg * factor)
        assume(changes["sigma_ortho_deg"] == pytest.approx(scenario.sigma_ortho_deg * factor))
    scaled = scenario.with_changes(**changes)
    base, big = evaluate(scenario, 16).sigma_z_m, evaluate(scaled, 16).sigma_z_m
    finite = np.isfinite(base)
    np.testing.assert_allclose(big[finite], factor * base[finite], rtol=1e-9)


@settings(max_examples=60, deadline=None)
@given(any_scenarios())
def test_contributions_add_in_quadrature_to_the_total(scenario):
    evaluation = evaluate(scenario, 12)
    grids = evaluation.contribution_grids()
    quadrature = np.sqrt(sum(grids[s] ** 2 for s in SOURCES))
    finite = np.isfinite(evaluation.sigma_z_m)
    np.testing.assert_allclose(quadrature[finite], evaluation.sigma_z_m[finite], rtol=1e-9)


@settings(max_examples=60, deadline=None)
@given(same_side_scenarios(), st.floats(0.0, 1.0))
def test_adding_a_redundant_line_never_makes_all_data_worse(scenario, where):
    scenario = scenario.with_changes(reduction="all")
    more = scenario.coverage + 1
    assume((more - 1) * scenario.spacing_m < scenario.swath_m and more <= 20)
    wider = scenario.with_changes(coverage=more)
    # A point seen by all n + 1 lines is seen by the first n too.
    region_width = scenario.swath_m - (more - 1) * scenario.spacing_m
    g = np.array([scenario.near_range_m + where * region_width])
    # No stereo geometry (NaN) is no information: an infinite variance.
    before = np.nan_to_num(total_variance(parallel_variances(scenario, g)), nan=np.inf)
    after = np.nan_to_num(total_variance(parallel_variances(wider, g)), nan=np.inf)
    assert float(after[0]) <= float(before[0]) * (1 + 1e-12)


@settings(max_examples=100, deadline=None)
@given(st.floats(1e3, 5e4), st.floats(1e3, 5e4), heights, heights, sigmas, sigmas, sigmas)
def test_swapping_the_two_lines_of_an_opposite_side_pair_changes_nothing(g1, g2, v1, v2, sr, sa, sv):
    budget = ErrorBudget(sr, sa, sv)
    forward = parallel_pair_variances(np.array(g1), v1, np.array(-g2), v2, budget)
    swapped = parallel_pair_variances(np.array(-g2), v2, np.array(g1), v1, budget)
    for source in forward:
        assert float(swapped[source]) == pytest.approx(float(forward[source]), rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.floats(1_000.0, 20_000.0), st.floats(10_000.0, 50_000.0), st.floats(0.1, 0.9))
def test_opposite_side_region_is_symmetric_about_the_midpoint(near, swath, where):
    lo, hi = 2 * near, 2 * (near + swath)
    scenario = Scenario.create(look="opposite-side", near_range_m=near, swath_m=swath,
                               spacing_m=lo + where * (hi - lo))
    sigma = evaluate(scenario, 20).sigma_z_m
    # Swapping the lines maps G1 to d − G1: the profile reads the same backwards.
    np.testing.assert_allclose(sigma, sigma[::-1], rtol=1e-9)


VALUES = st.one_of(
    st.none(), st.booleans(), st.text(max_size=5), st.floats(allow_nan=True, allow_infinity=True),
    st.integers(), st.integers(-10**400, 10**400), st.lists(st.integers(), max_size=2),
)
FIELDS = st.sampled_from([
    "name", "mode", "look", "altitude_m", "altitude2_m", "terrain_m", "near_range_m", "swath_m",
    "spacing_m", "coverage", "reduction", "sigma_range_m", "sigma_across_m", "sigma_vertical_m",
    "sigma_ortho_deg", "required_sigma_z_m",
])


@settings(max_examples=300, deadline=None)
@given(st.dictionaries(FIELDS, VALUES, max_size=4))
def test_bad_input_always_raises_the_one_error_type(changes):
    try:
        scenario = Scenario.create(**changes)
    except PlanError as error:
        assert error.field and error.rule
        return
    evaluation = evaluate(scenario, 8)  # whatever was accepted must evaluate
    assert math.isnan(evaluation.mean_sigma_z_m) or evaluation.mean_sigma_z_m >= 0
