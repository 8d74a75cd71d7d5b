"""Find Cheapest Plan in a job (SPEC §17: "the search works per block and for the job"): the whole job as
`optimise` searches it, one block as `optimise --block` does, and "Fly these plans" as one undo step."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("PySide6")
pytest.importorskip("pytestqt")

from planner_gui.cli import main  # noqa: E402
from planner_gui.project import commands as cmd  # noqa: E402
from planner_gui.project.bidding import job_bid  # noqa: E402
from planner_gui.resources import example_project_path  # noqa: E402
from planner_gui.qt.search_dialog import EACH_BLOCK, JOB_COLUMNS, Scope  # noqa: E402

pytestmark = pytest.mark.qt

JOB = example_project_path().parent / "job-two-blocks.json"
OPTIONS = ["--modes", "opposite-side,same-side", "--altitude-min", "10000", "--altitude-max", "12000",
           "--altitude-step", "1000", "--max-coverage", "3"]


def open_job_dialog(make_window):
    window = make_window(str(JOB))
    window.select_row(0)
    window.search_action.trigger()
    dialog = window.search_dialog
    for key, box in dialog.mode_boxes.items():
        box.setChecked(key in ("opposite-side", "same-side"))
    return window, dialog


def narrow(dialog):
    """The bounds of `OPTIONS`, typed into the dialog."""
    dialog.altitude_min.setValue(10_000.0)
    dialog.altitude_max.setValue(12_000.0)
    dialog.altitude_step.setValue(1_000.0)
    dialog.max_coverage.setValue(3)


def run_to_the_end(qtbot, dialog):
    dialog.run_button.click()
    assert dialog.running
    qtbot.waitUntil(lambda: not dialog.running, timeout=120_000)


def optimise_json(capsys, *extra):
    capsys.readouterr()
    assert main(["optimise", str(JOB), *OPTIONS, "--json", *extra]) == 0
    return json.loads(capsys.readouterr().out)


def test_a_job_opens_on_the_whole_job_each_block_setting_its_requirement_and_altitudes(make_window):
    window, dialog = open_job_dialog(make_window)
    assert dialog.current_scope() == Scope("job")
    scopes = [dialog.scope.itemData(i) for i in range(dialog.scope.count())]
    assert scopes == [Scope("job"), Scope("block", "North-west block"), Scope("block", "South-east block"),
                      Scope("scenario")]
    for box in (dialog.required, dialog.altitude_min, dialog.altitude_max):
        assert box.text() == EACH_BLOCK
    headers = [dialog.table.horizontalHeaderItem(c).text() for c in range(dialog.table.columnCount())]
    assert headers == list(JOB_COLUMNS) and dialog.add_button.text() == "&Fly these plans"
    bounds = dialog.bounds()
    assert bounds.required_sigma_z_m is None and bounds.altitude_min_m is None and bounds.altitude_max_m is None
    dialog.required.setValue(50.0)  # typed: every block's requirement
    assert dialog.bounds().required_sigma_z_m == 50.0
    dialog.set_scope("scenario")  # the selected scenario's own values come back
    base = window.document.scenarios[0]
    assert dialog.required.value() == base.required_sigma_z_m and dialog.required.specialValueText() == ""
    assert dialog.bounds().altitude_max_m == base.altitude_m


def test_the_whole_job_is_searched_as_optimise_searches_it_and_flown_in_one_undo_step(make_window, qtbot, capsys):
    window, dialog = open_job_dialog(make_window)
    narrow(dialog)
    run_to_the_end(qtbot, dialog)
    found = dialog.found
    assert found is not None and found.project is not None, dialog.summary.text()
    # The same job total and plans as the command line's search with the same bounds.
    expected = optimise_json(capsys)
    assert found.total == pytest.approx(expected["job"]["bid"]["total"], rel=1e-12)
    assert [b.chosen.scenario.name for b in found.blocks] == [b["chosen"]["name"] for b in expected["blocks"]]
    headers = [dialog.table.horizontalHeaderItem(c).text() for c in range(dialog.table.columnCount())]
    assert headers == list(JOB_COLUMNS) and dialog.table.rowCount() == 2
    assert [dialog.table.item(r, 1).text() for r in range(2)] == [b["chosen"]["name"] for b in expected["blocks"]]
    assert f"Job total {found.total:,.0f} USD" in dialog.summary.text()
    assert dialog.add_button.text() == "&Fly these plans" and dialog.add_button.isEnabled()

    before = [s.name for s in window.document.scenarios]
    old_job = window.document.project.job
    steps = window.undo_stack.count()
    assert dialog.add_to_table() is None
    project = window.document.project
    assert window.undo_stack.count() == steps + 1
    assert [s.name for s in project.scenarios][:len(before)] == before
    added = {s.name: s for s in project.scenarios[len(before):]}
    for block, searched in zip(project.job.blocks, found.blocks):
        assert block.scenario in added  # each block flies its searched plan, added to the table
        flown = added[block.scenario]
        assert (flown.mode, flown.altitude_m) == (searched.chosen.scenario.mode, searched.chosen.scenario.altitude_m)
    # The window's project now prices as the search said: the bid recomputed from its sorties.
    assert job_bid(project).bid.total == pytest.approx(found.total, rel=1e-12)
    window.undo_stack.undo()
    assert [s.name for s in window.document.scenarios] == before and window.document.project.job == old_job


def test_one_block_is_searched_as_optimise_block_searches_it(make_window, qtbot, capsys):
    window, dialog = open_job_dialog(make_window)
    dialog.set_scope("block", "South-east block")
    narrow(dialog)
    run_to_the_end(qtbot, dialog)
    assert dialog.found is None and dialog.result is not None and dialog.result.best is not None
    expected = optimise_json(capsys, "--block", "South-east block")
    assert dialog.result.best.scenario.name == expected["best"]["name"]
    assert dialog.result.best.bid_total == pytest.approx(expected["best"]["bid_total"], rel=1e-12)
    assert dialog.add_button.text() == "&Add to table"
    count = len(window.document)
    assert dialog.add_to_table() is None and len(window.document) > count
    # Fly on the block: the cheapest plan added and flown on the block searched, the other block unchanged.
    assert dialog.fly_block_button.isEnabled()
    other = window.document.project.job.blocks[0]
    steps = window.undo_stack.count()
    assert dialog.fly_on_block() is None and window.undo_stack.count() == steps + 1
    job = window.document.project.job
    flown = next(s for s in window.document.scenarios if s.name == job.blocks[1].scenario)
    assert job.blocks[1].name == "South-east block" and job.blocks[0] == other
    assert (flown.mode, flown.altitude_m, flown.spacing_m) == (dialog.result.best.scenario.mode,
                                                               dialog.result.best.scenario.altitude_m,
                                                               dialog.result.best.scenario.spacing_m)
    assert not dialog.fly_block_button.isEnabled()


def test_edits_made_while_the_dialog_was_open_are_kept_and_a_changed_job_is_refused(make_window, qtbot):
    window, dialog = open_job_dialog(make_window)
    narrow(dialog)
    run_to_the_end(qtbot, dialog)
    assert dialog.found is not None
    assert window.editor.submit(cmd.SetProjectName(window.document.project.name, "Renamed while searching")) is None
    assert dialog.add_to_table() is None
    assert window.document.project.name == "Renamed while searching"
    window.undo_stack.undo()
    job = window.document.project.job
    one_block = type(job)(**{**job.__dict__, "blocks": job.blocks[:1]})
    assert window.editor.submit(cmd.SetJob(job, one_block)) is None
    count, steps = len(window.document), window.undo_stack.count()
    refused = dialog.add_to_table()
    assert refused is not None and "Cannot fly these plans" in dialog.summary.text()
    assert "changed since the search" in dialog.summary.text() and "run the search again" in dialog.summary.text()
    assert len(window.document) == count and window.undo_stack.count() == steps


def test_cancelling_a_job_search_keeps_the_previous_runs_plans(make_window, qtbot):
    window, dialog = open_job_dialog(make_window)
    narrow(dialog)
    run_to_the_end(qtbot, dialog)
    first = dialog.found
    dialog.altitude_step.setValue(250.0)
    dialog.run_button.click()
    dialog.run_button.click()  # Cancel
    qtbot.waitUntil(lambda: not dialog.running, timeout=60_000)
    assert dialog.summary.text().startswith("Cancelled: the plans of the previous run are kept")
    assert dialog.found is first and dialog.table.rowCount() == 2 and dialog.add_button.isEnabled()


def test_fly_refuses_plans_chosen_before_a_blocks_scenario_or_the_bid_changed(make_window, qtbot):
    window, dialog = open_job_dialog(make_window)
    narrow(dialog)
    run_to_the_end(qtbot, dialog)
    flown = window.document.project.job.blocks[0].scenario
    row = [s.name for s in window.document.scenarios].index(flown)
    assert window.editor.submit(cmd.set_cells(window.document.project, {(row, "required_sigma_z_m"): 20.0})) is None
    count, steps = len(window.document), window.undo_stack.count()
    assert dialog.add_to_table() is not None
    assert "changed since the search" in dialog.summary.text() and "job = empty" not in dialog.summary.text()
    assert len(window.document) == count and window.undo_stack.count() == steps
    window.undo_stack.undo()  # the scenario as searched again: the plans can be flown
    bid = window.document.project.bid
    assert window.editor.submit(cmd.SetBid("reduction_rate_per_km2", bid.reduction_rate_per_km2,
                                           10 * bid.reduction_rate_per_km2)) is None
    assert dialog.add_to_table() is not None and len(window.document) == count
    window.undo_stack.undo()
    assert dialog.add_to_table() is None and not dialog.add_button.isEnabled()  # flown once
    flown_project = (list(window.document.scenarios), window.document.project.job)
    window.undo_stack.undo()
    window.undo_stack.redo()
    assert (list(window.document.scenarios), window.document.project.job) == flown_project


def test_a_block_without_a_plan_shows_no_figures_of_an_earlier_run(make_window, qtbot):
    window, dialog = open_job_dialog(make_window)
    narrow(dialog)
    run_to_the_end(qtbot, dialog)
    dialog.required.setValue(1.0)  # every block: no plan meets 1 m
    run_to_the_end(qtbot, dialog)
    assert dialog.found.project is None and not dialog.add_button.isEnabled()
    for row in range(dialog.table.rowCount()):
        assert dialog.table.item(row, 1).text().startswith("no plan")
        assert all(dialog.table.item(row, c) is None for c in range(2, dialog.table.columnCount()))


def test_another_scope_takes_the_plans_away_and_each_keeps_its_typed_bounds(make_window, qtbot):
    window, dialog = open_job_dialog(make_window)
    narrow(dialog)
    dialog.required.setValue(40.0)
    run_to_the_end(qtbot, dialog)
    assert dialog.found is not None and dialog.add_button.isEnabled()
    dialog.set_scope("block", "South-east block")
    # The whole job's plans are gone: the button cannot fly them under the block's name.
    assert dialog.found is None and dialog.table.rowCount() == 0 and not dialog.add_button.isEnabled()
    assert dialog.add_button.text() == "&Add to table"
    assert dialog.required.value() == 40.0 and dialog.altitude_max.value() == 12_000.0  # a job's, shared
    dialog.set_scope("scenario")
    base = window.document.scenarios[0]
    assert dialog.required.value() == base.required_sigma_z_m  # the scenario's own
    dialog.altitude_max.setValue(11_000.0)
    dialog.set_scope("job")
    assert dialog.required.value() == 40.0 and dialog.bounds().altitude_max_m == 12_000.0
    dialog.set_scope("scenario")
    assert dialog.altitude_max.value() == 11_000.0  # typed there, kept there


def test_the_search_list_follows_the_jobs_blocks_and_is_held_while_a_run_goes(make_window, qtbot):
    import dataclasses

    window, dialog = open_job_dialog(make_window)
    job = window.document.project.job
    renamed = dataclasses.replace(job, blocks=(job.blocks[0], dataclasses.replace(job.blocks[1], name="SE")))
    assert window.editor.submit(cmd.SetJob(job, renamed)) is None
    scopes = [dialog.scope.itemData(i) for i in range(dialog.scope.count())]
    assert Scope("block", "SE") in scopes and Scope("block", "South-east block") not in scopes
    window.undo_stack.undo()
    assert Scope("block", "South-east block") in [dialog.scope.itemData(i) for i in range(dialog.scope.count())]
    narrow(dialog)
    dialog.run_button.click()
    assert not dialog.scope.isEnabled()
    qtbot.waitUntil(lambda: not dialog.running, timeout=120_000)
    assert dialog.scope.isEnabled()


def test_a_one_block_job_and_its_currency_are_worded_as_the_project_has_them(make_window, qtbot, tmp_path):
    import dataclasses

    from planner_gui.project import fileformat

    project = fileformat.load(JOB)
    project.job = dataclasses.replace(project.job, blocks=project.job.blocks[:1])
    path = tmp_path / "one-block.json"
    fileformat.save(project, path)
    window = make_window(str(path))
    window.select_row(0)
    assert window.editor.submit(cmd.SetBid("currency", "USD", "EUR")) is None
    window.search_action.trigger()
    dialog = window.search_dialog
    for key, box in dialog.mode_boxes.items():
        box.setChecked(key in ("opposite-side", "same-side"))
    assert dialog.scope.itemText(0) == "The whole job: its 1 block, the job's bid decides"
    narrow(dialog)
    run_to_the_end(qtbot, dialog)
    assert " over 1 block in " in dialog.summary.text() and "EUR" in dialog.summary.text()
    assert "USD" not in dialog.summary.text()
    assert dialog.add_to_table() is None
    assert "Added 1 plan to the table and set it on its block" in dialog.summary.text()
