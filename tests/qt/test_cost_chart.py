"""The cost chart in money: the Pareto front by a brute-force dominance check, pass/fail colours, the
requirement line, the relative-cost option and labels whose rectangles never intersect."""

from __future__ import annotations

import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("PySide6")

import planner_gui.qt  # noqa: E402,F401  (PySide6 before pyqtgraph)
from PySide6.QtCore import QPointF, Qt  # noqa: E402

from planner_gui.project import fileformat  # noqa: E402
from planner_gui.project.table import ProjectDocument  # noqa: E402
from planner_gui.qt.views.cost_chart import ChartPoint, CostAccuracyChart, pareto_front  # noqa: E402
from planner_gui.resources import example_project_path  # noqa: E402

pytestmark = pytest.mark.qt


def point(name, sigma, money, relative=1.0, share=1.0, stereo=1.0, required=100.0) -> ChartPoint:
    return ChartPoint(name, sigma, relative, money, required, share, stereo)


HAND_MADE = [
    point("A cheap", 100.0, 140_000.0, relative=1.0, share=0.4),
    point("B", 80.0, 150_000.0, relative=1.5),
    point("C dominated by A", 120.0, 145_000.0, relative=0.9, share=0.2),
    point("D accurate", 50.0, 200_000.0, relative=2.0),
    point("E no geometry", math.nan, 130_000.0, relative=0.5, share=0.0),
    point("F same money as B, worse", 90.0, 150_000.0, relative=1.2, stereo=0.6, share=0.3),
    point("G dearer and worse than D", 60.0, 210_000.0, relative=2.5),
]


def dominated_by_brute_force(costs, sigmas) -> set[int]:
    rows = set()
    for i, j in itertools.permutations(range(len(costs)), 2):
        if not all(math.isfinite(v) for v in (costs[i], sigmas[i], costs[j], sigmas[j])):
            continue
        if costs[j] <= costs[i] and sigmas[j] <= sigmas[i] and (costs[j] < costs[i] or sigmas[j] < sigmas[i]):
            rows.add(i)
    return rows


@pytest.fixture(scope="module")
def example_points():
    document = ProjectDocument(fileformat.load(example_project_path()))
    points = []
    for row, scenario in enumerate(document.scenarios):
        summary = document.summary(row)
        points.append(ChartPoint(scenario.name, summary.mean_sigma_z_m, summary.relative_cost, summary.bid_total,
                                 scenario.required_sigma_z_m, summary.share_within_requirement,
                                 summary.stereo_share))
    return points


@pytest.fixture
def chart(qtbot):
    widget = CostAccuracyChart()
    qtbot.addWidget(widget)
    widget.resize(640, 480)
    widget.show()
    qtbot.waitExposed(widget)
    return widget


def test_the_front_of_the_money_is_every_point_nothing_dominates(example_points):
    for axis in ("bid_total", "relative_cost"):
        costs = [p.x(axis) for p in example_points]
        sigmas = [p.mean_sigma_z_m for p in example_points]
        finite = {r for r in range(len(costs)) if math.isfinite(costs[r]) and math.isfinite(sigmas[r])}
        expected = finite - dominated_by_brute_force(costs, sigmas)
        assert set(pareto_front(example_points, axis)) == expected
    # Rows 1 and 3 bid the same 145,285 (whole lines) though their relative costs differ (1.117 and 1.000):
    # in money the better of the two dominates the other, in relative cost neither does.
    assert example_points[0].bid_total == pytest.approx(example_points[2].bid_total, rel=1e-12)
    assert example_points[0].relative_cost == pytest.approx(1.117, abs=1e-3)
    assert pareto_front(HAND_MADE) == [0, 1, 3]


def test_money_by_default_pass_and_fail_in_two_colours(chart):
    chart.set_points(HAND_MADE, selected=2, currency="USD")
    assert chart.axis == "bid_total"
    assert "bid total (USD)" in chart.plot.getAxis("bottom").labelText
    passing = sorted(int(s.data()) for s in chart.pass_scatter.points())
    failing = sorted(int(s.data()) for s in chart.fail_scatter.points())
    assert passing == [1, 3, 6] and failing == [0, 2, 5]  # E has no σz: not drawn
    assert chart.pass_scatter.opts["brush"].color() != chart.fail_scatter.opts["brush"].color()
    assert sorted(int(s.data()) for s in chart.gap_scatter.points()) == [5]
    xs, ys = chart.front_line.getData()
    assert list(xs) == [140_000.0, 150_000.0, 200_000.0] and list(ys) == [100.0, 80.0, 50.0]
    assert sorted(int(s.data()) for s in chart.front_scatter.points()) == [0, 1, 3]
    sx, sy = chart.selected_marker.getData()
    assert (list(sx), list(sy)) == ([145_000.0], [120.0])
    assert chart.requirement_line.isVisible() and chart.requirement_line.value() == 100.0
    chart.set_points(HAND_MADE, selected=4)  # NaN row: nothing to highlight
    assert len(chart.selected_marker.getData()[0]) == 0


def test_the_requirement_line_follows_the_selected_row(chart):
    points = [point("a", 50.0, 1.0, required=40.0), point("b", 60.0, 2.0, required=80.0)]
    chart.set_points(points, selected=1)
    assert chart.requirement_line.value() == 80.0
    low, high = chart.plot.getViewBox().viewRange()[1]
    assert low <= 80.0 <= high
    chart.set_points(points, selected=None)  # two requirements and no selection: no line
    assert not chart.requirement_line.isVisible()


def test_relative_cost_is_an_option(chart):
    chart.set_points(HAND_MADE, selected=None, currency="USD")
    chart.x_choice.setCurrentIndex(1)
    assert chart.axis == "relative_cost"
    assert "relative cost" in chart.plot.getAxis("bottom").labelText
    xs, _ = chart.front_line.getData()
    assert list(xs) == [0.9, 1.0, 1.2, 1.5, 2.0]  # C, A, F, B, D: by relative cost C is cheapest
    chart.set_axis("bid_total")
    assert chart.x_choice.currentIndex() == 0


def _label_rects(chart):
    chart.layout_labels()
    return [label.sceneBoundingRect() for label in chart.labels]


def _assert_labels_apart(chart):
    rects = _label_rects(chart)
    assert rects
    for a, b in itertools.combinations(rects, 2):
        assert not a.intersects(b), (a, b)
    # And no label covers a point.
    view = chart.plot.getViewBox()
    for p in chart.points:
        if math.isfinite(p.x(chart.axis)) and math.isfinite(p.mean_sigma_z_m):
            centre = view.mapViewToScene(QPointF(p.x(chart.axis), p.mean_sigma_z_m))
            assert not any(r.contains(centre) for r in rects)


def test_labels_of_the_example_never_overlap_in_money_or_relative_cost(chart, qtbot, example_points):
    chart.set_points(example_points, selected=0)
    qtbot.wait(20)
    _assert_labels_apart(chart)
    named = sorted(r for rows in chart.label_rows for r in rows)
    assert len(named) == len(set(named))  # a row is named once at most
    chart.set_axis("relative_cost")
    qtbot.wait(20)
    _assert_labels_apart(chart)


def test_coinciding_points_share_one_label_and_close_ones_do_not_collide(chart, qtbot):
    points = [point("a", 100.0, 145_285.0), point("b", 100.0, 145_285.0), point("c", 101.0, 145_285.0),
              point("d", 100.0, 145_300.0), point("e", 300.0, 220_000.0, stereo=0.5)]
    chart.set_points(points, selected=None)
    qtbot.wait(20)
    texts = sorted(label.textItem.toPlainText() for label in chart.labels)
    assert "1, 2" in texts[0] or any(t.startswith("1, 2") for t in texts)  # equal points: one label
    assert "5⚠" in texts
    _assert_labels_apart(chart)
    chart.resize(300, 220)  # smaller: the labels are laid out again, still apart
    qtbot.wait(50)
    _assert_labels_apart(chart)


# Showing a window makes the offscreen platform plugin warn that it cannot do this; harmless.
@pytest.mark.qt_log_ignore("This plugin does not support propagateSizeHints")
def test_clicking_a_point_emits_its_row(chart, qtbot):
    chart.set_points(HAND_MADE, selected=None)
    qtbot.wait(20)
    view = chart.plot_widget
    scene_pos = chart.plot.getViewBox().mapViewToScene(QPointF(200_000.0, 50.0))  # point D, row 3
    pixel = view.mapFromScene(scene_pos)
    with qtbot.waitSignal(chart.scenario_clicked, timeout=2_000) as blocker:
        qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton, pos=pixel)
    assert blocker.args == [3]


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.floats(0, 400), st.floats(0, 300), st.floats(6, 40), st.floats(8, 16)),
                min_size=1, max_size=20))
def test_placed_labels_overlap_nothing_and_stay_inside(labels):
    # The placement works on plain floats (issue 24, item 16): checked here with Qt's own rectangles.
    from PySide6.QtCore import QRectF

    from planner_gui.qt.views.cost_chart import place_labels

    anchors = [(x, y) for x, y, _w, _h in labels]
    sizes = [(w, h) for _x, _y, w, h in labels]
    obstacles = [QRectF(x - 6, y - 6, 12, 12) for x, y in anchors]
    bounds = QRectF(0, 0, 400, 300)
    rects = place_labels(anchors, sizes, obstacles, bounds)
    assert len(rects) == len(labels)
    placed = [r for r in rects if r is not None]
    for rect, (w, h) in ((r, s) for r, s in zip(rects, sizes) if r is not None):
        assert bounds.contains(rect) and (rect.width(), rect.height()) == pytest.approx((w, h))
        assert not any(rect.intersects(o) for o in obstacles)
    for i, a in enumerate(placed):
        assert not any(a.intersects(b) for b in placed[i + 1:])
