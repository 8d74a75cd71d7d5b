"""The app end to end: views follow edits, the chart selects rows, export, help, screenshot."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("PySide6")
pytest.importorskip("pytestqt")

from PySide6.QtCore import Qt  # noqa: E402
from PySide6.QtGui import QImage  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from planner_gui.core.evaluation import evaluate  # noqa: E402
from planner_gui.project.scenario import Scenario  # noqa: E402

pytestmark = pytest.mark.qt


def wait_for_scenario(qtbot, panel, scenario: Scenario) -> None:
    qtbot.waitUntil(lambda: panel.data is not None and panel.data.scenario == scenario, timeout=10_000)


def test_the_heatmap_follows_an_edit_with_the_cores_values(window, qtbot) -> None:
    panel = window.views_panel
    panel.set_heatmap_extent("region")  # the paper's overlap (the block: tests/qt/test_block_heatmap.py)
    model = window.model
    window.table.setCurrentIndex(model.index(0, 0))
    wait_for_scenario(qtbot, panel, model.scenario(0))
    # Graham 1975 Figure 4, realistic: about 216 m over the overlap (SPEC §7).
    assert float(np.mean(panel.heatmap.image_data())) == pytest.approx(216.0, rel=0.02)

    assert model.setData(model.index(0, model.column_of("altitude_m")), "9 km")
    expected = Scenario.create(
        name="GEMS normal stereo, realistic (Fig. 4)", altitude_m=9_000.0, spacing_m=15_000.0,
        sigma_range_m=15.0, sigma_across_m=30.0, sigma_vertical_m=30.0,
        combination="paper",  # the example's Figure 4 row reproduces the paper (SPEC §16)
    )
    wait_for_scenario(qtbot, panel, expected)
    core = evaluate(expected, panel.resolution_for(expected)).sigma_z_m
    shown = panel.heatmap.image_data()
    assert shown.shape == (1, core.size)  # a parallel strip: one row across track
    np.testing.assert_allclose(shown[0], core.astype(np.float32), rtol=1e-6)

    # A right-angle row shows the 2-D field of Equation 11.
    right_angle = next(r for r in range(model.rowCount()) if model.scenario(r).mode == "right-angle")
    window.select_row(right_angle)
    scenario = model.scenario(right_angle)
    wait_for_scenario(qtbot, panel, scenario)
    core = evaluate(scenario, panel.resolution_for(scenario)).sigma_z_m
    np.testing.assert_allclose(panel.heatmap.image_data(), core.astype(np.float32), rtol=1e-6)


def test_the_views_do_not_redraw_a_refused_edit(window, qtbot) -> None:
    panel = window.views_panel
    model = window.model
    window.table.setCurrentIndex(model.index(0, 0))
    wait_for_scenario(qtbot, panel, model.scenario(0))
    before = panel.heatmap.image_data().copy()
    assert not model.setData(model.index(0, model.column_of("altitude_m")), "-2 km")
    qtbot.wait(50)
    np.testing.assert_array_equal(panel.heatmap.image_data(), before)
    assert "Refused" in window.statusBar().currentMessage()


def test_clicking_a_point_of_the_cost_chart_selects_its_row(window, qtbot) -> None:
    chart = window.cost_chart
    qtbot.waitUntil(lambda: len(chart.points) == window.model.rowCount())
    # The table's computed columns come from its worker: the chart's points once they are in.
    qtbot.waitUntil(lambda: all(math.isfinite(p.bid_total) for p in chart.points), timeout=20_000)
    first = window.document.summary(0)
    shown = chart.points[0]
    assert (shown.name, shown.mean_sigma_z_m, shown.bid_total, shown.share_within_requirement) == (
        window.model.scenario(0).name, first.mean_sigma_z_m, first.bid_total, first.share_within_requirement)
    assert chart.axis == "bid_total"  # money by default
    chart.scenario_clicked.emit(6)
    assert window.current_row() == 6
    qtbot.waitUntil(lambda: chart.selected == 6)


def test_export_bid_writes_a_workbook_off_the_ui_thread(window, qtbot, dialogs, tmp_path: Path) -> None:
    target = tmp_path / "bid.xlsx"
    assert window.export_bid(str(target))
    qtbot.waitUntil(lambda: "Exported" in window.statusBar().currentMessage()
                    or bool(dialogs.errors), timeout=60_000)
    assert not dialogs.errors
    assert target.stat().st_size > 0
    from openpyxl import load_workbook

    assert load_workbook(target).sheetnames


def test_export_problems_are_reported_not_raised(window, qtbot, dialogs, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "planner_gui.export.excel", None)  # as if the module were missing
    assert not window.export_bid(str(tmp_path / "bid.xlsx"))
    assert dialogs.errors[-1][0] == "Excel export is not available"
    monkeypatch.undo()
    assert window.export_bid(str(tmp_path / "no-such-folder" / "bid.xlsx"))
    qtbot.waitUntil(lambda: len(dialogs.errors) == 2, timeout=60_000)
    assert dialogs.errors[-1][0] == "Cannot export the bid"


def test_help_lists_the_equations_and_assumptions(window) -> None:
    from planner_gui.qt.help import ABOUT_HTML, HelpDialog

    text = HelpDialog(window).browser.toPlainText()
    for needle in ("Equation 3", "Equation 11", "1/σz² = Σ 1/σ", "independent", "same ground swath",
                   "n = 4", "Relative cost", "Table 1"):
        assert needle in text
    assert "Graham" in ABOUT_HTML and "1975" in ABOUT_HTML and "41(9)" in ABOUT_HTML


def test_standard_shortcuts_are_bound(window) -> None:
    from PySide6.QtGui import QKeySequence

    keys = QKeySequence.StandardKey
    assert window.undo_action.shortcut() == QKeySequence(keys.Undo)
    assert window.save_action.shortcut() == QKeySequence(keys.Save)
    assert window.open_action.shortcut() == QKeySequence(keys.Open)
    assert window.table.copy_action.shortcut() == QKeySequence(keys.Copy)
    assert window.table.paste_action.shortcut() == QKeySequence(keys.Paste)


def test_screenshot_from_run_app_uses_the_running_application(qapp, tmp_path: Path) -> None:
    from planner_gui.qt.app import run_app
    from planner_gui.resources import example_project_path

    target = tmp_path / "shot.png"
    assert run_app(example_project_path(), screenshot=target) == 0
    assert QApplication.instance() is qapp
    image = QImage(str(target))
    assert image.width() >= 1400 and image.height() >= 900
    # Not blank: many colours (the heatmap's colour map alone has dozens).
    small = image.scaled(400, 250).convertToFormat(QImage.Format.Format_RGB32)
    colours = {small.pixel(x, y) for x in range(small.width()) for y in range(small.height())}
    assert len(colours) > 200


@pytest.mark.slow
def test_the_command_line_screenshot(tmp_path: Path) -> None:
    target = tmp_path / "cli.png"
    environment = dict(os.environ, QT_QPA_PLATFORM="offscreen", PLANNER_GUI_STATE_DIR=str(tmp_path / "state"))
    result = subprocess.run([sys.executable, "-m", "planner_gui", "--screenshot", str(target)],
                            capture_output=True, text=True, timeout=120, env=environment)
    assert result.returncode == 0, result.stderr
    image = QImage(str(target))
    assert image.width() >= 1400 and image.height() >= 900


@pytest.mark.slow
def test_the_screenshot_of_a_terrain_project_shows_its_map_evaluated_in_the_child_process(tmp_path: Path) -> None:
    """The window evaluates over the DEM in a process of its own (issue 24); the picture waits for the map,
    whose figures are those of the same scenario evaluated here, in this process's thread."""
    import re
    import shutil

    from planner_gui.project import fileformat
    from planner_gui.project.terrain import TerrainFigureCache
    from planner_gui.resources import resources_dir

    examples = resources_dir() / "examples"
    shutil.copytree(examples / "terrain", tmp_path / "terrain")
    project_path = tmp_path / "terrain-jacksboro.json"
    shutil.copy(examples / "terrain-jacksboro.json", project_path)
    target = tmp_path / "terrain.png"
    environment = dict(os.environ, QT_QPA_PLATFORM="offscreen", PLANNER_GUI_STATE_DIR=str(tmp_path / "state"))
    result = subprocess.run([sys.executable, "-m", "planner_gui", "--screenshot", str(target), str(project_path)],
                            capture_output=True, text=True, timeout=120, env=environment)
    assert result.returncode == 0, result.stderr
    found = re.search(r"terrain: mean σz ([0-9.]+) m, LE90 ([0-9.]+) m", result.stdout)
    assert found, result.stdout
    figures = TerrainFigureCache().compute(fileformat.load(project_path), project_path, 0).figures
    assert float(found.group(1)) == pytest.approx(figures.mean_sigma_z_m, abs=0.051)
    assert float(found.group(2)) == pytest.approx(figures.le90_m, abs=0.051)
    assert QImage(str(target)).width() >= 1400


@pytest.mark.parametrize("content", [None, "{not json"])
def test_screenshot_of_a_missing_or_broken_file_exits_1_without_a_dialog(tmp_path: Path, content) -> None:
    project = tmp_path / "project.json"
    if content is not None:
        project.write_text(content)
    environment = dict(os.environ, QT_QPA_PLATFORM="offscreen", PLANNER_GUI_STATE_DIR=str(tmp_path / "state"))
    result = subprocess.run([sys.executable, "-m", "planner_gui", "--screenshot", str(tmp_path / "s.png"),
                             str(project)], capture_output=True, text=True, timeout=60, env=environment)
    assert result.returncode == 1
    errors = [line for line in result.stderr.splitlines() if line.startswith("planner-gui:")]
    assert len(errors) == 1 and "Cannot open the project" in errors[0] and str(project) in errors[0]
    assert not (tmp_path / "s.png").exists()


@pytest.mark.slow
def test_screenshot_works_with_no_platform_set_and_no_display(tmp_path: Path) -> None:
    environment = {k: v for k, v in os.environ.items() if k not in ("QT_QPA_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")}
    environment["PLANNER_GUI_STATE_DIR"] = str(tmp_path / "state")
    target = tmp_path / "s.png"
    result = subprocess.run([sys.executable, "-m", "planner_gui", "--screenshot", str(target)],
                            capture_output=True, text=True, timeout=120, env=environment)
    assert result.returncode == 0, result.stderr
    assert QImage(str(target)).width() >= 1400


def test_the_default_layout_fits_a_long_name_and_every_column(window, qtbot) -> None:
    from planner_gui.qt.app import SCREENSHOT_SIZE

    panel, chart = window.views_panel, window.cost_chart
    window.resize(*SCREENSHOT_SIZE)
    window.show()
    qtbot.waitExposed(window)
    long_row = 5  # "Table 2, realistic, h 12 km, n = 4, all data"
    window.select_row(long_row)
    wait_for_scenario(qtbot, panel, window.model.scenario(long_row))
    qtbot.wait(50)
    # The one-line summary wraps; it never makes the panel (and the window) wider.
    assert panel.minimumSizeHint().width() < 400
    assert window.width() == SCREENSHOT_SIZE[0]
    # The cost chart fits its dock: the plot is no wider than the view that shows it.
    assert chart.plot.sceneBoundingRect().width() <= chart.plot_widget.viewport().width() + 1
    # Every column is visible at 1600 px, and the Name column tells n = 3 all data from n = 3 most accurate.
    table = window.table
    total = sum(table.columnWidth(c) for c in range(window.model.columnCount()))
    # The two columns of SPEC §15 (combination, rigorous mean σz), the requirement's source (issue 12), the
    # client's offer (SPEC §21), the Earth (SPEC §16, §20) and the terrain's share (SPEC §12, hidden without a
    # DEM) come after the bid total and may scroll.
    extra = [c for c, column in enumerate(window.model.columns) if column.extra]
    assert [window.model.columns[c].key for c in extra] == ["combination", "rigorous_mean_sigma_z_m",
                                                            "requirement_source", "offer_to_client", "earth",
                                                            "terrain_share_within_requirement"]
    assert table.isColumnHidden(window.model.column_of("terrain_share_within_requirement"))
    assert min(extra) == window.model.column_of("bid_total") + 1
    assert total - sum(table.columnWidth(c) for c in extra) <= table.viewport().width()
    metrics = table.fontMetrics()
    assert metrics.horizontalAdvance("Table 2, realistic, h 12 km, n = 3, all data") + 6 <= table.columnWidth(0)
    assert window.model.headerData(window.model.column_of("required_sigma_z_m"), Qt.Orientation.Horizontal) \
        == "Required\nσz (m)"


def test_export_bid_can_be_cancelled_and_then_writes_nothing(window, qtbot, tmp_path: Path) -> None:
    # Issue 24, item 8: a 20 s export behind a "0 %" box with no Cancel.
    target = tmp_path / "bid.xlsx"
    assert window.export_bid(str(target))
    window.export_job.box.canceled.emit()  # as the dialog's Cancel button does
    qtbot.waitUntil(lambda: not window.export_job.running, timeout=60_000)
    qtbot.waitUntil(lambda: "cancelled" in window.statusBar().currentMessage(), timeout=10_000)
    assert not target.exists()
    assert not list(tmp_path.glob("*.xlsx*"))  # no partial or temporary file left
