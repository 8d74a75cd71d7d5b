"""The standard a requirement came from (issue 12): a scenario field for every mode, kept by the file."""

from __future__ import annotations

import json

import pytest

from planner_gui.core.plan_error import PlanError
from planner_gui.core.standards import PLAIN_REQUIREMENT, requirement_statement
from planner_gui.project import fileformat
from planner_gui.project.project import Project
from planner_gui.project.scenario import Scenario
from planner_gui.project.schema import SCENARIO_FIELD
from planner_gui.project.table import COLUMNS
from planner_gui.project.units import parse_field
from planner_gui.resources import example_project_path


@pytest.mark.parametrize("mode", [dict(mode="parallel", look="same-side"), dict(mode="parallel", look="opposite-side",
                                                                              spacing_m=40_000.0),
                                  dict(mode="right-angle", spacing_m=10_000.0)])
def test_every_mode_keeps_the_source(mode):
    scenario = Scenario.create(requirement_source="NMAS, 20 m contour interval", **mode)
    assert scenario.requirement_source == "NMAS, 20 m contour interval"
    # A change of mode keeps it: it is no field of one mode's.
    assert scenario.with_changes(mode="right-angle", spacing_m=10_000.0).requirement_source == scenario.requirement_source


def test_empty_by_default_and_a_cleared_cell_is_empty():
    assert Scenario.create().requirement_source == ""
    assert Scenario.create(requirement_source=None).requirement_source == ""
    assert parse_field("requirement_source", "  LE90 10 m ") == "LE90 10 m"
    assert parse_field("requirement_source", "") == ""


@pytest.mark.parametrize("value", ["two\nlines", "tab\there", 12.0, "x" * 201])
def test_bad_text_is_refused_naming_the_field(value):
    with pytest.raises(PlanError) as error:
        Scenario.create(requirement_source=value)
    assert error.value.field == "requirement_source"


def test_declared_once_the_table_and_the_file_follow(tmp_path):
    assert SCENARIO_FIELD["requirement_source"].label == "Requirement source"
    assert "requirement_source" in [c.key for c in COLUMNS]
    project = fileformat.load(example_project_path())
    project = Project(name=project.name, bid=project.bid,
                      scenarios=[project.scenarios[0].with_changes(requirement_source="LE95 30 ft")]
                      + list(project.scenarios[1:]))
    path = tmp_path / "p.json"
    fileformat.save(project, path)
    assert json.loads(path.read_text())["scenarios"][0]["requirement_source"] == "LE95 30 ft"
    assert fileformat.load(path).scenarios[0].requirement_source == "LE95 30 ft"
    # A file written before the field has none: a plain 1σ.
    assert fileformat.load(example_project_path()).scenarios[0].requirement_source == ""


def test_the_statement_names_the_standard_or_a_plain_sigma():
    assert requirement_statement("NMAS, 20 m contour interval") == "NMAS, 20 m contour interval"
    assert requirement_statement("  ") == PLAIN_REQUIREMENT == "1σ σz (no standard named)"
