"""The DEM's coarse overview the what-if map evaluates over (issue 24, item 9)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from planner_gui.terrain.dem import Dem
from planner_gui.terrain.overview import overview, overview_factor

UTM16 = "EPSG:32616"


def plane_dem(rows: int, cols: int, a: float, b: float, c: float, cell: float = 30.0) -> Dem:
    x0, y0 = 700_000.0, 4_000_000.0
    xs = x0 + (np.arange(cols) + 0.5) * cell
    ys = y0 - (np.arange(rows) + 0.5) * cell
    gx, gy = np.meshgrid(xs, ys)
    return Dem((a * (gx - x0) + b * (gy - y0) + c).astype(np.float64), x0, y0, cell, cell, UTM16)


@settings(max_examples=40, deadline=None)
@given(k=st.integers(2, 5), blocks_r=st.integers(1, 6), blocks_c=st.integers(1, 6),
       a=st.floats(-0.5, 0.5), b=st.floats(-0.5, 0.5))
def test_a_plane_averaged_is_the_plane_at_each_coarse_centre(k, blocks_r, blocks_c, a, b):
    # The mean of a plane over k × k cell centres is the plane at their centroid, which is the coarse
    # cell's centre x0 + (j + ½) k dx (hand algebra: the fine centres are symmetric about it).
    dem = plane_dem(blocks_r * k, blocks_c * k, a, b, 500.0)
    coarse = overview(dem, k)
    assert coarse.shape == (blocks_r, blocks_c)
    assert (coarse.dx, coarse.dy, coarse.x0, coarse.y0) == (30.0 * k, 30.0 * k, dem.x0, dem.y0)
    xs, ys = coarse.centres()
    gx, gy = np.meshgrid(xs, ys)
    expected = a * (gx - dem.x0) + b * (gy - dem.y0) + 500.0
    np.testing.assert_allclose(coarse.heights_m, expected, rtol=0, atol=2e-3)


def test_nodata_is_left_out_of_the_mean_and_an_all_nodata_block_stays_nodata():
    heights = np.array([[1.0, np.nan, 5.0, 7.0],
                        [3.0, 5.0, 9.0, 11.0],
                        [np.nan, np.nan, 2.0, 2.0],
                        [np.nan, np.nan, 2.0, 4.0]])
    coarse = overview(Dem(heights, 0.0, 0.0, 1.0, 1.0, UTM16), 2)
    assert coarse.heights_m[0, 0] == 3.0  # (1 + 3 + 5) / 3
    assert coarse.heights_m[0, 1] == 8.0  # (5 + 7 + 9 + 11) / 4
    assert math.isnan(coarse.heights_m[1, 0])
    assert coarse.heights_m[1, 1] == 2.5


def test_a_grid_not_a_multiple_of_k_keeps_its_last_cells_in_smaller_blocks():
    heights = np.arange(5 * 7, dtype=float).reshape(5, 7)
    coarse = overview(Dem(heights, 0.0, 0.0, 1.0, 1.0, UTM16), 3)
    assert coarse.shape == (2, 3)
    assert coarse.heights_m[1, 2] == heights[3:5, 6:7].mean()
    assert coarse.heights_m[0, 2] == heights[0:3, 6:7].mean()


def test_the_factor_is_the_smallest_that_brings_the_block_under_the_cells():
    dem = plane_dem(10, 10, 0.0, 0.0, 0.0, cell=30.0)
    # 100 km² of 900 m² cells: 111,111 cells; under 5,000 needs k² ≥ 22.2, k = 5.
    assert overview_factor(dem, 100e6, 5_000) == 5
    assert overview_factor(dem, 4.5e6, 5_000) == 1  # 5,000 cells: coarse enough
    assert overview_factor(dem, 4.6e6, 5_000) == 2
    assert overview(dem, 1) is dem


def test_a_block_of_known_area_gets_the_factor_and_the_cells_worked_out_by_hand():
    # A 5,400 m × 4,500 m block (24.3 km²) on a DEM of 30 m cells whose grid its corners lie on: 180 × 150 =
    # 27,000 DEM cells.  At most 5,000 overview cells: k = 2 would leave 27,000 / 4 = 6,750 > 5,000; k = 3
    # leaves 27,000 / 9 = 3,000 (60 × 50 cells of 90 m), more than 5,000 / 4.
    from planner_gui.geo.crs import to_wgs84
    from planner_gui.geo.located import make_block
    from planner_gui.terrain.grid import block_cells

    dem = plane_dem(300, 300, 0.0, 0.0, 100.0)  # 9 km a side from (700,000, 4,000,000)
    e0, n1 = dem.x0 + 90 * 20, dem.y0 - 90 * 20
    e1, n0 = e0 + 5_400.0, n1 - 4_500.0
    lon, lat = to_wgs84(UTM16, np.array([e0, e1, e1, e0]), np.array([n0, n0, n1, n1]))
    block = make_block(list(zip(lon.tolist(), lat.tolist())), heading_deg=0.0, crs=UTM16)
    area = block.frame.polygon_en.area
    assert area == pytest.approx(24.3e6, rel=1e-9)
    assert block_cells(dem, block)[0].size == 27_000
    k = overview_factor(dem, area, 5_000)
    assert k == 3
    assert block_cells(overview(dem, k), block)[0].size == 3_000
    assert block_cells(overview(dem, 2), block)[0].size == 6_750  # one finer breaks the bound
    # The search's screen asks for at most 4 × its fewest cells: at least 6,750 → at most 27,000: the DEM itself.
    assert overview_factor(dem, area, 4 * 6_750) == 1 and overview_factor(dem, area, 4 * 6_749) == 2


@settings(max_examples=200, deadline=None)
@given(cells=st.floats(1.0, 1e10), max_cells=st.integers(1, 100_000))
def test_the_factor_keeps_the_block_at_most_max_cells_and_more_than_a_quarter(cells, max_cells):
    dem = plane_dem(2, 2, 0.0, 0.0, 0.0, cell=30.0)
    k = overview_factor(dem, cells * 900.0, max_cells)
    c = cells * 900.0 / (30.0 * 30.0)
    assert c / k**2 <= max_cells * (1 + 1e-12)
    if k > 1:  # the smallest k: one finer holds too many, so more than a quarter of the bound
        assert c / (k - 1) ** 2 > max_cells * (1 - 1e-12) and c / k**2 > max_cells / 4
