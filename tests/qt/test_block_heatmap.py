"""Issue 13 item 6: the heatmap over the block, one colour scale for all scenarios, two scenarios compared."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("PySide6")
pytest.importorskip("pytestqt")

import planner_gui.qt  # noqa: E402,F401  (PySide6 before pyqtgraph)

from planner_gui.core.cost import BidInputs, bid_cost  # noqa: E402
from planner_gui.core.elevation_error import total_variance  # noqa: E402
from planner_gui.core.evaluation import error_budget  # noqa: E402
from planner_gui.core.geometry import height_above_terrain  # noqa: E402
from planner_gui.core.modes import viewing_mode  # noqa: E402
from planner_gui.project.scenario import Scenario  # noqa: E402
from planner_gui.qt.views.panel import ScenarioViewsPanel  # noqa: E402

pytestmark = pytest.mark.qt

# Same side, near 9 km, swath 37 km, lines 25 km apart: the region is G ∈ [9, 21] km, each strip
# [9, 34) km, so 13 km of every 25 km strip has no stereo.
GAPPY = Scenario.create(name="gappy", spacing_m=25_000.0)
OFFSET = Scenario.create(name="offset", altitude2_m=8_000.0, spacing_m=10_000.0)
BLOCK = BidInputs(block_width_m=80_000.0, block_length_m=30_000.0)


@pytest.fixture
def panel(qtbot):
    widget = ScenarioViewsPanel(grid=64, debounce_ms=0)
    qtbot.addWidget(widget)
    widget.set_block(BLOCK)
    yield widget
    widget.shutdown()


def show(qtbot, panel, scenario) -> None:
    with qtbot.waitSignal(panel.rendered, timeout=10_000):
        panel.show_scenario(scenario)


def expected_block(scenario: Scenario, columns: int, heights_by_strip) -> tuple[np.ndarray, np.ndarray]:
    """σz (NaN without stereo) at each column's centre from the geometry: u → strip k, G = near + u − k·d."""
    d, near = scenario.spacing_m, scenario.near_range_m
    region_stop = near + scenario.swath_m - d  # same side and offset: every line of the pair reaches
    u = (np.arange(columns) + 0.5) * BLOCK.block_width_m / columns
    k = np.floor(u / d).astype(int)
    g = near + u - k * d
    mode = viewing_mode(scenario)
    sigma = np.empty(columns)
    for i in range(columns):
        variances = mode.pair_variances_at(scenario, np.array([g[i]]), error_budget(scenario),
                                           heights_by_strip(k[i]))
        sigma[i] = math.sqrt(float(np.ravel(total_variance(variances))[0]))
    stereo = g <= region_stop
    return np.where(stereo, sigma, np.nan), stereo


def test_same_side_block_image_is_sigma_at_each_columns_ground_range(qtbot, panel):
    show(qtbot, panel, GAPPY)
    heatmap = panel.heatmap
    image = heatmap.image_data()
    block = heatmap.shown_block()
    assert block is not None and image.shape[0] == 1
    # The block's real extent: 80 km across, 30 km along (not a 0–12 km square strip).
    assert block.rect_km == (0.0, 0.0, 80.0, 30.0)
    h = GAPPY.altitude_m - GAPPY.terrain_m
    expected, stereo = expected_block(GAPPY, image.shape[1], lambda _k: (h, h))
    assert 0.4 < np.count_nonzero(~stereo) / stereo.size < 0.6  # 13/25 of each strip, the last cut
    np.testing.assert_allclose(image[0, stereo], expected[stereo], rtol=2e-7)  # float32 image
    # Without stereo: marked, drawn at the top level under grey hatching, and said on hover.
    np.testing.assert_array_equal(block.no_stereo[0], ~stereo)
    assert np.all(image[0, ~stereo] == heatmap.levels()[1])
    assert heatmap.gap_item.image is not None
    assert block.gaps_km[0] == pytest.approx((12.0, 25.0), abs=80 / image.shape[1])
    assert "no stereo" in heatmap.readout_at(20.0, 5.0)
    # At u = 1 km the nearest line sees the point at G = 10 km.
    assert "G 10.0" in heatmap.readout_at(1.0, 5.0)


def least_squares_block(scenario: Scenario, columns: int, lines: list[tuple[float, float]]) -> np.ndarray:
    """σz (NaN without stereo) at each column's centre by the least squares of every line whose swath holds
    it (SPEC §16), written here: each image gives g·dx − v·dz = R·dR + g·da − v·db, weight 1/var, and
    σz² = [(AᵀWA)⁻¹]₂₂ by a 2 × 2 inverse; stereo where two rays converge by ≥ 1°."""
    near, far = scenario.near_range_m, scenario.near_range_m + scenario.swath_m
    u = (np.arange(columns) + 0.5) * BLOCK.block_width_m / columns
    sr, sa, sv = scenario.sigma_range_m, scenario.sigma_across_m, scenario.sigma_vertical_m
    sigma = np.full(columns, np.nan)
    for i, x in enumerate(u):
        seen = [(x - a, h - scenario.terrain_m) for a, h in lines if near - 1e-6 <= x - a <= far + 1e-6]
        angles = [math.atan2(v, -g) for g, v in seen]
        if len(seen) < 2 or max(angles) - min(angles) < math.radians(1.0):
            continue
        a_matrix = np.array([[g, -v] for g, v in seen])
        weights = np.array([1.0 / ((g * g + v * v) * sr**2 + g * g * sa**2 + v * v * sv**2) for g, v in seen])
        normal = a_matrix.T @ (weights[:, None] * a_matrix)
        sigma[i] = math.sqrt(np.linalg.inv(normal)[1, 1])
    return sigma


def test_offset_altitudes_alternate_from_strip_to_strip(qtbot, panel):
    # SPEC §16 (replacing §10's one pair per strip): every line whose swath holds a point, by least squares.
    # The mode's layout: ⌈B/d⌉ + 1 lines every d from −near − d, the first at altitude2_m, then alternating.
    show(qtbot, panel, OFFSET)
    image = panel.heatmap.image_data()
    d, near = OFFSET.spacing_m, OFFSET.near_range_m
    count = math.ceil(BLOCK.block_width_m / d) + 1
    lines = [(-near - d + j * d, OFFSET.altitude2_m if j % 2 == 0 else OFFSET.altitude_m) for j in range(count)]
    expected = least_squares_block(OFFSET, image.shape[1], lines)
    finite = np.isfinite(expected)
    assert finite.mean() > 0.5
    np.testing.assert_allclose(image[0, finite], expected[finite], rtol=2e-6)  # float32 image
    assert np.all(image[0, ~finite] == panel.heatmap.levels()[1])
    # Strips 0 and 1 at the same place in the strip: the heights swap, so σz differs.
    columns_per_strip = image.shape[1] * OFFSET.spacing_m / BLOCK.block_width_m
    assert columns_per_strip == int(columns_per_strip)
    assert image[0, 0] != image[0, int(columns_per_strip)]


def test_region_switch_keeps_the_papers_overlap(qtbot, panel):
    show(qtbot, panel, GAPPY)
    panel.set_heatmap_extent("region")
    assert panel.heatmap.shown_block() is None
    x0, _y0, w, _h = panel.heatmap.data.rect_km
    assert (x0, w) == pytest.approx((9.0, 12.0))
    panel.set_heatmap_extent("block")
    assert panel.heatmap.shown_block().rect_km[2] == 80.0


def test_one_colour_scale_keeps_the_levels_across_rows(qtbot, make_window, settings):
    window = make_window()
    panel = window.views_panel
    action = window.comparison.shared_scale_action
    assert not action.isChecked()
    action.setChecked(True)
    # The scale is over every row's max σz: the table's worker computes them (asked for by the scale), and
    # the scale follows as they come in.  Once all are in, it is the table's largest.
    assert window.model.wait_summaries()
    qtbot.waitUntil(lambda: panel.heatmap.levels() == (0.0, 600.0), timeout=10_000)
    levels = []
    for row in (0, 1, 22):  # Fig. 4 realistic (max 396 m), optimistic (123 m), a right angle
        window.select_row(row)
        qtbot.waitUntil(lambda r=row: panel.data is not None and panel.data.scenario == window.document.scenarios[r],
                        timeout=10_000)
        levels.append(panel.heatmap.levels())
    # The largest max σz of the example table is 549 m (Table 2, realistic, h 6 km, n = 2): up to 600 m.
    assert levels == [(0.0, 600.0)] * 3
    assert panel.heatmap.image_item.levels[1] == pytest.approx(600.0)
    action.setChecked(False)
    assert panel.heatmap.levels() == (0.0, 250.0)  # the right angle's own: max σz 237 m
    # Remembered: a new window starts with it on.
    action.setChecked(True)
    again = make_window()
    assert again.comparison.shared_scale_action.isChecked()


def test_compare_two_scenarios_on_one_scale_with_both_bids(qtbot, window):
    window.table.select_rows(0)
    window.table.selectionModel().select(window.table.cell_index(28, 0),
                                         window.table.selectionModel().SelectionFlag.Select)
    assert window.table.selected_rows() == [0, 28]
    dialog = window.comparison.compare()
    assert dialog is not None
    with qtbot.waitSignal(dialog.ready, timeout=20_000):
        pass
    first, second = (window.document.scenarios[r] for r in (0, 28))
    # Own scales would be 0–400 m and 0–150 m (max σz 396 and 111 m): compared, both 0–400 m.
    assert [h.levels() for h in dialog.heatmaps] == [(0.0, 400.0), (0.0, 400.0)]
    y_ranges = [p.plot.getViewBox().viewRange()[1] for p in dialog.profiles]
    assert y_ranges[0] == pytest.approx(y_ranges[1])
    bid = window.document.project.bid
    rows = dialog.bid_rows()
    for column, scenario in enumerate((first, second)):
        total = bid_cost(scenario, bid).grand_total
        assert float(rows["Grand total"][column].replace(",", "")) == pytest.approx(total, abs=0.5)
    assert rows["Grand total"][0] != rows["Grand total"][1]
    dialog.close()


def test_compare_asks_for_two_rows(window):
    window.table.select_rows(0)
    assert window.comparison.compare() is None
    assert "Select two scenarios" in window.statusBar().currentMessage()


def test_a_located_block_is_drawn_over_its_own_extent():
    from planner_gui.geo.located import make_block
    from planner_gui.viewdata import prepare_view_data

    located = make_block([(-122.61, 47.02), (-122.1, 47.02), (-122.1, 47.35), (-122.61, 47.35)])
    data = prepare_view_data(GAPPY, 32, bid=BLOCK, located=located)
    frame = located.frame
    # The lines run east-west (heading ≈ 90°, along the longer side): across is the 0.33° of latitude,
    # 36.7 km, along the 0.51° of longitude at 47.2° N, 38.6 km; not the bid inputs' 80 × 30 km.
    assert located.heading_deg == pytest.approx(90.0, abs=1.0)
    assert data.block_image.rect_km == pytest.approx((0.0, 0.0, frame.width_m / 1000, frame.length_m / 1000))
    assert data.block_image.rect_km[2] == pytest.approx(36.7, abs=0.4)
    assert data.block_image.rect_km[3] == pytest.approx(38.6, abs=0.4)
    assert data.block_image.located
