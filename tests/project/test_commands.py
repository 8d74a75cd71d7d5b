"""Undoable edits as plain data (planner_gui.project.commands) and the document."""

from __future__ import annotations

import copy

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner_gui.core.evaluation import evaluate
from planner_gui.core.plan_error import PlanError
from planner_gui.project import commands as cmd
from planner_gui.project.fileformat import load
from planner_gui.project.project import Project
from planner_gui.project.scenario import Scenario
from planner_gui.project.table import ProjectDocument, summary_resolution
from planner_gui.resources import example_project_path


def three() -> Project:
    return Project(scenarios=[
        Scenario.create(name="A"),
        Scenario.create(name="B", altitude_m=6_000.0),
        Scenario.create(name="C", coverage=3, spacing_m=12_000.0),
    ])


def names(project: Project) -> list[str]:
    return [s.name for s in project.scenarios]


def test_set_cells_applies_and_its_inverse_restores() -> None:
    project = three()
    before = copy.deepcopy(project.scenarios)
    command = cmd.set_cells(project, {(0, "altitude_m"): 10_000.0, (2, "sigma_range_m"): 5.0})
    inverse = cmd.apply(project, command)
    assert project.scenarios[0].altitude_m == 10_000.0
    assert project.scenarios[2].sigma_range_m == 5.0
    assert project.scenarios[1] == before[1]
    redo = cmd.apply(project, inverse)
    assert project.scenarios == before
    cmd.apply(project, redo)
    assert project.scenarios[0].altitude_m == 10_000.0


def test_a_command_that_makes_one_scenario_invalid_is_refused_whole() -> None:
    project = three()
    before = copy.deepcopy(project.scenarios)
    # The first change is fine, the second breaks (n − 1)·d < W on row 2.
    command = cmd.set_cells(project, {(0, "altitude_m"): 9_000.0, (2, "spacing_m"): 20_000.0})
    with pytest.raises(cmd.RefusedEdit) as caught:
        cmd.apply(project, command)
    assert caught.value.row == 2
    assert caught.value.field == "spacing_m"
    assert "swath" in caught.value.rule
    assert caught.value.message.startswith("Scenario 3: spacing_m")
    assert isinstance(caught.value, PlanError)
    assert project.scenarios == before


def test_insert_remove_move_and_their_inverses() -> None:
    project = three()
    extra = Scenario.create(name="X")
    inverse = cmd.apply(project, cmd.InsertScenarios((1,), (extra,)))
    assert names(project) == ["A", "X", "B", "C"]
    assert inverse == cmd.RemoveScenarios((1,), "Add scenario")
    cmd.apply(project, inverse)
    assert names(project) == ["A", "B", "C"]

    back = cmd.apply(project, cmd.RemoveScenarios((2, 0)))
    assert names(project) == ["B"]
    cmd.apply(project, back)
    assert names(project) == ["A", "B", "C"]

    back = cmd.apply(project, cmd.MoveScenario(0, 2))
    assert names(project) == ["B", "C", "A"]
    cmd.apply(project, back)
    assert names(project) == ["A", "B", "C"]


def test_bad_rows_and_bad_scenarios_are_refused() -> None:
    project = three()
    for command in (
        cmd.RemoveScenarios((3,)),
        cmd.RemoveScenarios((1, 1)),
        cmd.MoveScenario(0, 5),
        cmd.InsertScenarios((5,), (Scenario(),)),
        cmd.SetCells((cmd.CellChange(7, "altitude_m", 0, 1),)),
        cmd.SetCells((cmd.CellChange(0, "colour", 0, 1),)),
        cmd.InsertScenarios((0,), (Scenario(altitude_m=-5.0),)),
    ):
        with pytest.raises(cmd.RefusedEdit):
            cmd.apply(project, command)
    assert names(project) == ["A", "B", "C"]


def test_bid_and_name_edits() -> None:
    project = three()
    inverse = cmd.apply(project, cmd.SetBid("hourly_rate", project.bid.hourly_rate, 7_500.0))
    assert project.bid.hourly_rate == 7_500.0
    cmd.apply(project, inverse)
    assert project.bid.hourly_rate == 6_000.0
    with pytest.raises(cmd.RefusedEdit):
        cmd.apply(project, cmd.SetBid("contingency_pct", 10.0, 150.0))
    assert project.bid.contingency_pct == 10.0
    with pytest.raises(cmd.RefusedEdit):
        cmd.apply(project, cmd.SetProjectName(project.name, "  "))
    inverse = cmd.apply(project, cmd.SetProjectName(project.name, "Bid 7"))
    assert project.name == "Bid 7"
    cmd.apply(project, inverse)
    assert project.name == "Untitled project"


FIELD_VALUES = st.sampled_from([
    ("altitude_m", 8_000.0), ("altitude_m", -1.0), ("spacing_m", 30_000.0), ("spacing_m", 5_000.0),
    ("coverage", 4), ("coverage", 1), ("mode", "right-angle"), ("look", "opposite-side"),
    ("sigma_range_m", -3.0), ("sigma_range_m", 3.0), ("reduction", "best-pair"), ("name", ""),
])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2), FIELD_VALUES), min_size=1, max_size=6))
def test_any_edit_is_all_or_nothing_and_undoes_exactly(edits: list) -> None:
    project = three()
    before = copy.deepcopy(project.scenarios)
    cells = {(row, field): value for row, (field, value) in edits}
    command = cmd.set_cells(project, cells)
    try:
        inverse = cmd.apply(project, command)
    except cmd.RefusedEdit:
        assert project.scenarios == before
        return
    for (row, field), value in cells.items():
        assert getattr(project.scenarios[row], field) == value
    cmd.apply(project, inverse)
    assert project.scenarios == before


def test_document_announces_changes_in_runs() -> None:
    document = ProjectDocument(three())
    events: list[tuple] = []
    for name in ("inserting", "inserted", "removing", "removed", "moving", "moved", "cells_changed"):
        getattr(document, name).connect(lambda *args, name=name: events.append((name, *args)))
    inverse = document.execute(cmd.RemoveScenarios((0, 2)))
    assert events == [("removing", 2, 2), ("removed", 2, 2), ("removing", 0, 0), ("removed", 0, 0)]
    assert names(document.project) == ["B"]
    events.clear()
    document.execute(inverse)
    assert events == [("inserting", 0, 0), ("inserted", 0, 0), ("inserting", 2, 2), ("inserted", 2, 2)]
    assert names(document.project) == ["A", "B", "C"]
    events.clear()
    with pytest.raises(cmd.RefusedEdit):
        document.execute(cmd.set_cells(document.project, {(1, "altitude_m"): -5.0}))
    assert events == []
    document.execute(cmd.set_cells(document.project, {(1, "altitude_m"): 7_000.0, (2, "name"): "Z"}))
    assert events == [("cells_changed", [1, 2], {"altitude_m", "name"})]


def test_summary_is_the_core_evaluation_and_matches_the_paper() -> None:
    document = ProjectDocument(load(example_project_path()))
    first = document.scenarios[0]
    assert first.name.startswith("GEMS normal stereo, realistic")
    summary = document.summary(0)
    # Graham 1975, Figure 4 at h = 12 km: about 216 m averaged over the overlap (SPEC §7).
    assert summary.mean_sigma_z_m == pytest.approx(216.0, rel=0.02)
    # d = 15 km rather than W/2: collection W/(4d) = 37/60, reduction 2/4 (SPEC §5).
    assert summary.relative_cost == pytest.approx(37 / 60 + 0.5)
    expected = evaluate(first, summary_resolution(first))
    assert summary.max_sigma_z_m == expected.max_sigma_z_m
    # The table's share is the block's (SPEC §10): lines every 15 km give each point its nearest line at
    # 9–24 km, the part of the 9–31 km region where the pair is closest to the requirement.
    assert summary.share_within_requirement == expected.block.share_within_requirement
    assert summary.stereo_share == 1.0
    assert document.summaries.summary(first, document.project.bid) == summary


def test_a_new_area_of_interest_keeps_the_projects_dem_and_removing_the_block_drops_it():
    # Found trying the app: OK in Edit Area of Interest (or `block` again) silently dropped the terrain.
    from planner_gui.geo.located import make_block
    from planner_gui.project import commands, fileformat
    from planner_gui.resources import resources_dir

    project = fileformat.load(resources_dir() / "examples" / "terrain-jacksboro.json")
    terrain = project.block.extra["terrain"]
    turned = make_block([list(p) for p in project.block.polygon], heading_deg=90.0)
    assert "terrain" not in turned.extra
    commands.apply(project, commands.locate_block(project, turned))
    assert project.block.heading_deg == 90.0 and project.block.extra["terrain"] == terrain
    assert fileformat.loads(fileformat.dumps(project)).block.extra["terrain"] == terrain
    commands.apply(project, commands.locate_block(project, None))
    assert project.block is None
