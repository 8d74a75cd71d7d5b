"""Parsing what a person types into a cell (planner_gui.project.units)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from planner_gui.core.plan_error import PlanError
from planner_gui.project.units import edit_text, format_field, parse_bid_field, parse_field


@pytest.mark.parametrize(
    ("field", "text", "expected"),
    [
        ("altitude_m", "12 km", 12_000.0),
        ("altitude_m", "12000", 12_000.0),
        ("altitude_m", "12,000 m", 12_000.0),
        ("altitude_m", "12 000", 12_000.0),
        ("altitude_m", "1.2e4", 12_000.0),
        ("altitude_m", "  12 KM ", 12_000.0),
        ("altitude_m", "1000 ft", 304.8),
        ("swath_m", "37km", 37_000.0),
        ("sigma_range_m", "15 m", 15.0),
        ("sigma_range_m", "1,5", 1.5),  # a decimal comma, as LibreOffice pastes in many locales
        ("terrain_m", "−200 m", -200.0),  # the minus sign a word processor makes
        ("sigma_ortho_deg", "0.1°", 0.1),
        ("sigma_ortho_deg", "0.1 deg", 0.1),
        ("sigma_ortho_deg", "6'", 0.1),
        ("sigma_ortho_deg", "0.1", 0.1),
    ],
)
def test_numbers_with_units_become_the_field_unit(field: str, text: str, expected: float) -> None:
    assert parse_field(field, text) == pytest.approx(expected, rel=1e-9)


def test_counts_choices_names_and_the_optional_altitude() -> None:
    assert parse_field("coverage", "3") == 3
    assert isinstance(parse_field("coverage", "3"), int)
    assert parse_field("mode", "Right angle") == "right-angle"
    assert parse_field("look", "opposite side") == "opposite-side"
    assert parse_field("reduction", "most accurate") == "best-pair"
    assert parse_field("name", "  Option B ") == "Option B"
    assert parse_field("altitude2_m", "") is None
    assert parse_field("altitude2_m", "8 km") == 8_000.0


@pytest.mark.parametrize(
    ("field", "text", "rule_part"),
    [
        ("altitude_m", "abc", "length"),
        ("altitude_m", "12 deg", "unit"),
        ("altitude_m", "", "empty"),
        ("altitude_m", "1,2,3", "length"),
        ("altitude_m", "nan", "length"),
        ("altitude_m", "1e999", "finite"),
        ("sigma_ortho_deg", "0.1 km", "unit"),
        ("coverage", "2.5", "whole"),
        ("mode", "diagonal", "one of"),
        ("name", "   ", "empty"),
    ],
)
def test_garbage_is_refused_naming_field_and_rule(field: str, text: str, rule_part: str) -> None:
    with pytest.raises(PlanError) as caught:
        parse_field(field, text)
    assert caught.value.field == field
    assert rule_part in caught.value.rule


def test_bid_inputs_take_their_own_units() -> None:
    assert parse_bid_field("ground_speed_kmh", "350 kn") == pytest.approx(648.2)
    assert parse_bid_field("turn_time_min", "0.1 h") == pytest.approx(6.0)
    assert parse_bid_field("transit_time_h", "90 min") == pytest.approx(1.5)
    assert parse_bid_field("hourly_rate", "$6,000") == 6000.0
    assert parse_bid_field("contingency_pct", "12.5 %") == 12.5
    assert parse_bid_field("block_length_m", "100 km") == 100_000.0
    with pytest.raises(PlanError):
        parse_bid_field("ground_speed_kmh", "fast")


def test_display_and_edit_text() -> None:
    assert format_field("spacing_m", 12_333.333) == "12,333.3"
    assert format_field("altitude_m", 12_000.0) == "12,000"
    assert format_field("altitude2_m", None) == "—"
    assert edit_text(12_333.333) == "12333.333"
    assert edit_text(12_000.0) == "12000"


@given(st.floats(min_value=-1e7, max_value=1e7, allow_nan=False))
def test_edit_text_reads_back_exactly(value: float) -> None:
    """What Copy puts on the clipboard pastes back to the same number."""
    assert parse_field("terrain_m", edit_text(value)) == value
    assert math.isfinite(parse_field("terrain_m", format_field("terrain_m", value)))


@pytest.mark.parametrize("text, words", [
    ("12.000", "ambiguous: write 12000 or 12.0"),
    ("1.234.567", "ambiguous: write 1234567"),
    ("12 34", "groups digits in threes"),
])
def test_ambiguous_digit_groups_are_refused_not_guessed(text, words):
    with pytest.raises(PlanError) as caught:
        parse_field("altitude_m", text)
    assert words in caught.value.rule.replace("group digits", "groups digits")


@pytest.mark.parametrize("text", ["1234 567", "+1234 567", "−1234 567", "1234 567.5", "12345 678"])
def test_spaces_group_in_threes_from_a_first_group_of_one_to_three(text):
    # The sign's character class once was a range from "+" to "−" (U+2212) that took in the digits,
    # so "1234 567" was read as 1,234,567.
    with pytest.raises(PlanError) as caught:
        parse_field("terrain_m", text)
    assert "spaces may only group digits in threes" in caught.value.rule


@pytest.mark.parametrize("text, expected", [
    ("1234.567", 1234.567), ("-1234.567", -1234.567), ("−1234.567 m", -1234.567), ("12345.678", 12345.678),
    ("1234.567 km", 1_234_567.0),
])
def test_a_point_after_four_digits_is_a_plain_decimal(text, expected):
    # Thousands are grouped from a first group of 1-3 digits: "1234.567" cannot be point-grouped.
    assert parse_field("terrain_m", text) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("text, words", [
    ("1.625 km", "write 1625 km or 1.6250 km"),
    ("1.625", "write 1625 or 1.6250"),
    ("-1.625 m", "write -1625 m or -1.6250 m"),
    ("12.000 ft", "write 12000 ft or 12.0 ft"),
    ("1.250 km", "write 1250 km or 1.25 km"),
    ("1.234.567 m", "write 1234567 m"),
])
def test_the_hint_for_point_groups_offers_both_readings_in_the_unit_typed(text, words):
    with pytest.raises(PlanError) as caught:
        parse_field("altitude_m", text)
    assert caught.value.rule == f"is ambiguous: {words}"
    # Each reading offered is accepted as written.
    for reading in words.removeprefix("write ").split(" or "):
        parse_field("terrain_m", reading)


def test_unambiguous_groups_and_decimals_still_read():
    assert parse_field("altitude_m", "12 000") == 12_000.0
    assert parse_field("altitude_m", "12.5 km") == 12_500.0
    assert parse_field("sigma_ortho_deg", "0.100") == pytest.approx(0.1)


def test_edit_text_of_three_decimals_is_not_taken_for_digit_groups() -> None:
    # repr(1.625) looks like "1,625" written with point groups, which parse_field refuses.
    assert edit_text(1.625) == "1.6250"
    assert parse_field("terrain_m", edit_text(1.625)) == 1.625
    assert parse_field("terrain_m", edit_text(-12.345)) == -12.345
    assert format_field("terrain_m", 1.625) == "1.6250"
    assert parse_field("terrain_m", format_field("terrain_m", 1.625)) == 1.625
