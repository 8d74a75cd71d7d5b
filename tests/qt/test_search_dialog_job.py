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
