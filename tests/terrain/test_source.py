"""A DEM too large to hold (SPEC §19): read and evaluated by windows, with the held DEM's figures.

The held route (`evaluate_terrain` over the DEM in memory) is the reference, checked against the paper and
hand-drawn rays in test_evaluate.py; the overview is checked against block means computed here.
"""

from __future__ import annotations

import numpy as np
import pytest
import rasterio
from affine import Affine

from planner_gui.core.cost import BidInputs
from planner_gui.core.evaluation import evaluate
from planner_gui.geo.located import make_block
from planner_gui.project.accuracy_statement import accuracy_statement
from planner_gui.project.scenario import Scenario
from planner_gui.terrain.dem import Dem, read_dem
from planner_gui.terrain.evaluate import OUTSIDE, VISIBLE, TerrainCancelled, evaluate_terrain
from planner_gui.terrain.source import DemFile, dem_overview, open_dem, reach, terrain_figures, terrain_result
from rough_terrain import CRS, RING, SAME_SIDE, rough_dem


def geotiff_of(dem: Dem, path) -> str:
    """``dem`` written as a tiled GeoTIFF (NaN as NODATA), as a user's DEM file."""
    rows, cols = dem.shape
    with rasterio.open(path, "w", driver="GTiff", height=rows, width=cols, count=1, dtype="float32", crs=dem.crs,
                       transform=Affine(dem.dx, 0.0, dem.x0, 0.0, -dem.dy, dem.y0), nodata=-9999.0, tiled=True,
                       blockxsize=64, blockysize=64) as out:
        out.write(np.where(np.isnan(dem.heights_m), -9999.0, dem.heights_m).astype(np.float32), 1)
    return str(path)


@pytest.fixture(scope="module")
def rough_file(tmp_path_factory):
    dem = rough_dem()
    return dem, geotiff_of(dem, tmp_path_factory.mktemp("dem") / "rough.tif")


@pytest.mark.parametrize("mode", [dict(), dict(mode="right-angle", spacing_m=4000.0, sigma_ortho_deg=0.1)])
def test_a_dem_file_gives_the_held_dems_figures_and_a_sampled_map(rough_file, mode):
    held, path = rough_file
    scenario = Scenario.create(**{**SAME_SIDE, **mode})
    block = make_block(RING, heading_deg=20.0, crs=CRS)
    whole = evaluate_terrain(scenario, block, held)
    cells = int(np.count_nonzero(whole.mask != OUTSIDE))
    limit = cells // 6
    sampled = terrain_result(scenario, block, DemFile(path), map_cells=limit)
    f, g = sampled.figures, whole.figures
    assert f.cells == g.cells == cells
    for name in ("share_within_requirement", "share_shadow", "share_layover", "share_no_stereo"):
        assert getattr(f, name) == pytest.approx(getattr(g, name), abs=1e-12), name
    assert f.mean_sigma_z_m == pytest.approx(g.mean_sigma_z_m, rel=1e-9)
    assert f.le90_m == pytest.approx(g.le90_m, rel=1e-6)
    # The map: every k-th cell a side of the held grid (the middle cell of each k × k block), on a grid k
    # times coarser whose corner lies on the held grid.
    dem = sampled.dem
    k = round(dem.dx / held.dx)
    assert k >= 3 and sampled.mask.size <= limit  # the map's cells within the limit (its canvas is the block's box)
    assert dem.dx == pytest.approx(k * held.dx) and dem.dy == pytest.approx(k * held.dy)
    row0, col0 = round((held.y0 - dem.y0) / held.dy), round((dem.x0 - held.x0) / held.dx)
    assert (held.y0 - row0 * held.dy, held.x0 + col0 * held.dx) == pytest.approx((dem.y0, dem.x0))
    i, j = np.indices(sampled.mask.shape)
    rows, cols = row0 + i * k + k // 2, col0 + j * k + k // 2
    inside = (rows < held.shape[0]) & (cols < held.shape[1])
    np.testing.assert_array_equal(sampled.mask[inside], whole.mask[rows[inside], cols[inside]])
    np.testing.assert_array_equal(sampled.sigma_z_m[inside], whole.sigma_z_m[rows[inside], cols[inside]])
    block_cells = inside & (sampled.mask != OUTSIDE)  # heights are kept under the block's cells
    np.testing.assert_array_equal(dem.heights_m[block_cells], held.heights_m[rows[block_cells], cols[block_cells]])
    # Each source's σz² at the sampled cells (the map's read-out under the mouse), as the held route has it.
    held_cells, sampled_cells = np.flatnonzero(whole.mask.ravel() != OUTSIDE), np.flatnonzero(sampled.mask.ravel() != OUTSIDE)
    assert set(sampled.variances) == set(whole.variances)
    for source, values in whole.variances.items():
        grid = np.full(whole.mask.size, np.nan, dtype=np.float32)
        grid[held_cells] = values
        expected = grid.reshape(whole.mask.shape)[rows[block_cells], cols[block_cells]]
        got = np.full(sampled.mask.size, np.nan, dtype=np.float32)
        got[sampled_cells] = sampled.variances[source]
        np.testing.assert_array_equal(got.reshape(sampled.mask.shape)[block_cells], expected, err_msg=source)
    assert np.count_nonzero(sampled.mask != OUTSIDE) == pytest.approx(cells / k**2, rel=0.1)
    assert any(f"every {k}{'rd' if k == 3 else 'th'} cell" in note for note in dem.notes)
    assert terrain_figures(scenario, block, DemFile(path)) == f


def test_open_dem_holds_what_fits_and_names_the_file_beyond(rough_file):
    held, path = rough_file
    assert isinstance(open_dem(path), Dem)
    assert open_dem(path, max_cells=held.shape[0] * held.shape[1] - 1) == DemFile(path)
    block = make_block(RING, heading_deg=0.0, crs=CRS)
    scenario = Scenario.create(**SAME_SIDE)
    window = open_dem(path, reach(block, [scenario]), max_cells=held.shape[0] * held.shape[1] - 1)
    assert isinstance(window, Dem) and window.shape[0] * window.shape[1] < held.shape[0] * held.shape[1]
    assert window.whole_shape == held.shape


def test_a_cancelled_windowed_evaluation_stops(rough_file):
    _held, path = rough_file
    block = make_block(RING, heading_deg=0.0, crs=CRS)
    seen = []
    with pytest.raises(TerrainCancelled):
        terrain_result(Scenario.create(**SAME_SIDE), block, DemFile(path), progress=seen.append,
                       cancelled=lambda: len(seen) > 3)
    assert 0 < len(seen) <= 5 and seen[-1] < 1.0


@pytest.mark.parametrize("factor", [2, 5])
def test_the_overview_of_a_file_is_the_mean_of_its_cells(rough_file, factor):
    held, path = rough_file
    block = make_block(RING, heading_deg=0.0, crs=CRS)
    coarse = dem_overview(DemFile(path), factor, reach(block, [Scenario.create(**SAME_SIDE)]))
    assert coarse.dx == pytest.approx(factor * held.dx)
    row0, col0 = round((held.y0 - coarse.y0) / held.dy), round((coarse.x0 - held.x0) / held.dx)
    expected = np.full(coarse.shape, np.nan)
    for i in range(coarse.shape[0]):
        for j in range(coarse.shape[1]):
            cells = held.heights_m[row0 + i * factor:row0 + (i + 1) * factor,
                                   col0 + j * factor:col0 + (j + 1) * factor].astype(np.float64)
            if np.isfinite(cells).any():
                expected[i, j] = np.nanmean(cells)
    np.testing.assert_allclose(coarse.heights_m, expected, rtol=1e-5, atol=1e-3)
    assert np.isnan(expected).any() or np.isfinite(coarse.heights_m).all()
    # The held route averages the same cells when its corner is the same.
    assert read_dem(path, factor=factor).dx == pytest.approx(factor * held.dx)


def test_an_ascii_grid_beyond_what_is_held_is_read_once_and_evaluated_by_windows(rough_file, tmp_path):
    import shutil
    import subprocess

    if shutil.which("gdal_translate") is None:
        pytest.skip("gdal-bin is not installed")
    held, path = rough_file
    asc = tmp_path / "rough.asc"
    subprocess.run(["gdal_translate", "-q", "-of", "AAIGrid", path, str(asc)], check=True)  # GDAL writes it
    opened = open_dem(asc, max_cells=1_000)
    assert isinstance(opened, DemFile) and opened.held is not None and opened.held.shape == held.shape
    block = make_block(RING, heading_deg=10.0, crs=CRS)
    scenario = Scenario.create(**SAME_SIDE)
    expected = evaluate_terrain(scenario, block, held).figures
    found = terrain_figures(scenario, block, opened)
    assert found.cells == expected.cells
    assert found.share_within_requirement == pytest.approx(expected.share_within_requirement, abs=1e-12)
    assert found.le90_m == pytest.approx(expected.le90_m, rel=1e-6)


def test_a_whole_overview_whose_last_blocks_reach_past_the_grid_averages_only_its_cells(rough_file):
    held, path = rough_file
    factor = 7
    rows, cols = held.shape
    assert rows % factor and cols % factor  # the last row and column of blocks are part blocks
    coarse = read_dem(path, factor=factor)
    assert coarse.shape == (-(-rows // factor), -(-cols // factor))
    i, j = coarse.shape[0] - 1, coarse.shape[1] - 1
    for r, c in ((0, 0), (i, 3), (2, j), (i, j)):
        cells = held.heights_m[r * factor:(r + 1) * factor, c * factor:(c + 1) * factor].astype(np.float64)
        assert coarse.heights_m[r, c] == pytest.approx(np.nanmean(cells), rel=1e-6)


def every_cell_rmse_z(result) -> float:
    """√(mean σz²) over the visible cells of a result's grids, by hand (equal weights: a projected grid)."""
    visible = result.mask == VISIBLE
    sigma = result.sigma_z_m[visible].astype(np.float64)
    assert np.isfinite(sigma).all() and np.isnan(result.sigma_z_m[(result.mask != VISIBLE)]).all()
    return float(np.sqrt(np.sum(sigma * sigma) / sigma.size))


@pytest.mark.parametrize("mode", [dict(), dict(mode="right-angle", spacing_m=4000.0, sigma_ortho_deg=0.1)])
def test_the_rmsez_of_a_dem_read_by_windows_is_over_every_cell(rough_file, monkeypatch, mode):
    held, path = rough_file
    scenario = Scenario.create(**{**SAME_SIDE, **mode})
    block = make_block(RING, heading_deg=20.0, crs=CRS)
    whole = evaluate_terrain(scenario, block, held)
    cells = int(np.count_nonzero(whole.mask != OUTSIDE))
    monkeypatch.setattr("planner_gui.terrain.source.HELD_CELLS", cells // 4)  # less than the block's window
    opened = open_dem(path, reach(block, [scenario]))
    assert isinstance(opened, DemFile)
    sampled = terrain_result(scenario, block, opened, map_cells=cells // 6)
    assert sampled.sampled >= 3
    expected = every_cell_rmse_z(whole)
    assert sampled.figures.rmse_z_m == pytest.approx(whole.figures.rmse_z_m, rel=1e-9)
    assert whole.figures.rmse_z_m == pytest.approx(expected, rel=1e-9)
    assert sampled.figures.rmse_z_m == pytest.approx(expected, rel=1e-9)
    assert terrain_figures(scenario, block, opened).rmse_z_m == sampled.figures.rmse_z_m
    # Never below the mean σz (Jensen), above it where σz varies.
    assert whole.figures.rmse_z_m > whole.figures.mean_sigma_z_m
    # The statement over the DEM file takes it, not the sampled map's root mean square.
    sampled_map = every_cell_rmse_z(sampled)
    assert abs(sampled_map - expected) > 1e-4 * expected  # the sampled map's cells give another number
    evaluation = evaluate(scenario, 8)
    statement = accuracy_statement(scenario, evaluation, BidInputs(), block, sampled)
    assert statement.over_terrain and statement.rmse_z_m == pytest.approx(expected, rel=1e-9)
    assert accuracy_statement(scenario, evaluation, BidInputs(), block, whole).rmse_z_m == pytest.approx(
        expected, rel=1e-9)
    assert statement.le90_m == pytest.approx(1.6449 * expected, rel=1e-4)  # the legacy figures from it

