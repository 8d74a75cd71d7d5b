"""Find Cheapest Plan over a DEM: the dialog re-checks the ranked plans over the terrain as `optimise` does.

The expected figures come from the search and `over_terrain` called here on the same project and bounds,
not from the dialog.
"""

from __future__ import annotations

import shutil

import pytest

pytest.importorskip("PySide6")
pytest.importorskip("pytestqt")

from planner_gui.core.plan_error import PlanError  # noqa: E402
from planner_gui.project.fileformat import load  # noqa: E402
from planner_gui.project.terrain import project_dem  # noqa: E402
from planner_gui.qt.search_dialog import COLUMNS  # noqa: E402
from planner_gui.resources import resources_dir  # noqa: E402
from planner_gui.search.optimiser import search  # noqa: E402
from planner_gui.search.terrain import over_terrain  # noqa: E402
from planner_gui.textformat import percent  # noqa: E402

pytestmark = pytest.mark.qt

EXAMPLES = resources_dir() / "examples"
RUN_TIMEOUT_MS = 120_000


@pytest.fixture
def terrain_project(tmp_path):
    shutil.copytree(EXAMPLES / "terrain", tmp_path / "terrain")
    path = tmp_path / "terrain-jacksboro.json"
    shutil.copy(EXAMPLES / "terrain-jacksboro.json", path)
    return path


def open_dialog(window):
    window.select_row(0)
    window.search_action.trigger()
    return window.search_dialog


def run_to_the_end(qtbot, dialog):
    dialog.run_button.click()
    assert dialog.running
    qtbot.waitUntil(lambda: not dialog.running, timeout=RUN_TIMEOUT_MS)


def flat_and_over_the_dem(path, bounds):
    """The search and its re-check over the DEM, computed here without the dialog."""
    project = load(path)
    flat = search(project.scenarios[0], project.bid, bounds, block=project.block)
    return flat, over_terrain(flat, project.block, project_dem(project, path, whole=True), project.bid.run_in_m)


def cell_texts(dialog, row):
    return [dialog.table.item(row, column).text() for column in range(dialog.table.columnCount())]


def header_texts(dialog):
    return [dialog.table.horizontalHeaderItem(c).text() for c in range(dialog.table.columnCount())]


def test_the_dialog_ranks_over_the_dem_as_over_terrain_does(make_window, qtbot, terrain_project):
    window = make_window(terrain_project)
    dialog = open_dialog(window)
    run_to_the_end(qtbot, dialog)
    flat, expected = flat_and_over_the_dem(terrain_project, dialog.bounds())
    result = dialog.result
    # The terrain drops the flat search's best: the dialog shows the DEM's best, not the flat one.
    assert expected.best.scenario != flat.best.scenario and expected.binding == "terrain"
    assert result.best.scenario == expected.best.scenario
    assert result.best.bid_total == pytest.approx(expected.best.bid_total, rel=1e-12)
    assert result.best.terrain == expected.best.terrain
    assert [p.scenario for p in result.plans] == [p.scenario for p in expected.plans]
    assert [p.scenario for p in result.pareto] == [p.scenario for p in expected.pareto]
    # The table shows the figures over the DEM, the best first.
    headers = header_texts(dialog)
    assert "LE90 (m)\nover the DEM" in headers and "Within req.\nover the DEM" in headers
    figures = expected.best.terrain
    row = dict(zip(headers, cell_texts(dialog, 0)))
    assert row["Plan"] == expected.best.scenario.name
    assert row["Within req.\nover the DEM"] == percent(figures.share_within_requirement)
    assert row["Mean σz (m)\nover the DEM"] == f"{figures.mean_sigma_z_m:.1f}"
    assert row["LE90 (m)\nover the DEM"] == f"{figures.le90_m:.1f}"
    assert (row["Shadow"], row["Layover"], row["No stereo"]) == (
        percent(figures.share_shadow), percent(figures.share_layover), percent(figures.share_no_stereo))
    # What binds names the terrain and the cheaper plan it dropped.
    summary = dialog.summary.text()
    assert expected.binding_words in summary and flat.best.scenario.name in summary
    assert "jacksboro.asc" in summary and dialog.add_button.isEnabled()


def test_progress_goes_through_the_search_then_the_dem_and_the_ui_keeps_turning(make_window, qtbot,
                                                                                  terrain_project):
    from PySide6.QtCore import QTimer

    window = make_window(terrain_project)
    dialog = open_dialog(window)
    assert dialog.dem_path == terrain_project.parent / "terrain" / "jacksboro.asc"
    events = []
    dialog._relay.phase.connect(lambda text: events.append(text))
    dialog._relay.progress.connect(events.append)
    ticks = QTimer()
    ticks.setInterval(20)
    ticks.timeout.connect(lambda: events.append("tick"))
    dialog._relay.phase.connect(lambda _text: ticks.start())
    run_to_the_end(qtbot, dialog)
    ticks.stop()
    reading = events.index("Reading jacksboro.asc…")
    phase = events.index("Checking the cheapest plans over jacksboro.asc…")
    assert reading < phase
    before = [e for e in events[:phase] if isinstance(e, float)]
    after = [e for e in events[phase + 1:] if isinstance(e, float)]
    assert before and max(before) <= 0.5 and after and min(after) >= 0.5
    assert before + after == sorted(before + after)
    # The check over the DEM moves the bar before its end (issue 24, item 8), and ends it at 1.
    assert any(0.5 < e < 1.0 for e in after) and after[-1] == 1.0
    assert dialog.progress.value() == 1000
    # The event loop ran while the DEM was checked (a check on the UI thread would give no tick).
    assert events.count("tick") >= 5


def test_cancel_in_the_terrain_phase_stops_it_and_the_dialog_runs_again(make_window, qtbot, terrain_project):
    window = make_window(terrain_project)
    dialog = open_dialog(window)
    cancelled_at = []

    def cancel_once(_text):
        if not cancelled_at:
            cancelled_at.append(dialog.progress.value())
            dialog.run_button.click()  # Cancel

    dialog._relay.phase.connect(cancel_once)
    run_to_the_end(qtbot, dialog)
    assert cancelled_at and cancelled_at[0] <= 500  # the flat search was done, the DEM's check was not
    assert dialog.summary.text().startswith("Cancelled")
    assert dialog.result is None and dialog.table.rowCount() == 0 and not dialog.add_button.isEnabled()
    assert dialog.wait(5_000) and dialog.run_button.text() == "&Run"  # the thread ends just after its last signal
    dialog._relay.phase.disconnect(cancel_once)
    run_to_the_end(qtbot, dialog)  # usable: the next run goes to the end
    _flat, expected = flat_and_over_the_dem(terrain_project, dialog.bounds())
    assert dialog.result.best.scenario == expected.best.scenario


@pytest.mark.parametrize("closing", ["dialog", "window"])
def test_closing_in_the_terrain_phase_cancels_and_joins(make_window, qtbot, terrain_project, closing):
    window = make_window(terrain_project)
    dialog = open_dialog(window)
    dialog.run_button.click()
    # The phase's words on screen, not a waitSignal on the relay: it is emitted twice in a row from the
    # worker (reading the DEM, then checking), and pytest-qt's blocker crashed on the second queued call.
    qtbot.waitUntil(lambda: "Reading" in dialog.summary.text() or "Checking" in dialog.summary.text(),
                    timeout=RUN_TIMEOUT_MS)
    (dialog if closing == "dialog" else window).close()
    assert dialog.wait(0)  # the worker has stopped, nothing left running at exit
    assert not dialog.isVisible()


def cropped_dem(folder):
    """The Jacksboro DEM's northern 150 rows only: the block's southern part is off it."""
    lines = (folder / "jacksboro.asc").read_text().splitlines()
    header = dict(line.split() for line in lines[:6])
    rows, keep, cell = int(header["nrows"]), 150, float(header["cellsize"])
    header["nrows"] = str(keep)
    header["yllcorner"] = repr(float(header["yllcorner"]) + (rows - keep) * cell)
    (folder / "jacksboro.asc").write_text("\n".join([*(f"{k} {v}" for k, v in header.items()), *lines[6:6 + keep]]))


@pytest.mark.parametrize("damage", ["missing", "cropped"])
def test_a_dem_that_cannot_be_used_keeps_the_flat_plans_and_says_why(make_window, qtbot, terrain_project,
                                                                     damage):
    folder = terrain_project.parent / "terrain"
    if damage == "missing":
        shutil.rmtree(folder)
    else:
        cropped_dem(folder)
    window = make_window(terrain_project)
    dialog = open_dialog(window)
    run_to_the_end(qtbot, dialog)
    project = load(terrain_project)
    flat = search(project.scenarios[0], project.bid, dialog.bounds(), block=project.block)
    with pytest.raises(PlanError) as refusal:
        over_terrain(flat, project.block, project_dem(project, terrain_project), project.bid.run_in_m)
    said = f"Not re-checked over the terrain (ranked on the flat block): {refusal.value.message.rstrip('.')}. "
    assert said in dialog.summary.text()
    assert [p.scenario for p in dialog.result.plans] == [p.scenario for p in flat.plans]
    assert dialog.result.best.terrain is None and dialog.add_button.isEnabled()
    assert header_texts(dialog) == list(COLUMNS)
