"""The bid's line items, margin and tax (SPEC §14), against sums written out by hand."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from planner_gui.core.cost import BidInputs, bid_cost
from planner_gui.project import fileformat
from planner_gui.project.project import Project
from planner_gui.project.scenario import Scenario
from planner_gui.project.units import parse_bid_field

V1_BID = BidInputs(block_length_m=123_456, block_width_m=77_777, run_in_m=8_500, ground_speed_kmh=610,
                   turn_time_min=7.5, transit_time_h=3.25, hourly_rate=5_432.1, mobilisation=31_415,
                   reduction_rate_per_km2=12.75, contingency_pct=12.5)
FULL_BID = dataclasses.replace(V1_BID, demobilisation=21_000, crew_people=4, crew_days=12, per_diem=250,
                               standby_days=3, standby_day_rate=9_000, qa_pm_pct=5, margin_pct=15, tax_pct=8)


def version_1_total(lines: int, line_km: float, images: int, bid: BidInputs) -> float:
    """Version 1's formula (SPEC §5), written out again here."""
    hours = line_km / bid.ground_speed_kmh + lines * bid.turn_time_min / 60 + bid.transit_time_h
    collection = hours * bid.hourly_rate + bid.mobilisation
    reduction = bid.reduction_rate_per_km2 * bid.block_length_m * bid.block_width_m / 1e6 * images / 2
    return (collection + reduction) * (1 + bid.contingency_pct / 100)


SCENARIOS = [Scenario.create(), Scenario.create(coverage=4, spacing_m=9_000),
             Scenario.create(mode="right-angle", spacing_m=37_000),
             Scenario.create(look="opposite-side", spacing_m=55_000)]


@pytest.mark.parametrize("scenario", SCENARIOS, ids=lambda s: s.name)
def test_with_every_new_item_at_zero_the_total_is_version_1s(scenario):
    cost = bid_cost(scenario, V1_BID)
    images = scenario.viewing_mode.images_reduced(scenario)
    expected = version_1_total(cost.lines, cost.line_km, images, V1_BID)
    assert cost.total == pytest.approx(expected, rel=1e-12)  # the same sum in another order
    assert cost.grand_total == pytest.approx(expected, rel=1e-12)  # no margin, no tax
    assert cost.price == cost.total and cost.tax == 0


def test_normal_stereo_line_items_by_hand():
    cost = bid_cost(Scenario.create(), FULL_BID)
    # ⌈77.777/15⌉ + 1 = 7 lines of 123.456 km + 8.5 km: 923.692 line-km.
    assert cost.lines == 7
    on_line = 7 * 131.956 / 610
    turns = 7 * 7.5 / 60
    area = 123.456 * 77.777
    items = {item.key: item for item in cost.items}
    assert list(items) == ["mobilisation", "demobilisation", "transit", "on_line", "turns", "crew", "standby",
                           "data_reduction", "qa_pm"]
    assert items["on_line"].quantity == pytest.approx(on_line)
    assert items["turns"].quantity == pytest.approx(turns)
    assert items["crew"].quantity == 48 and items["crew"].amount == 12_000
    assert items["standby"].amount == 27_000
    rest = (31_415 + 21_000 + (3.25 + on_line + turns) * 5_432.1 + 12_000 + 27_000 + area * 12.75)
    assert items["qa_pm"].amount == pytest.approx(0.05 * rest)
    subtotal = 1.05 * rest
    assert cost.subtotal == pytest.approx(subtotal)
    assert cost.contingency == pytest.approx(0.125 * subtotal)
    assert cost.total == pytest.approx(1.125 * subtotal)
    assert cost.price == pytest.approx(1.125 * subtotal * 1.15)
    assert cost.tax == pytest.approx(0.08 * 1.125 * subtotal * 1.15)
    assert cost.grand_total == pytest.approx(1.125 * subtotal * 1.15 * 1.08)


@pytest.mark.parametrize("typed", ["10 %", "10%", "10", " 10 % "])
@pytest.mark.parametrize("field", ["contingency_pct", "margin_pct", "tax_pct", "qa_pm_pct"])
def test_ten_per_cent_typed_is_ten_per_cent(field, typed):
    assert parse_bid_field(field, typed) == 10.0


def test_the_bid_texts_and_new_inputs_round_trip_in_the_project_object_and_unknown_keys_stay():
    bid = dataclasses.replace(FULL_BID, client="Ministry of Lands", project_reference="T-2026/17",
                              revision="B", date="2026-12-15", validity="90 days", prepared_by="A. Planner",
                              selected_scenario="Normal stereo", assumptions="Flying from Base A.\nNo NOTAMs.",
                              exclusions="Ground control.")
    project = Project(name="P", bid=bid, scenarios=[Scenario.create()], project_extra={"future": [1, 2]})
    data = json.loads(fileformat.dumps(project))
    assert data["project"]["client"] == "Ministry of Lands"
    assert data["project"]["margin_pct"] == 15
    assert data["project"]["assumptions"] == "Flying from Base A.\nNo NOTAMs."
    assert data["project"]["future"] == [1, 2]
    again = fileformat.loads(fileformat.dumps(project))
    assert again.bid == bid
    assert again.project_extra == {"future": [1, 2]}


def test_a_version_1_file_without_the_new_inputs_loads_with_them_at_zero():
    text = json.dumps({"format": "stereo-radar-plan", "version": 1, "project": {"name": "Old"}, "scenarios": []})
    bid = fileformat.loads(text).bid
    assert (bid.margin_pct, bid.tax_pct, bid.demobilisation, bid.client) == (0, 0, 0, "")


@pytest.mark.parametrize("field, value, words", [
    ("crew_people", 2.5, "whole number"), ("tax_pct", 101, "at most"), ("margin_pct", -1, "at least"),
    ("client", "A\uffffB", "printable"), ("assumptions", "x\u202ey", "printable"), ("per_diem", "12", "number"),
])
def test_bad_new_inputs_are_refused_naming_the_field(field, value, words):
    text = json.dumps({"format": "stereo-radar-plan", "version": 1, "project": {"name": "P", field: value}})
    with pytest.raises(Exception) as caught:
        fileformat.loads(text)
    assert f"project.{field}" in str(caught.value) and words in str(caught.value)


def test_evaluate_json_has_the_items_subtotal_price_tax_and_grand_total(tmp_path):
    project = Project(name="P", bid=FULL_BID, scenarios=[Scenario.create()])
    path = tmp_path / "p.json"
    fileformat.save(project, path)
    result = subprocess.run([sys.executable, "-m", "planner_gui", "evaluate", str(path), "--json",
                             "--resolution", "16"], capture_output=True, text=True, check=True,
                            cwd=Path(__file__).parents[2])
    bid = json.loads(result.stdout)["scenarios"][0]["bid"]
    assert [i["key"] for i in bid["items"]][-1] == "qa_pm"
    assert math.fsum(i["amount"] for i in bid["items"]) == pytest.approx(bid["subtotal"])
    assert bid["total"] == pytest.approx(bid["subtotal"] * 1.125)
    assert bid["price"] == pytest.approx(bid["total"] * 1.15)
    assert bid["tax"] == pytest.approx(bid["price"] * 0.08)
    assert bid["grand_total"] == pytest.approx(bid["price"] * 1.08)
