"""The terrain figures in the table (a column computed in the background) and in the panel's header."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("PySide6")

from planner_gui.project.fileformat import load  # noqa: E402
from planner_gui.project.table import TERRAIN_KEY, ProjectDocument  # noqa: E402
from planner_gui.project.terrain import PENDING, project_dem, scenario_terrain  # noqa: E402
from planner_gui.textformat import percent  # noqa: E402

pytestmark = pytest.mark.qt


def test_the_table_shows_the_terrain_share_once_computed(qtbot, terrain_project):
    from planner_gui.qt.models.scenario_table import VALUE_ROLE, ScenarioTableModel
    from planner_gui.qt.models.undo import ProjectEditor

    project = load(terrain_project)
    document = ProjectDocument(project)
    document.project_file = str(terrain_project)
    model = ScenarioTableModel(ProjectEditor(document))
    column = model.column_of(TERRAIN_KEY)
    assert model.columns[column].title == "Terrain within req. (%)"
    index = model.index(1, column)
    assert model.data(index) == PENDING  # answered at once, computed in the worker
    with qtbot.waitSignal(model.terrain_ready, timeout=20_000):
        pass
    qtbot.waitUntil(lambda: model.data(index) != PENDING, timeout=20_000)
    expected = scenario_terrain(project, 1, project_dem(project, terrain_project)).figures
    assert model.data(index, VALUE_ROLE) == pytest.approx(expected.share_within_requirement, abs=1e-12)
    assert model.data(index) == percent(expected.share_within_requirement).removesuffix(" %")
    assert f"LE90 {expected.le90_m:.2f} m" in model.data(index, 3)  # ToolTipRole
    document.terrain.wait(20)


def test_without_terrain_the_column_says_so(qtbot):
    from planner_gui.qt.models.scenario_table import ScenarioTableModel
    from planner_gui.qt.models.undo import ProjectEditor
    from planner_gui.resources import example_project_path

    model = ScenarioTableModel(ProjectEditor(ProjectDocument(load(example_project_path()))))
    assert model.data(model.index(0, model.column_of(TERRAIN_KEY))) == "—"


def test_the_panel_header_gives_the_terrain_figures(make_window, qtbot, terrain_project):
    window = make_window(terrain_project)
    project = window.document.project
    row = window.current_row()
    expected = scenario_terrain(project, row, project_dem(project, terrain_project)).figures
    header = window.views_panel.header
    qtbot.waitUntil(lambda: "over the terrain (" in header.text(), timeout=20_000)
    text = header.text()
    assert f"{expected.cells:,} DEM cells" in text and f"LE90 {expected.le90_m:,.1f} m" in text
    assert f"mean σz <b>{expected.mean_sigma_z_m:,.1f} m</b>" in text
    # As the label draws it: a share under 1 % ("< 1 %") must not open a tag that hides the rest.
    from PySide6.QtGui import QTextDocument

    document = QTextDocument()
    document.setHtml(text)
    shown = document.toPlainText()
    assert (f"shadow {percent(expected.share_shadow)}, layover {percent(expected.share_layover)}, "
            f"no stereo {percent(expected.share_no_stereo)}") in shown
    window.terrain_map.wait()
    window.document.terrain.wait(20)


def test_in_a_dem_project_the_cost_chart_plots_the_terrain_figures(make_window, qtbot, terrain_project):
    # Issue 24, item 9: the chart showed the flat figures, so plans that fail over the terrain were green.
    from planner_gui.terrain.evaluate import TerrainFigures

    window = make_window(terrain_project)
    project = window.document.project
    dem = project_dem(project, terrain_project)
    expected = [scenario_terrain(project, row, dem).figures for row in range(len(project.scenarios))]
    qtbot.waitUntil(lambda: all(isinstance(window.document.terrain_figures(r), TerrainFigures)
                                for r in range(len(project.scenarios))), timeout=60_000)
    qtbot.waitUntil(lambda: [p.mean_sigma_z_m for p in window.cost_chart.points]
                    == pytest.approx([f.mean_sigma_z_m for f in expected], rel=1e-9), timeout=10_000)
    points = window.cost_chart.points
    for point, figures in zip(points, expected):
        assert point.share_within_requirement == pytest.approx(figures.share_within_requirement, abs=1e-12)
        assert point.passes == (figures.share_within_requirement >= 1.0)
    flat = [window.document.summary(r).share_within_requirement for r in range(len(points))]
    assert any((f >= 1.0) != p.passes for f, p in zip(flat, points)) or flat != [p.share_within_requirement
                                                                                 for p in points]
    assert "terrain" in window.cost_chart.plot.getAxis("left").labelText
    window.terrain_map.wait()
    window.document.terrain.wait(20)


def test_compare_in_a_dem_project_gives_the_terrain_figures(make_window, qtbot, terrain_project):
    from planner_gui.terrain.evaluate import TerrainFigures

    window = make_window(terrain_project)
    project = window.document.project
    qtbot.waitUntil(lambda: all(isinstance(window.document.terrain_figures(r), TerrainFigures) for r in (0, 1)),
                    timeout=60_000)
    dialog = window.comparison.compare([0, 1])
    qtbot.waitUntil(lambda: dialog.comparison is not None, timeout=30_000)
    rows = dialog.bid_rows()
    dem = project_dem(project, terrain_project)
    for column, row in enumerate((0, 1)):
        figures = scenario_terrain(project, row, dem).figures
        assert rows["Terrain: within req. (%)"][column] == f"{100 * figures.share_within_requirement:,.0f}"
        assert rows["Terrain: mean σz (m)"][column] == f"{figures.mean_sigma_z_m:,.0f}"
    dialog.close()
    window.terrain_map.wait()
    window.document.terrain.wait(20)


def test_the_selected_row_is_evaluated_over_the_dem_once_for_the_map_and_its_figures(make_window, qtbot,
                                                                                   terrain_project,
                                                                                   monkeypatch, tmp_path):
    # Issue 24, item 16: the map and the figures each evaluated the same scenario over the DEM at once.  The
    # map may ask the child for the row the worker has just done: answered from the child's last result.
    import planner_gui.project.terrain as terrain_module
    import planner_gui.project.terrain_process as terrain_process
    from child_lanes import patched_lane
    from planner_gui.terrain.evaluate import TerrainFigures

    log = tmp_path / "evaluated.txt"
    lane = patched_lane(evaluations=log)
    monkeypatch.setitem(terrain_process._LANES, "terrain", lane)
    here = []  # the window evaluates in child processes, never in its own (it shares the UI's interpreter)
    monkeypatch.setattr(terrain_module, "terrain_result", lambda *args, **kwargs: here.append(args))
    try:
        window = make_window(terrain_project)
        window.side_tabs.setCurrentWidget(window.bid_editor.parentWidget().parentWidget())  # not the chart
        qtbot.waitUntil(lambda: window.terrain_map.data is not None, timeout=60_000)
        qtbot.waitUntil(lambda: isinstance(window.document.terrain_figures(0), TerrainFigures), timeout=60_000)
        window.terrain_map.wait()
        window.document.terrain.wait(60)
    finally:
        lane.close()
    selected = window.document.scenarios[0]
    evaluated = log.read_text(encoding="utf-8").splitlines()
    assert evaluated.count(selected.name) == 1, evaluated
    assert window.terrain_map.data.result.figures == window.document.terrain_figures(0)
    assert here == []


def test_the_chart_lays_its_labels_out_only_when_shown(window, qtbot):
    chart = window.cost_chart
    window.show()
    qtbot.waitExposed(window)
    # The table's computed columns (the chart's points) come from its worker: all in first.
    qtbot.waitUntil(lambda: len(chart.points) == window.model.rowCount()
                    and all(p.mean_sigma_z_m == p.mean_sigma_z_m for p in chart.points), timeout=30_000)
    window.side_tabs.setCurrentWidget(window.whatif)
    assert not chart.isVisible()
    layouts = []
    original = chart.layout_labels.__func__

    def counted(self=chart):
        layouts.append(self.isVisible())
        return original(self)

    chart._layout_timer.timeout.disconnect()
    chart._layout_timer.timeout.connect(counted)
    chart.layout_labels = counted  # and when the points are drawn (they lay the labels out in the same pass)
    window.model.setData(window.model.index(0, window.model.column_of("altitude_m")), "11 km")
    qtbot.wait(200)
    assert not any(layouts)  # nothing laid out while hidden
    window.side_tabs.setCurrentWidget(chart)
    qtbot.waitUntil(lambda: any(layouts) and bool(chart.labels), timeout=5_000)


def test_compares_verdict_follows_the_terrain(make_window, qtbot, terrain_project):
    # Issue 24, item 9: row 4 (steep look) meets the requirement over the flat block but not over the DEM.
    # (Over the DEM no Jacksboro row reaches 100 %; the verdicts are compared with the figures'.)
    from planner_gui.qt.views.cost_chart import FAIL_COLOR, PASS_COLOR
    from planner_gui.terrain.evaluate import TerrainFigures

    window = make_window(terrain_project)
    project = window.document.project
    rows = (3, 4)
    qtbot.waitUntil(lambda: all(isinstance(window.document.terrain_figures(r), TerrainFigures) for r in rows),
                    timeout=90_000)
    dialog = window.comparison.compare(list(rows))
    qtbot.waitUntil(lambda: dialog.comparison is not None, timeout=30_000)
    assert dialog.comparison.views[0].block.share_within_requirement == 1.0  # green before
    dem = project_dem(project, terrain_project)
    expected = [scenario_terrain(project, r, dem).figures.share_within_requirement >= 1.0 for r in rows]
    assert expected[0] is False
    assert dialog.verdicts == expected
    for title, passes in zip(dialog.titles, expected):
        assert (PASS_COLOR if passes else FAIL_COLOR) in title.text() and "over the terrain" in title.text()
    dialog.close()
    window.terrain_map.wait()
    window.document.terrain.wait(20)


def test_the_chart_draws_its_points_only_when_shown(window, qtbot):
    # Issue 24, item 16: the chart's scatters, front and range were redrawn on every edit behind another tab.
    chart = window.cost_chart
    qtbot.waitUntil(lambda: len(chart.points) == window.model.rowCount()
                    and all(p.mean_sigma_z_m == p.mean_sigma_z_m for p in chart.points), timeout=30_000)
    window.side_tabs.setCurrentWidget(window.whatif)
    drawn = len(chart.pass_scatter.data) + len(chart.fail_scatter.data)
    calls = []
    original = chart._draw_points
    chart._draw_points = lambda: (calls.append(1), original())
    before = chart.points[0].mean_sigma_z_m
    window.model.setData(window.model.index(0, window.model.column_of("altitude_m")), "11 km")
    qtbot.waitUntil(lambda: chart.points[0].mean_sigma_z_m not in (before, math.nan)
                    and chart.points[0].mean_sigma_z_m == chart.points[0].mean_sigma_z_m, timeout=10_000)
    assert calls == [] and chart._points_stale  # the points kept, not drawn
    window.side_tabs.setCurrentWidget(chart)
    assert calls == [1] and not chart._points_stale
    assert len(chart.pass_scatter.data) + len(chart.fail_scatter.data) == drawn


def test_an_edits_terrain_figures_are_evaluated_after_its_views_are_drawn(make_window, qtbot, terrain_project,
                                                                          monkeypatch):
    """Issue 24: the figures' worker ran beside the views' redraw and held the UI thread's pauses to 20 ms and
    more (they share the interpreter); the window now holds it until the edit's views are drawn."""
    import time

    import planner_gui.project.terrain as terrain_module
    from planner_gui.terrain.evaluate import TerrainFigures

    started: list[tuple[object, float]] = []
    original = terrain_module.TerrainFigureCache._evaluate

    def timed(self, path, project, *args, **kwargs):
        started.append((project.scenarios[0], time.perf_counter()))
        return original(self, path, project, *args, **kwargs)

    monkeypatch.setattr(terrain_module.TerrainFigureCache, "_evaluate", timed)
    window = make_window(terrain_project)
    qtbot.waitUntil(lambda: isinstance(window.document.terrain_figures(0), TerrainFigures), timeout=60_000)
    window.terrain_map.wait()
    window.document.terrain.wait(60)
    drawn: list[float] = []  # when the last view (the budget) is drawn: before `rendered` releases the worker
    budget = window.views_panel.budget
    original_show = budget.show_data
    budget.show_data = lambda data: (original_show(data), drawn.append(time.perf_counter()))
    model = window.model
    model.setData(model.index(0, model.column_of("altitude_m")), model.scenario(0).altitude_m + 100.0)
    edited = window.document.scenarios[0]
    qtbot.waitUntil(lambda: isinstance(window.document.terrain_figures(0), TerrainFigures), timeout=60_000)
    window.terrain_map.wait()
    window.document.terrain.wait(60)
    begun = [t for scenario, t in started if scenario == edited]
    assert begun and drawn and min(begun) >= drawn[0]


def test_the_chart_is_refreshed_after_an_edits_views_are_drawn(window, qtbot, monkeypatch):
    """Issue 24: the chart's refresh (8 ms, then its paint) fired 30 ms after an edit, in the middle of the
    views' passes, and the two held the UI thread 20–40 ms in one turn of the event loop; it now waits."""
    import time

    import planner_gui.qt.compute as compute

    window.show()
    qtbot.waitExposed(window)
    window.side_tabs.setCurrentWidget(window.cost_chart)
    qtbot.waitUntil(lambda: window.model.summary(0) is not None, timeout=30_000)
    panel, chart = window.views_panel, window.cost_chart
    drawn: list[float] = []
    refreshed: list[float] = []
    original_show, original_points = panel.budget.show_data, chart.set_points
    original_prepare = compute.prepare_view_data

    def late(*args, **kwargs):  # the views' worker slow: a chart on a 30 ms timer alone would come first
        time.sleep(0.2)
        return original_prepare(*args, **kwargs)

    monkeypatch.setattr(compute, "prepare_view_data", late)
    panel.budget.show_data = lambda data: (original_show(data), drawn.append(time.perf_counter()))
    chart.set_points = lambda *args, **kwargs: (refreshed.append(time.perf_counter()),
                                                original_points(*args, **kwargs))
    window.model.setData(window.model.index(0, window.model.column_of("altitude_m")), "11 km")
    qtbot.waitUntil(lambda: bool(drawn) and bool(refreshed) and window.model.summary(0) is not None
                    and chart.points[0].mean_sigma_z_m == window.model.summary(0).mean_sigma_z_m, timeout=10_000)
    assert min(refreshed) >= drawn[0]


def test_the_chart_waits_for_the_views_last_paint(window, qtbot, monkeypatch):
    """Issue 24: the chart's timer could fire in the turn after the views' last pass, with that pass's paint:
    the budget's paint, the chart's refresh and its paint held the UI thread 17 ms in one turn.  Just after
    the last pass the chart waits, then refreshes on its own."""
    import time

    import planner_gui.qt.main_window as main_window_module
    from planner_gui.qt.main_window import CHART_AFTER_VIEWS_S

    window.show()
    qtbot.waitExposed(window)
    window.side_tabs.setCurrentWidget(window.cost_chart)
    panel, chart = window.views_panel, window.cost_chart
    qtbot.waitUntil(lambda: not panel.busy and window.model.summary(0) is not None, timeout=30_000)
    refreshed: list[float] = []
    original = chart.set_points
    monkeypatch.setattr(chart, "set_points", lambda *args, **kwargs: (refreshed.append(time.perf_counter()),
                                                                     original(*args, **kwargs)))
    wait_s = 0.5  # the real wait is 20 ms: long enough here that a loaded machine cannot run past it
    monkeypatch.setattr(main_window_module, "CHART_AFTER_VIEWS_S", wait_s)
    panel.drawn_at = time.perf_counter()  # the last view drawn just now: its paint to come
    window._refresh_chart()
    assert refreshed == []
    qtbot.waitUntil(lambda: bool(refreshed), timeout=5_000)
    assert refreshed[0] - panel.drawn_at >= wait_s
    assert 0 < CHART_AFTER_VIEWS_S < 0.05
