"""What a person types in the Job tab, to the stored value (`units.parse_job_field`)."""

import pytest

from planner_gui.core.plan_error import PlanError
from planner_gui.project.job import SECTIONS
from planner_gui.project.units import parse_job_field


def spec(section, name):
    return next(s for s in SECTIONS[section] if s.name == name)


@pytest.mark.parametrize("section, name, text, stored", [
    ("days", "flyable_share", "0.5", 0.5), ("days", "flyable_share", "50 %", 0.5), ("days", "flyable_share", "5%", 0.05),
    ("aircraft", "true_airspeed_kmh", "350 kt", 350 * 1.852), ("aircraft", "true_airspeed_kmh", "650", 650.0),
    ("aircraft", "endurance_h", "270 min", 4.5), ("aircraft", "hourly_rate", "6,000 USD", 6000.0),
    ("aircraft", "hourly_rate", "6000 USD/h", 6000.0), ("aircraft", "bank_deg", "25°", 25.0),
])
def test_numbers_with_their_units(section, name, text, stored):
    assert parse_job_field(spec(section, name), text) == pytest.approx(stored)


@pytest.mark.parametrize("section, name, text, words", [
    ("days", "flyable_share", "50", "type 50 % for 50 per cent"),
    ("days", "flyable_share", "nan", "must be a share"),
    ("days", "flyable_share", "½", "must be a share"),
    ("aircraft", "hourly_rate", "lots", "must be an amount of money"),
    ("aircraft", "true_airspeed_kmh", "fast", "km/h"),
])
def test_refusals_say_what_to_type(section, name, text, words):
    with pytest.raises(PlanError) as refused:
        parse_job_field(spec(section, name), text)
    assert words in refused.value.rule and "money;" not in refused.value.rule
