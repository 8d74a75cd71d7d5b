"""Projects for the workbook tests: every flight-line branch of the bid, and hostile names."""

from __future__ import annotations

import pytest

from planner_gui.core.cost import BidInputs
from planner_gui.project.project import Project, validate_bid
from planner_gui.project.scenario import Scenario

# Strings a spreadsheet would run as formulas if they were written as formulas (OWASP's CSV
# injection list, and the DDE classic).  Each must come back as exactly these characters.
INJECTION_NAMES = (
    "=1+1",
    "@SUM(A1:A2)",
    "+cmd|' /C calc'!A0",
    "-2+3",
    '=HYPERLINK("http://example.invalid","click")',
)
PROJECT_NAME = "=WEBSERVICE(\"http://example.invalid\")"
CURRENCY = "=EUR"
PART_NO_GEOMETRY = "Lines 2 km apart: the far part has no stereo geometry"
NO_GEOMETRY = "Lines 1 km apart far out: no stereo geometry anywhere"

# Not the defaults, so that a formula that forgot an input cannot pass by accident.
TEST_BID = BidInputs(
    block_length_m=123_456.0,
    block_width_m=77_777.0,
    run_in_m=8_500.0,
    ground_speed_kmh=610.0,
    turn_time_min=7.5,
    transit_time_h=3.25,
    hourly_rate=5_432.1,
    mobilisation=31_415.0,
    reduction_rate_per_km2=12.75,
    contingency_pct=12.5,
    currency=CURRENCY,
)


def mixed_scenarios() -> list[Scenario]:
    """One scenario per branch of the line count: same side n = 2, 3, 4 (all / best pair),
    opposite side, stacked at two altitudes (d = 0), two altitudes offset, right angle; then
    one with part and one with all of its region without stereo geometry."""
    return [
        Scenario.create(name=INJECTION_NAMES[0]),
        Scenario.create(name=INJECTION_NAMES[1], coverage=3, spacing_m=12_000.0),
        Scenario.create(name=INJECTION_NAMES[2], coverage=4, spacing_m=9_000.0, reduction="best-pair",
                        altitude_m=6_000.0, sigma_range_m=3.0, sigma_across_m=10.0, sigma_vertical_m=10.0),
        Scenario.create(name=INJECTION_NAMES[3], look="opposite-side", spacing_m=55_000.0),
        Scenario.create(name=INJECTION_NAMES[4], altitude2_m=6_000.0, spacing_m=0.0),
        Scenario.create(name="Two altitudes offset 10 km & <xml> ≤ σz", altitude2_m=8_000.0,
                        spacing_m=10_000.0),
        Scenario.create(name="Right angle, single coverage", mode="right-angle", spacing_m=37_000.0),
        Scenario.create(name="Right angle, double coverage", mode="right-angle", spacing_m=18_500.0,
                        sigma_ortho_deg=0.2),
        # Rays meeting at < 1° are no stereo geometry: NaN in the core, empty cells in the workbook.
        Scenario.create(name=PART_NO_GEOMETRY, spacing_m=2_000.0),
        Scenario.create(name=NO_GEOMETRY, spacing_m=1_000.0, near_range_m=30_000.0),
    ]


def mixed_project() -> Project:
    return Project(name=PROJECT_NAME, bid=validate_bid(TEST_BID), scenarios=mixed_scenarios())


@pytest.fixture
def project() -> Project:
    return mixed_project()
