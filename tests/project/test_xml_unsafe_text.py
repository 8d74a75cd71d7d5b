"""Text XML cannot hold is refused in every name and text field, at load and at edit, naming the field."""

from __future__ import annotations

import json

import pytest

from planner_gui.core.plan_error import PlanError
from planner_gui.project import commands as cmd
from planner_gui.project import fileformat
from planner_gui.project.project import Project
from planner_gui.project.scenario import Scenario
from planner_gui.project.units import parse_bid_field, parse_field

UNSAFE = ["\uffff", "\ufffe", "\ud800", "\udfff", "\ufdd0", "\U0001fffe", "\U0010ffff", "\x00", "\x08", "\x1b",
          "\x7f", "\x85", "\x9f", "\u2028", "\u2029", "\u202a", "\u202e", "\u2066", "\u2069"]


@pytest.mark.parametrize("bad", UNSAFE, ids=lambda c: f"U+{ord(c):04X}")
@pytest.mark.parametrize("where", ["project.name", "scenarios[0].name", "project.currency", "project.client",
                                   "project.exclusions", "project.selected_scenario"])
def test_refused_at_load(where, bad):
    data = {"format": "stereo-radar-plan", "version": 1, "project": {"name": "P"},
            "scenarios": [Scenario.create(name="S").to_dict()]}
    block, field = where.split(".")
    target = data["project"] if block == "project" else data["scenarios"][0]
    target[field] = f"A{bad}B"
    with pytest.raises(PlanError) as caught:
        fileformat.loads(json.dumps(data))
    assert caught.value.field == where
    assert f"U+{ord(bad):04X}" in caught.value.message


@pytest.mark.parametrize("bad", UNSAFE, ids=lambda c: f"U+{ord(c):04X}")
def test_refused_at_edit(bad):
    with pytest.raises(PlanError, match="name"):
        parse_field("name", f"A{bad}")
    with pytest.raises(PlanError, match="prepared_by"):
        parse_bid_field("prepared_by", f"A{bad}")
    project = Project(scenarios=[Scenario.create(name="S")])
    with pytest.raises(PlanError):
        cmd.apply(project, cmd.SetProjectName(project.name, f"A{bad}"))
    assert project.name == "Untitled project"


def test_ordinary_text_and_line_breaks_in_paragraphs_pass():
    assert parse_field("name", "Normal stereo — 15 km, σz ≤ 20 m, ☺") == "Normal stereo — 15 km, σz ≤ 20 m, ☺"
    assert parse_bid_field("assumptions", "One.\r\nTwo.") == "One.\nTwo."
