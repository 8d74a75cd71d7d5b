"""Live views: the heatmap shows the core's σz, follows edits, drops stale results (the cost chart: test_cost_chart)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("PySide6")

import planner_gui.qt  # noqa: E402,F401  (PySide6 before pyqtgraph)
from PySide6.QtWidgets import QApplication  # noqa: E402

from planner_gui.core.cost import BidInputs  # noqa: E402
from planner_gui.core.evaluation import DEFAULT_RESOLUTION, evaluate  # noqa: E402
from planner_gui.project.scenario import Scenario  # noqa: E402
from planner_gui.qt.compute import AsyncEvaluator, nice_ceiling, prepare_view_data  # noqa: E402
from planner_gui.qt.views.panel import ScenarioViewsPanel  # noqa: E402

pytestmark = pytest.mark.qt

NORMAL = Scenario.create()  # GEMS normal stereo, realistic (Fig. 4)
RIGHT_ANGLE = Scenario.create(name="right angle", mode="right-angle", spacing_m=37_000.0)


@pytest.fixture
def panel(qtbot):
    widget = ScenarioViewsPanel(grid=64, debounce_ms=0)
    qtbot.addWidget(widget)
    widget.set_heatmap_extent("region")  # these tests check the region (tests/qt/test_block_heatmap.py: the block)
    yield widget
    widget.shutdown()


def show(qtbot, panel: ScenarioViewsPanel, scenario: Scenario | None) -> None:
    with qtbot.waitSignal(panel.rendered, timeout=10_000):
        panel.show_scenario(scenario)


def core_image(scenario: Scenario, resolution: int) -> np.ndarray:
    sigma = evaluate(scenario, resolution).sigma_z_m
    return np.atleast_2d(sigma).astype(np.float32)


def test_parallel_heatmap_is_the_core_strip(qtbot, panel):
    show(qtbot, panel, NORMAL)
    image = panel.heatmap.image_data()
    resolution = panel.resolution_for(NORMAL)
    assert resolution == 128
    assert image.dtype == np.float32 and image.flags["C_CONTIGUOUS"]
    np.testing.assert_array_equal(image, core_image(NORMAL, resolution))
    np.testing.assert_array_equal(panel.heatmap.sigma_z_m(), evaluate(NORMAL, resolution).sigma_z_m)
    assert not np.isnan(image).any()


def test_right_angle_heatmap_is_eq_11(qtbot, panel):
    show(qtbot, panel, RIGHT_ANGLE)
    image = panel.heatmap.image_data()
    assert image.shape == (64, 64)
    np.testing.assert_array_equal(image, core_image(RIGHT_ANGLE, 64))
    # Independent: Eq. 11 written out here at the corner cell centre nearest both lines.
    h, s_r, s_across, s_vert = 12_000.0, 15.0, 30.0, 30.0
    s_psi = math.radians(0.1)
    x = y = 9_000.0 + 37_000.0 / 64 / 2
    by_hand = math.sqrt((x * x + y * y + 2 * h * h) * s_r**2 + 2 * x * x * y * y * s_psi**2
                        + 2 * h * h * s_vert**2 + (x * x + y * y) * s_across**2) / (2 * h)
    assert image[0, 0] == pytest.approx(by_hand, rel=1e-6)  # float32 image: ~1e-7 relative
    # The hover read-out at the region's corner, x = y = 9 km (Fig. 8, realistic): 30.79 m by hand.
    assert "σz 30.8 m" in panel.heatmap.readout_at(9.0, 9.0)
    # Rows follow y, columns x: the field is symmetric in x and y, so test the orientation
    # on the profile instead: σz grows with x along the middle row.
    assert np.all(np.diff(panel.data.profile.total_m) > 0)


def test_an_edit_changes_the_heatmap_to_the_new_scenario(qtbot, panel):
    show(qtbot, panel, NORMAL)
    before = panel.heatmap.image_data().copy()
    lower = NORMAL.with_changes(altitude_m=6_000.0)
    show(qtbot, panel, lower)
    after = panel.heatmap.image_data()
    np.testing.assert_array_equal(after, core_image(lower, panel.resolution_for(lower)))
    # Lower flight, weaker convergence: the paper's 6 km cases are worse everywhere.
    assert np.all(after > before)
    show(qtbot, panel, RIGHT_ANGLE)
    assert panel.heatmap.image_data().shape == (64, 64)


def test_two_quick_calls_show_only_the_last(qtbot, panel):
    shown = []
    panel.rendered.connect(lambda: shown.append(panel.data.scenario))
    first, last = NORMAL, NORMAL.with_changes(sigma_range_m=3.0)
    with qtbot.waitSignal(panel.rendered, timeout=10_000):
        panel.show_scenario(first)
        panel.show_scenario(last)
    qtbot.wait(150)  # a late result for `first` would arrive here
    assert shown == [last]
    np.testing.assert_array_equal(panel.heatmap.image_data(), core_image(last, panel.resolution_for(last)))


def test_evaluator_drops_a_result_overtaken_while_computing(qtbot):
    evaluator = AsyncEvaluator()
    results = []
    evaluator.ready.connect(results.append)
    first, last = RIGHT_ANGLE, RIGHT_ANGLE.with_changes(altitude_m=6_000.0)
    evaluator.request(first, 512)  # starts at once in the worker
    evaluator.request(last, 32)  # waits: the first is still running
    qtbot.waitUntil(lambda: len(results) == 1 and evaluator.dropped == 1, timeout=10_000)
    qtbot.wait(100)
    evaluator.wait()
    assert [r.scenario for r in results] == [last]
    assert results[0].resolution == 32


def test_resolution_setting(qtbot, panel):
    panel.set_resolution(40)
    show(qtbot, panel, RIGHT_ANGLE)
    assert panel.heatmap.image_data().shape == (40, 40)
    assert panel.resolution_for(NORMAL) == 80
    with pytest.raises(ValueError):
        panel.set_resolution(1)


def test_hover_readout_gives_each_source(qtbot, panel):
    show(qtbot, panel, RIGHT_ANGLE)
    text = panel.heatmap.readout_at(20.0, 30.0)
    values = evaluate(RIGHT_ANGLE, 64).contributions_at(20_000.0, 30_000.0)
    assert f"σz {values['total']:.1f} m" in text
    assert f"orthogonality σψ {values['orthogonality']:.0f}" in text
    assert panel.heatmap.readout_at(100.0, 30.0) == ""  # off the region


def test_none_clears_the_views(qtbot, panel):
    show(qtbot, panel, NORMAL)
    show(qtbot, panel, None)
    assert panel.heatmap.image_data().size == 0
    assert panel.data is None


def test_budget_bars_are_the_core_means(qtbot, panel):
    show(qtbot, panel, RIGHT_ANGLE)
    ev = evaluate(RIGHT_ANGLE, DEFAULT_RESOLUTION)  # the table's statistics, not the 64² picture's
    assert panel.budget.heights["total"] == pytest.approx(ev.mean_sigma_z_m)
    for source, value in ev.mean_contributions_m.items():
        assert panel.budget.heights[source] == pytest.approx(value)


def test_the_plan_view_gets_the_cores_plan_over_the_projects_block():
    bid = BidInputs(block_length_m=80_000.0, block_width_m=45_000.0, run_in_m=6_000.0)
    block = bid.block
    data = prepare_view_data(NORMAL.with_changes(spacing_m=30_000.0), 16, bid=bid)
    plan = data.plan.plan
    assert plan == NORMAL.with_changes(spacing_m=30_000.0).viewing_mode.layout(
        NORMAL.with_changes(spacing_m=30_000.0), block)
    # d = 30 km > W/2: in each 30 km strip only the first 37 − 30 = 7 km has stereo.  SPEC §16 integrates
    # over the block's cells (2 × 16 across 45 km): the runs' ends are good to one cell.
    cell_km = 45.0 / 32
    assert [pytest.approx(pair, abs=cell_km) for pair in data.plan.stereo_km] == [(0.0, 7.0), (30.0, 37.0)]
    assert [pytest.approx(pair, abs=cell_km) for pair in data.plan.gaps_km] == [(7.0, 30.0), (37.0, 45.0)]


def visible(pool) -> int:
    return sum(item.isVisible() for item in pool.items)


def test_plan_view_draws_every_line_of_the_plan_and_hides_what_is_left_over(qtbot, panel):
    for scenario in (NORMAL.with_changes(coverage=3, spacing_m=12_000.0), RIGHT_ANGLE, NORMAL):
        show(qtbot, panel, scenario)
        lines = scenario.viewing_mode.layout(scenario, BidInputs().block).lines
        # One numbered label a line, thinned where two would overlap (issue 24, item 10); the first and the
        # last line of each set keep theirs.
        shown = [item for item in panel.plan.texts.items if item.isVisible()]
        texts = {item.toPlainText() for item in shown}
        expected = {f"{line.number}{'→' if line.set == 'A' else '↑'}" for line in lines}
        assert texts <= expected and 0 < len(shown) <= len(lines)
        for line_set in {line.set for line in lines}:
            ours = [line for line in lines if line.set == line_set]
            arrow = "→" if line_set == "A" else "↑"
            assert f"{ours[0].number}{arrow}" in texts
        rects = [item.sceneBoundingRect() for item in shown]
        assert not any(a.intersects(b) for i, a in enumerate(rects) for b in rects[i + 1:])



def test_requirement_contour_lies_on_the_requirement(qtbot, panel):
    show(qtbot, panel, RIGHT_ANGLE)
    xs, ys = panel.data.contour_km
    ev = panel.data.evaluation
    finite = np.isfinite(xs)
    assert finite.sum() > 10
    for x, y in zip(xs[finite][::7], ys[finite][::7]):
        assert ev.contributions_at(x * 1000, y * 1000)["total"] == pytest.approx(100.0, rel=0.01)
    show(qtbot, panel, NORMAL)
    xs, _ = panel.data.contour_km
    crossing = xs[np.isfinite(xs)][0]
    assert panel.data.evaluation.contributions_at(crossing * 1000)["total"] == pytest.approx(100.0, rel=1e-3)


def test_colour_levels_are_fixed_and_can_be_locked(qtbot, panel):
    show(qtbot, panel, NORMAL)  # σz up to 395 m
    assert panel.heatmap.image_item.getLevels() == pytest.approx((0.0, 400.0))
    assert panel.heatmap.color_bar.levels() == pytest.approx((0.0, 400.0))
    panel.heatmap.lock_levels((0.0, 150.0))
    assert panel.heatmap.image_item.getLevels() == pytest.approx((0.0, 150.0))
    show(qtbot, panel, RIGHT_ANGLE)  # the lock holds for the next scenario (its own scale: 0–250)
    assert panel.heatmap.image_item.getLevels() == pytest.approx((0.0, 150.0))
    panel.heatmap.lock_levels(None)
    assert panel.heatmap.image_item.getLevels() == pytest.approx((0.0, 250.0))


def test_a_failed_evaluation_is_shown_not_lost(qtbot, panel, monkeypatch):
    import planner_gui.qt.compute as compute

    def broken(*_args):
        raise ArithmeticError("model blew up")

    monkeypatch.setattr(compute, "prepare_view_data", broken)
    with qtbot.waitSignal(panel.failed, timeout=10_000) as blocker:
        panel.show_scenario(NORMAL)
    assert "model blew up" in blocker.args[0]
    assert "model blew up" in panel.header.text()
    assert panel.heatmap.image_data().size == 0


def test_no_geometry_cells_are_filled_not_nan(monkeypatch):
    import dataclasses

    import planner_gui.viewdata as compute

    real = evaluate(NORMAL, 32)
    sigma = real.sigma_z_m.copy()
    sigma[5] = np.nan  # as the core marks a point whose rays do not intersect
    monkeypatch.setattr(compute, "evaluate",
                        lambda *_args: dataclasses.replace(real, sigma_z_m=sigma))
    data = compute.prepare_view_data(NORMAL, 16)
    assert not np.isnan(data.image).any()
    assert data.no_geometry[0, 5] and data.no_geometry.sum() == 1
    assert data.image[0, 5] == data.levels[1]
    np.testing.assert_array_equal(np.delete(data.image[0], 5), np.delete(sigma, 5).astype(np.float32))


def test_nice_ceiling():
    assert [nice_ceiling(v) for v in (395.3, 236.0, 100.0, 100.7, 41.0, 0.0)] == [400, 250, 100, 150, 50, 1]


@pytest.mark.parametrize("scenario", [NORMAL, RIGHT_ANGLE])
def test_the_header_shows_the_tables_statistics_whatever_the_heatmap_resolution(qtbot, panel, scenario):
    from planner_gui.core.cost import BidInputs
    from planner_gui.project.table import SummaryCache

    show(qtbot, panel, scenario)  # a 64² (parallel: 128-sample) picture
    table = SummaryCache().summary(scenario, BidInputs())
    stats = evaluate(scenario, DEFAULT_RESOLUTION)
    assert panel.data.statistics.mean_sigma_z_m == pytest.approx(table.mean_sigma_z_m, rel=1e-12)
    assert panel.data.statistics.max_sigma_z_m == pytest.approx(table.max_sigma_z_m, rel=1e-12)
    text = panel.header.text()
    assert f"mean σz <b>{table.mean_sigma_z_m:,.0f} m</b>" in text
    assert f"max {stats.max_sigma_z_m:,.0f})" in text and f"{stats.le90_m:,.0f} m" in text
    # The block's share within the requirement, as the table shows it, and the region's beside it.
    assert f"<b>{round(100 * table.share_within_requirement)} % of the block</b>" in text
    assert f"({round(100 * stats.share_within_requirement)} % of the region)" in text
    assert "90 %" in panel.header.toolTip() and "1.6449" in panel.header.toolTip()


def test_the_header_reuses_the_evaluation_when_the_resolutions_agree():
    data = prepare_view_data(RIGHT_ANGLE, DEFAULT_RESOLUTION)
    assert data.statistics is data.evaluation
    assert prepare_view_data(NORMAL, DEFAULT_RESOLUTION).statistics is not None


def test_the_header_says_no_stereo_geometry_in_words(qtbot, panel):
    none_at_all = NORMAL.with_changes(spacing_m=300.0)  # rays meet at < 1° everywhere
    show(qtbot, panel, none_at_all)
    assert "no stereo geometry" in panel.header.text() and "nan" not in panel.header.text()
    partly = NORMAL.with_changes(spacing_m=500.0)
    show(qtbot, panel, partly)
    share = evaluate(partly, DEFAULT_RESOLUTION).no_geometry_share
    assert 0 < share < 1
    assert f"{round(100 * share)} % of the region without stereo geometry" in panel.header.text()


@pytest.mark.qt_log_ignore("This plugin does not support propagateSizeHints")
def test_the_block_plan_shows_the_block_and_every_line_with_its_run_in(qtbot):
    from planner_gui.qt.views.plan import PlanView

    plan = PlanView()
    qtbot.addWidget(plan)
    plan.resize(640, 320)
    plan.show()
    qtbot.waitExposed(plan)
    data = prepare_view_data(RIGHT_ANGLE, 16)
    plan.show_data(data)
    lines = data.plan.plan.lines
    run_in_km = lines[0].run_in_m / 1000
    xs = [line.across_m / 1000 for line in lines if line.set == "A"]
    ys = [line.across_m / 1000 for line in lines if line.set == "B"]
    (x0, x1), (y0, y1) = plan.plan.viewRange()
    assert x0 <= min(xs + [-run_in_km]) and max(xs + [data.plan.width_km + run_in_km]) <= x1
    assert y0 <= min(ys + [-run_in_km]) and max(ys + [data.plan.length_km + run_in_km]) <= y1
    assert plan.plan.getViewBox().state["aspectLocked"]  # 1:1, whatever the mode


def test_profile_and_colour_bar_labels(qtbot, panel):
    opposite = NORMAL.with_changes(look="opposite-side", spacing_m=55_000.0)
    show(qtbot, panel, opposite)
    assert panel.profile.plot.getAxis("bottom").labelText == "G, ground range from line 1 (km)"
    # "σz (m)" once between the heatmap and the profile: above the colour bar, not beside it.
    assert panel.heatmap.color_bar.axis.labelText == ""
    assert panel.heatmap.color_bar_title.text == "σz (m)"
    # Range and vertical are close in value: told apart by the line's style as well as its colour.
    styles = {s: panel.profile.curves[s].opts["pen"].style() for s in ("range", "vertical")}
    assert styles["range"] != styles["vertical"]


def test_the_views_take_their_statistics_from_a_given_source():
    from planner_gui.qt.compute import prepare_view_data

    scenario = Scenario.create(mode="right-angle", spacing_m=37_000.0)
    given = evaluate(scenario, DEFAULT_RESOLUTION)
    data = prepare_view_data(scenario, DEFAULT_RESOLUTION, statistics_source=lambda s: given)
    assert data.statistics is given
    assert data.evaluation is given  # same resolution: not evaluated again
    finer = prepare_view_data(scenario, 512, statistics_source=lambda s: given)
    assert finer.statistics is given and finer.evaluation.sigma_z_m.shape == (512, 512)


@pytest.mark.qt_log_ignore("This plugin does not support propagateSizeHints")
def test_the_block_plan_draws_one_item_a_pen_not_one_a_line(qtbot):
    # Issue 24, item 16: three plot items a line (the line, its run-in, its run-out) were most of a redraw.
    import numpy as np

    from planner_gui.qt.views.plan import PlanView

    plan = PlanView()
    qtbot.addWidget(plan)
    data = prepare_view_data(RIGHT_ANGLE, 16)
    plan.show_data(data)
    drawn = [item for item in plan.lines.items if item.isVisible()]
    pens = {(item.opts["pen"].color().name(), item.opts["pen"].widthF(), item.opts["pen"].style()) for item in drawn}
    assert len(drawn) == len(pens) <= 4  # sets A and B, each solid (flown) and dashed (run-in and run-out)
    segments = sum(int(np.isnan(item.getData()[0]).sum()) + 1 for item in drawn)
    assert segments == 3 * len(data.plan.plan.lines) > 3


def test_a_redraw_draws_its_views_over_four_event_loop_passes_and_the_newest_data_wins(qtbot, panel):
    """Issue 24: the four plots and their paints in one pass held the UI thread 15–20 ms.  A redraw now draws
    the heatmap, the profile, the plan, then the budget, a pass each; a newer result arriving mid-way
    starts again, so `rendered` never shows two scenarios."""
    first = prepare_view_data(NORMAL, 64)
    second = prepare_view_data(NORMAL.with_changes(altitude_m=NORMAL.altitude_m + 500.0), 64)
    drawn: list[str] = []
    for name in ("heatmap", "profile", "plan", "budget"):
        view = getattr(panel, name)
        original = view.show_data
        view.show_data = lambda data, o=original, n=name: (drawn.append(n), o(data))
    shown: list[object] = []
    panel.rendered.connect(lambda: shown.append(panel.data))

    panel._on_ready(first)
    assert drawn == ["heatmap"] and panel.data is None  # the rest in later passes
    QApplication.processEvents()  # one pass of the event loop: the next view
    assert drawn == ["heatmap", "profile"] and not shown
    panel._on_ready(second)  # a newer scenario's result, between two views of the first
    qtbot.waitUntil(lambda: bool(shown), timeout=5_000)
    assert drawn == ["heatmap", "profile", "heatmap", "profile", "plan", "budget"]
    assert shown == [second]
    assert panel.heatmap.data is second and panel.profile.data is second
    assert panel.budget.heights["total"] == pytest.approx(second.statistics.mean_sigma_z_m)
    drawn.clear()
    panel._on_ready(first)
    for _ in range(2):
        QApplication.processEvents()
    assert drawn == ["heatmap", "profile", "plan"] and shown == [second]  # the budget in a pass of its own
    qtbot.waitUntil(lambda: len(shown) == 2, timeout=5_000)
    assert drawn == ["heatmap", "profile", "plan", "budget"] and shown == [second, first]


def test_the_heatmap_redraws_for_locked_levels_only_when_they_move(qtbot, panel):
    """The shared colour scale asks for its levels on every change of the table (three times a summary);
    each redrew the heatmap, a paint each, though the levels had not moved."""
    show(qtbot, panel, NORMAL)
    heatmap = panel.heatmap
    redraws: list[object] = []
    original = heatmap.show_data
    heatmap.show_data = lambda data: (redraws.append(data), original(data))
    heatmap.lock_levels(None)  # not locked already
    assert redraws == []
    heatmap.lock_levels((0.0, 50.0))
    heatmap.lock_levels((0, 50))
    assert len(redraws) == 1 and heatmap.levels() == (0.0, 50.0)
    heatmap.lock_levels(None)
    assert len(redraws) == 2 and heatmap.levels() == heatmap.data.levels


def test_the_profile_swaps_one_legend_a_set_of_rows_and_keeps_its_requirement_current(qtbot, panel):
    """Issue 24: a row select between a parallel and a right-angle scenario rebuilt the legend (10–20 ms of
    label layout in one pass); each set of rows now has a legend of its own, shown alone."""
    import pyqtgraph as pg

    from planner_gui.qt.views.style import SOURCE_LABELS

    profile = panel.profile

    def shown_legends():
        return [item for item in profile.plot.vb.childItems() if isinstance(item, pg.LegendItem) and item.isVisible()]

    def expected(scenario, with_orthogonality):
        sources = ["total", "range", "across", "vertical"] + (["orthogonality"] if with_orthogonality else [])
        return [SOURCE_LABELS[s] for s in sources] + [f"required {scenario.required_sigma_z_m:g} m"]

    show(qtbot, panel, NORMAL)
    first = profile.legend
    assert shown_legends() == [first]
    assert sorted(profile.legend_texts()) == sorted(expected(NORMAL, False))
    show(qtbot, panel, RIGHT_ANGLE)
    assert profile.legend is not first and shown_legends() == [profile.legend]
    assert sorted(profile.legend_texts()) == sorted(expected(RIGHT_ANGLE, True))
    stricter = NORMAL.with_changes(required_sigma_z_m=12.0)
    show(qtbot, panel, stricter)
    assert profile.legend is first and shown_legends() == [first]  # the same legend again, not rebuilt
    assert sorted(profile.legend_texts()) == sorted(expected(stricter, False))


def test_a_view_that_fails_to_draw_is_reported_and_the_panel_is_not_left_busy(qtbot, panel, monkeypatch):
    """Issue 24: the chart and the terrain figures wait while the panel is busy.  A view whose drawing raised
    had left `busy` True (no `rendered`): the chart waited for good.  Now the panel says why and is idle; the
    next scenario draws whole."""
    def broken(_data):
        raise ValueError("budget cannot be drawn")

    monkeypatch.setattr(panel.budget, "show_data", broken)
    with qtbot.waitSignal(panel.rendered, timeout=10_000):
        with qtbot.waitSignal(panel.failed, timeout=10_000) as failure:
            panel.show_scenario(NORMAL)
    assert "budget cannot be drawn" in failure.args[0]
    assert "budget cannot be drawn" in panel.header.text()
    assert not panel.busy and panel.data is None
    monkeypatch.undo()
    show(qtbot, panel, RIGHT_ANGLE)
    assert panel.data is not None and panel.data.scenario == RIGHT_ANGLE and not panel.busy
