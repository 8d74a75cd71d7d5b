"""Every bad scenario value is refused with the field, the value and the rule."""

from __future__ import annotations

import math

import pytest

from planner_gui.core.plan_error import PlanError
from planner_gui.project.scenario import Scenario


@pytest.mark.parametrize(
    "changes, field, words",
    [
        ({"altitude_m": 0.0}, "altitude_m", "above terrain_m"),
        ({"altitude_m": 1e-170}, "altitude_m", "by at least 10 m"),
        ({"terrain_m": 12_000.0}, "altitude_m", "above terrain_m"),
        ({"altitude2_m": -5.0}, "altitude2_m", "above terrain_m"),
        ({"swath_m": 0.0}, "swath_m", "at least 100"),
        ({"spacing_m": 1.0}, "spacing_m", "at least 10 m"),
        ({"altitude2_m": 1e300}, "altitude2_m", "within"),
        ({"altitude_m": 10**400}, "altitude_m", "finite"),
        ({"name": "bell\x07 project"}, "name", "printable"),
        ({"name": "two\tcolumns"}, "name", "printable"),
        ({"near_range_m": -1.0}, "near_range_m", "at least 0"),
        ({"spacing_m": 37_000.0}, "spacing_m", "less than the swath"),
        ({"coverage": 3, "spacing_m": 18_500.0}, "spacing_m", "less than the swath"),
        ({"spacing_m": 0.0}, "spacing_m", "different altitudes"),
        ({"coverage": 1}, "coverage", "from 2 to"),
        ({"coverage": 2.5}, "coverage", "whole number"),
        ({"coverage": True}, "coverage", "number"),
        ({"sigma_range_m": -1.0}, "sigma_range_m", "at least 0"),
        ({"sigma_ortho_deg": 90.0}, "sigma_ortho_deg", "at most"),
        ({"required_sigma_z_m": 0.0}, "required_sigma_z_m", "greater than 0"),
        ({"altitude_m": math.nan}, "altitude_m", "finite"),
        ({"altitude_m": math.inf}, "altitude_m", "finite"),
        ({"altitude_m": "12 km"}, "altitude_m", "must be a number"),
        ({"altitude_m": 1e12}, "altitude_m", "within"),
        ({"mode": "diagonal"}, "mode", '"parallel"'),
        ({"look": "left"}, "look", '"same-side"'),
        ({"reduction": None}, "reduction", '"all"'),
        ({"name": "   "}, "name", "empty"),
        ({"name": 7}, "name", "text"),
        ({"look": "opposite-side", "coverage": 3, "spacing_m": 55_000.0}, "coverage",
         "does not apply to parallel, opposite side: leave it 2"),
        ({"look": "opposite-side", "spacing_m": 15_000.0}, "spacing_m", "do not overlap"),
        ({"look": "opposite-side", "spacing_m": 95_000.0}, "spacing_m", "do not overlap"),
        ({"altitude2_m": 6_000.0, "coverage": 3, "spacing_m": 5_000.0}, "coverage", "two altitudes offset"),
        ({"mode": "right-angle", "spacing_m": 37_000.0, "coverage": 4}, "coverage", "does not apply to right angle"),
        ({"mode": "right-angle", "spacing_m": 37_000.0, "look": "opposite-side"}, "look",
         "does not apply to right angle"),
        ({"mode": "right-angle", "spacing_m": 37_000.0, "altitude2_m": 6_000.0}, "altitude2_m",
         "does not apply to right angle: leave it empty"),
        ({"mode": "right-angle", "spacing_m": 37_000.0, "reduction": "best-pair"}, "reduction",
         "does not apply to right angle"),
        ({"sigma_ortho_deg": 0.3}, "sigma_ortho_deg", "does not apply to parallel, same side: leave it 0.1"),
        ({"mode": "right-angle", "spacing_m": 40_000.0}, "spacing_m", "at most the swath"),
        ({"mode": "right-angle", "spacing_m": 0.0}, "spacing_m", "greater than 0"),
        ({"colour": "red"}, "colour", "not a scenario field"),
    ],
)
def test_bad_value_is_refused_naming_field_value_and_rule(changes, field, words):
    with pytest.raises(PlanError) as caught:
        Scenario.create(**changes)
    error = caught.value
    assert error.field == field
    assert words in error.rule
    assert error.message.startswith(f"{field} = ")


def test_with_changes_keeps_the_old_scenario():
    scenario = Scenario.create()
    with pytest.raises(PlanError):
        scenario.with_changes(altitude_m=-1.0)
    assert scenario.altitude_m == 12_000.0
    assert scenario.with_changes(altitude_m=6_000).altitude_m == 6_000.0


def test_valid_modes_are_accepted():
    assert Scenario.create(look="opposite-side", spacing_m=55_000).look == "opposite-side"
    assert Scenario.create(altitude2_m=6_000, spacing_m=0).spacing_m == 0.0
    assert Scenario.create(altitude2_m=8_000, spacing_m=10_000).altitude2_m == 8_000.0
    assert Scenario.create(mode="right-angle", spacing_m=37_000, sigma_ortho_deg=0.3).sigma_ortho_deg == 0.3
    assert Scenario.create(coverage=4.0, spacing_m=9_000).coverage == 4


def test_message_shows_whole_numbers_without_a_decimal_point():
    with pytest.raises(PlanError) as caught:
        Scenario.create(altitude_m=-500.0)
    assert caught.value.message == "altitude_m = -500: must be above terrain_m (0 m) by at least 10 m"


def test_a_change_of_mode_puts_the_fields_the_new_mode_ignores_back_to_their_defaults():
    same_side = Scenario.create(coverage=3, spacing_m=12_000, reduction="best-pair")
    crossing = same_side.with_changes(mode="right-angle")
    assert (crossing.coverage, crossing.reduction, crossing.look) == (2, "all", "same-side")
    assert crossing.spacing_m == 12_000  # a field right angle uses stays
    two_altitudes = same_side.with_changes(altitude2_m=8_000)
    assert two_altitudes.coverage == 2 and two_altitudes.viewing_mode.key == "two-altitudes-offset"
    # Setting a field the new mode ignores in the same change is refused, not dropped.
    with pytest.raises(PlanError, match="does not apply to right angle"):
        same_side.with_changes(mode="right-angle", coverage=3)
