"""The model against the numbers printed in Graham (1975): Table 2, Figure 4, Table 1."""

from __future__ import annotations

import pytest

from planner_gui.core.cost import relative_cost
from planner_gui.core.evaluation import evaluate
from planner_gui.paper import (
    FIGURE4,
    TABLE1_COLLECTION_COST,
    TABLE1_TOTAL_COST,
    TABLE2,
    TABLE2_N4_ALL_EXCESS,
    TABLE2_TOLERANCE,
)
from planner_gui.project.scenario import Scenario

# Fine enough that the midpoint-rule mean is converged far below the paper's rounding.
RESOLUTION = 4000

REPRODUCED = [c for c in TABLE2 if not (c.coverage == 4 and c.reduction == "all")]
N4_ALL = [c for c in TABLE2 if c.coverage == 4 and c.reduction == "all"]


def _cell_id(cell) -> str:
    return f"{cell.preset.name}-h{cell.height_m / 1000:g}km-n{cell.coverage}-{cell.reduction}"


def test_table2_has_every_cell_of_the_paper():
    assert len(TABLE2) == 24
    assert {c.paper_sigma_z_m for c in TABLE2 if c.preset.name == "realistic" and c.height_m == 12_000} == {
        170, 94, 60, 115, 98
    }


@pytest.mark.parametrize("cell", REPRODUCED, ids=_cell_id)
def test_table2_cell_within_three_percent(cell):
    # The paper prints whole metres from hand computation; SPEC §7 sets 3 %.
    model = evaluate(cell.scenario(), RESOLUTION).mean_sigma_z_m
    assert model == pytest.approx(cell.paper_sigma_z_m, rel=TABLE2_TOLERANCE)


@pytest.mark.parametrize("cell", N4_ALL, ids=_cell_id)
def test_table2_n4_all_data_is_about_twelve_percent_above_the_paper(cell):
    """Known difference, kept rather than tuned away: with the stated method
    (nearest image paired with each farther one, inverse-variance weights) the
    n = 4 "all data" means come out ≈ 68, 119, 21, 37 m against the printed
    60, 106, 19, 33 m.  The paper's arithmetic for these cells is not
    recoverable from its text (README, "Known differences")."""
    model = evaluate(cell.scenario(), RESOLUTION).mean_sigma_z_m
    excess = model / cell.paper_sigma_z_m - 1.0
    low, high = TABLE2_N4_ALL_EXCESS
    assert low < excess < high


@pytest.mark.parametrize("curve", FIGURE4, ids=lambda c: c.preset.name)
def test_figure4_mean_over_the_overlap(curve):
    # The text says "about 200 m" and "around 70 m"; SPEC §7 gives 216 and 67 for the mean.
    model = evaluate(curve.scenario(), RESOLUTION).mean_sigma_z_m
    expected = {"realistic": 216.0, "optimistic": 67.0}[curve.preset.name]
    assert model == pytest.approx(expected, rel=0.01)
    assert model == pytest.approx(curve.paper_mean_m, rel=0.10)


def test_figure4_overlap_is_9_to_31_km_from_the_nearest_line():
    evaluation = evaluate(FIGURE4[0].scenario(), 100)
    step = 22_000 / 100
    assert evaluation.x_m[0] == pytest.approx(9_000 + step / 2)
    assert evaluation.x_m[-1] == pytest.approx(31_000 - step / 2)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_table1_costs(n):
    all_total, best_total = TABLE1_TOTAL_COST[n]
    base = dict(spacing_m=37_000 / n, coverage=n, swath_m=37_000)
    all_data = relative_cost(Scenario.create(reduction="all", **base))
    best = relative_cost(Scenario.create(reduction="best-pair", **base))
    assert all_data.collection == pytest.approx(TABLE1_COLLECTION_COST[n])
    assert all_data.total == pytest.approx(all_total)
    assert best.total == pytest.approx(best_total)


def test_single_coverage_right_angle_costs_the_same_as_normal_stereo():
    # "For cost versus accuracy considerations, the overall averages given are for n=2."
    scenario = Scenario.create(mode="right-angle", spacing_m=37_000)
    assert relative_cost(scenario).total == pytest.approx(1.0)


def test_stacked_two_altitudes_collects_two_lines_per_swath():
    scenario = Scenario.create(altitude2_m=6_000, spacing_m=0)
    assert relative_cost(scenario).collection == pytest.approx(0.5)
