"""The scenario table model: Qt's model contract, edits, refusals, computed columns."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("PySide6")
pytest.importorskip("pytestqt")

from PySide6.QtCore import Qt  # noqa: E402

from planner_gui.core.evaluation import evaluate  # noqa: E402
from planner_gui.project.fileformat import load  # noqa: E402
from planner_gui.project.scenario import Scenario  # noqa: E402
from planner_gui.project.table import ProjectDocument, summary_resolution  # noqa: E402
from planner_gui.qt.models.scenario_table import VALUE_ROLE, ScenarioTableModel  # noqa: E402
from planner_gui.qt.models.undo import ProjectEditor  # noqa: E402
from planner_gui.resources import example_project_path  # noqa: E402

pytestmark = pytest.mark.qt


@pytest.fixture
def model(qtbot) -> ScenarioTableModel:
    editor = ProjectEditor(ProjectDocument(load(example_project_path())))
    return ScenarioTableModel(editor)


def cell(model: ScenarioTableModel, row: int, key: str):
    """The cell; its row's computed columns in the cache first (they are computed in a worker)."""
    if model.columns[model.column_of(key)].computed:
        model.summary(row)
        assert model.wait_summaries()
    return model.index(row, model.column_of(key))


def test_the_computed_columns_wait_for_the_worker_and_never_compute_in_data(qtbot, monkeypatch,
                                                                           model: ScenarioTableModel) -> None:
    # Issue 24, item 16: data() evaluated a scenario on the UI thread on a cache miss (21–41 ms a row).
    import threading

    from planner_gui.project import table

    threads = []
    original = table.evaluate

    def recorded(*args, **kwargs):
        threads.append(threading.current_thread())
        return original(*args, **kwargs)

    monkeypatch.setattr(table, "evaluate", recorded)
    column = model.column_of("mean_sigma_z_m")
    with qtbot.waitSignal(model.dataChanged):
        assert model.setData(model.index(0, model.column_of("altitude_m")), "11 km")
    assert model.index(0, column).data() == "…"
    assert math.isnan(model.index(0, column).data(VALUE_ROLE))
    assert threading.main_thread() not in threads
    with qtbot.waitSignal(model.summaries_ready, timeout=20_000):
        pass
    expected = evaluate(model.scenario(0), summary_resolution(model.scenario(0))).mean_sigma_z_m
    assert model.index(0, column).data(VALUE_ROLE) == pytest.approx(expected, rel=1e-12)
    assert threads and threading.main_thread() not in threads


def test_a_pending_row_asks_the_worker_once_until_it_stores_a_summary(monkeypatch, model) -> None:
    # Issue 24, item 16: while a row was computed, each of its cells (each paint, each role) copied the project
    # and hashed the key again: ~0.1 s of the UI thread while a DEM project opened.
    asked = []
    monkeypatch.setattr(model.summaries, "get", lambda key, compute: asked.append(key) and None)
    for _ in range(5):
        assert model.summary(0) is None
    assert len(asked) == 1
    model.summaries.stored += 1  # the worker stored a summary (perhaps this row's): ask again, once
    for _ in range(5):
        assert model.summary(0) is None
    assert len(asked) == 2


def test_the_model_keeps_qts_contract(qtmodeltester, model: ScenarioTableModel) -> None:
    qtmodeltester.check(model, force_py=True)
    assert model.rowCount() == 29
    # Structural changes keep it too.
    model.set_cells({(0, model.column_of("altitude_m")): "11 km"})
    model.set_cells({(29, 0): "Pasted below the end"}, new_scenarios=1)
    assert model.rowCount() == 30
    qtmodeltester.check(model, force_py=True)


def test_the_first_row_reads_the_papers_figure_4(model: ScenarioTableModel) -> None:
    # Graham 1975 Figure 4 (d = 15 km, h = 12 km, realistic): about 216 m over the overlap (SPEC §7).
    assert cell(model, 0, "mean_sigma_z_m").data(VALUE_ROLE) == pytest.approx(216.0, rel=0.02)
    assert cell(model, 0, "mean_sigma_z_m").data() == "216"
    assert cell(model, 0, "altitude_m").data() == "12,000"
    assert cell(model, 0, "altitude_m").data(Qt.ItemDataRole.EditRole) == "12000"


def test_editing_a_cell_updates_the_computed_columns_to_the_core_values(qtbot, model: ScenarioTableModel) -> None:
    with qtbot.waitSignal(model.dataChanged):
        assert model.setData(cell(model, 0, "altitude_m"), "10 km")
    expected = Scenario.create(
        name="independent", altitude_m=10_000.0, near_range_m=9_000.0, swath_m=37_000.0, spacing_m=15_000.0,
        coverage=2, sigma_range_m=15.0, sigma_across_m=30.0, sigma_vertical_m=30.0, sigma_ortho_deg=0.1,
        required_sigma_z_m=100.0, combination="paper",  # row 0 reproduces the paper's Figure 4 (SPEC §16)
    )
    core = evaluate(expected, summary_resolution(expected))
    assert model.scenario(0).altitude_m == 10_000.0
    assert cell(model, 0, "mean_sigma_z_m").data(VALUE_ROLE) == pytest.approx(core.mean_sigma_z_m, rel=1e-12)
    assert cell(model, 0, "max_sigma_z_m").data(VALUE_ROLE) == pytest.approx(core.max_sigma_z_m, rel=1e-12)
    # SPEC §16: the block figures are over the project's own block (the example's 100 × 60 km).
    block = core.block_over(load(example_project_path()).bid.block)
    assert cell(model, 0, "share_within_requirement").data(VALUE_ROLE) == block.share_within_requirement
    assert cell(model, 0, "stereo_share").data(VALUE_ROLE) == block.stereo_share
    assert cell(model, 0, "relative_cost").data(VALUE_ROLE) == pytest.approx(core.relative_cost.total)
    # Lower flight over the same swath is worse (the paper's 6 km rows).
    assert core.mean_sigma_z_m > 216.0


def test_an_invalid_edit_is_refused_with_the_reason_and_the_old_value_kept(qtbot, model: ScenarioTableModel) -> None:
    index = cell(model, 3, "spacing_m")  # n = 3 at 12,333 m: (n − 1)·d must stay below 37 km
    old = model.scenario(3)
    with qtbot.waitSignal(model.edit_refused) as refused:
        assert model.setData(index, "20 km") is False
    row, column, message = refused.args
    assert (row, column) == (3, model.column_of("spacing_m"))
    # The column's title and a tidy number, not the file's field name and a raw float.
    assert message.startswith("Scenario 4: Spacing (m) = 20,000: ") and "swath" in message
    assert "spacing_m" not in message and "20000.0" not in message
    assert model.scenario(3) == old
    assert index.data(Qt.ItemDataRole.EditRole) == "12333.333"
    assert index.data(Qt.ItemDataRole.ToolTipRole) == f"Refused: {message}"
    assert index.data(Qt.ItemDataRole.BackgroundRole) is not None
    assert not model.editor.undo_stack.canUndo()
    # The next accepted edit clears the mark.
    assert model.setData(index, "12 km")
    assert "Refused" not in (index.data(Qt.ItemDataRole.ToolTipRole) or "")


@pytest.mark.parametrize("text", ["twelve", "12 deg", "", "nan", "1e400"])
def test_garbage_never_changes_anything(model: ScenarioTableModel, text: str) -> None:
    before = list(model.document.scenarios)
    assert model.setData(cell(model, 0, "altitude_m"), text) is False
    assert model.document.scenarios == before


def test_computed_columns_are_read_only_and_look_different(model: ScenarioTableModel) -> None:
    computed = cell(model, 0, "mean_sigma_z_m")
    typed = cell(model, 0, "altitude_m")
    assert not computed.flags() & Qt.ItemFlag.ItemIsEditable
    assert typed.flags() & Qt.ItemFlag.ItemIsEditable
    assert model.setData(computed, "5") is False
    assert computed.data(Qt.ItemDataRole.FontRole).italic()
    assert computed.data(Qt.ItemDataRole.BackgroundRole) is not None
    assert typed.data(Qt.ItemDataRole.BackgroundRole) is None


def test_choices_units_and_the_optional_altitude(model: ScenarioTableModel) -> None:
    assert model.setData(cell(model, 2, "reduction"), "best pair")
    assert model.scenario(2).reduction == "best-pair"
    assert not model.setData(cell(model, 0, "sigma_ortho_deg"), "0.2°")  # a parallel row has no σψ
    assert model.setData(cell(model, 0, "mode"), "right-angle")
    assert model.setData(cell(model, 0, "sigma_ortho_deg"), "0.2°")
    assert model.scenario(0).sigma_ortho_deg == 0.2
    assert model.setData(cell(model, 0, "mode"), "parallel")
    assert model.setData(cell(model, 0, "altitude2_m"), "8 km")
    assert model.scenario(0).altitude2_m == 8_000.0
    assert model.setData(cell(model, 0, "altitude2_m"), "")
    assert model.scenario(0).altitude2_m is None
    assert cell(model, 0, "altitude2_m").data() == "—"


def test_no_stereo_geometry_is_shown_in_words_not_as_nan(model: ScenarioTableModel) -> None:
    column = model.columns[model.column_of("mean_sigma_z_m")]
    assert model._display(column, math.nan) == "no stereo"
    assert model.copy_text(0, model.column_of("mean_sigma_z_m")) != ""


def test_bid_edits_update_the_bid_column(qtbot, model: ScenarioTableModel) -> None:
    from planner_gui.project import commands as cmd

    before = cell(model, 0, "bid_total").data(VALUE_ROLE)
    with qtbot.waitSignal(model.dataChanged):
        model.editor.submit(cmd.SetBid("hourly_rate", 6_000.0, 12_000.0))
    after = cell(model, 0, "bid_total").data(VALUE_ROLE)
    assert after > before
    assert model.headerData(model.column_of("bid_total"), Qt.Orientation.Horizontal) == "Bid total\n(USD)"


def test_inputs_a_mode_ignores_are_dimmed(model: ScenarioTableModel) -> None:
    right_angle = next(r for r in range(model.rowCount()) if model.scenario(r).mode == "right-angle")
    dimmed = cell(model, right_angle, "coverage")
    assert dimmed.data(Qt.ItemDataRole.ForegroundRole) is not None
    assert "does not apply to right angle" in dimmed.data(Qt.ItemDataRole.ToolTipRole).lower()
    assert dimmed.data(Qt.ItemDataRole.DisplayRole) == "n/a"
    assert cell(model, right_angle, "spacing_m").data(Qt.ItemDataRole.ForegroundRole) is None
    assert cell(model, 3, "coverage").data(Qt.ItemDataRole.ForegroundRole) is None  # n = 3 same side


def test_the_drop_down_and_text_editors_write_through_the_model(qtbot) -> None:
    from PySide6.QtWidgets import QStyleOptionViewItem

    from planner_gui.qt.table_view import ChoiceDelegate, ScenarioTableView, TextDelegate

    editor = ProjectEditor(ProjectDocument(load(example_project_path())))
    model = ScenarioTableModel(editor)
    view = ScenarioTableView(model)
    qtbot.addWidget(view)
    mode = cell(model, 0, "mode")
    delegate = view.itemDelegateForColumn(mode.column())
    assert isinstance(delegate, ChoiceDelegate)
    combo = delegate.createEditor(view.viewport(), QStyleOptionViewItem(), mode)
    delegate.setEditorData(combo, mode)
    assert combo.currentText() == "parallel"
    assert [combo.itemText(i) for i in range(combo.count())] == ["parallel", "right-angle"]
    combo.setCurrentIndex(1)
    delegate.setModelData(combo, model, mode)
    assert model.scenario(0).mode == "right-angle"

    altitude = cell(model, 0, "altitude_m")
    text = view.itemDelegateForColumn(altitude.column())
    assert isinstance(text, TextDelegate)
    line = text.createEditor(view.viewport(), QStyleOptionViewItem(), altitude)
    text.setEditorData(line, altitude)
    assert line.text() == "12000"
    line.setText("11.5 km")
    text.setModelData(line, model, altitude)
    assert model.scenario(0).altitude_m == 11_500.0
    assert editor.undo_stack.count() == 2


def test_refusals_name_the_column_and_show_tidy_numbers(qtbot, model: ScenarioTableModel) -> None:
    with qtbot.waitSignal(model.edit_refused) as refused:
        assert not model.setData(cell(model, 0, "altitude_m"), "-500")
    assert refused.args[2] == "Scenario 1: Altitude (m) = −500: must be above the terrain (0 m) by at least 10 m"
    with qtbot.waitSignal(model.edit_refused) as refused:
        assert not model.setData(cell(model, 0, "sigma_ortho_deg"), "abc")
    assert refused.args[2].startswith("Scenario 1: σ ortho (°) = “abc”: ")


def test_messages_map_fields_and_currency() -> None:
    from planner_gui.core.plan_error import PlanError
    from planner_gui.qt.messages import describe, field_title

    assert field_title("scenarios[2].altitude2_m") == "Altitude 2 (m)"
    assert field_title("hourly_rate", "USD") == "Aircraft hourly rate (USD/h)"
    error = PlanError("hourly_rate", -5.0, "must be at least 0 money/h")
    assert describe(error, "EUR") == "Aircraft hourly rate (EUR/h) = −5: must be at least 0 EUR/h"
    assert describe(PlanError("swath_m", 12345.678, "must be at least 100 m")) == \
        "Swath (m) = 12,345.7: must be at least 100 m"
    # The core's own message is unchanged (the command line and file errors use it).
    assert error.message.startswith("hourly_rate = -5") and error.message.endswith("at least 0 money/h")


def test_in_a_job_with_a_base_the_worker_gives_the_jobs_bid_total(qtbot) -> None:
    # The table's worker computes what ProjectDocument.summary gives: in a job with a base, the job's total
    # with the scenario flown on every block (SPEC §17), not the single block's bid.
    from planner_gui.project.bidding import scenario_job_total
    from planner_gui.resources import resources_dir

    project = load(resources_dir() / "examples" / "job-two-blocks.json")
    assert project.job is not None and project.job.base is not None
    model = ScenarioTableModel(ProjectEditor(ProjectDocument(project)))
    for row in range(model.rowCount()):
        value = cell(model, row, "bid_total").data(VALUE_ROLE)
        total, _why = scenario_job_total(project, project.scenarios[row])
        assert value == pytest.approx(total, rel=1e-12) or (math.isnan(value) and math.isnan(total))
        assert value == pytest.approx(model.document.summary(row).bid_total, rel=1e-12, nan_ok=True)
