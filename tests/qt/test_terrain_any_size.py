"""The app over a DEM of any size (SPEC §19): a 7201 × 7201 grid (51.9 M cells, more than one read takes)
under the Jacksboro block, and a DEM whose window is itself too large to hold, evaluated by windows.

Refused before ("more than the 25,000,000 cells the planner holds").  The reference is the same block over
the example's own small DEM, evaluated held in memory: the big grid holds the same heights under the block.
"""

from __future__ import annotations

import shutil
import subprocess

import pytest

pytest.importorskip("PySide6")

from planner_gui.project.fileformat import load  # noqa: E402
from planner_gui.project.terrain import PENDING, project_dem, scenario_terrain  # noqa: E402
from planner_gui.terrain.dem import Dem  # noqa: E402
from planner_gui.terrain.source import DemFile  # noqa: E402

pytestmark = pytest.mark.qt
SIDE = 7201
STEP = 1.0 / 1200.0  # the example DEM's 3″


@pytest.fixture
def big_dem(terrain_project):
    """A VRT (made by GDAL's own gdalbuildvrt) of 7201 × 7201 cells with the example's tile 3000 cells from
    its corner, NODATA elsewhere."""
    if shutil.which("gdalbuildvrt") is None:
        pytest.skip("gdal-bin is not installed")
    tile = terrain_project.parent / "terrain" / "jacksboro.tif"
    x0, top = -84.41375 - 3000 * STEP, 36.732916666666668 + 3000 * STEP
    out = terrain_project.parent / "terrain" / "big.vrt"
    subprocess.run(["gdalbuildvrt", "-q", "-te", repr(x0), repr(top - SIDE * STEP), repr(x0 + SIDE * STEP), repr(top),
                    "-tr", repr(STEP), repr(STEP), "-vrtnodata", "-9999", str(out), str(tile)], check=True)
    info = subprocess.run(["gdalinfo", str(out)], check=True, capture_output=True, text=True).stdout
    assert f"Size is {SIDE}, {SIDE}" in info
    return out


@pytest.fixture
def tif_project(terrain_project):
    """The example naming its DEM as the GeoTIFF (the same heights as its ASCII grid; read by windows)."""
    terrain_project.write_text(terrain_project.read_text().replace("terrain/jacksboro.asc", "terrain/jacksboro.tif"))
    return terrain_project


def held_figures(project, index):
    """The scenario over the example's own DEM (small: held whole)."""
    return scenario_terrain(project, index, project_dem(project, None)).figures


def test_a_7201_square_dem_under_the_block_is_taken_and_evaluated(make_window, qtbot, tif_project, big_dem):
    expected = held_figures(_absolute(load(tif_project), tif_project), 0)
    window = make_window(tif_project)
    assert window.block_actions.set_terrain(str(big_dem))
    assert "big.vrt, 7,201 × 7,201 cells, read by windows" in window.statusBar().currentMessage()
    view = window.terrain_map
    window.select_row(0)
    qtbot.waitUntil(lambda: view.data is not None and "big.vrt" in view.data.result.dem.path, timeout=60_000)
    figures = view.data.result.figures
    assert figures.cells == expected.cells
    assert figures.share_within_requirement == pytest.approx(expected.share_within_requirement, abs=1e-12)
    assert figures.le90_m == pytest.approx(expected.le90_m, rel=1e-6)
    qtbot.waitUntil(lambda: window.document.terrain_figures(0) not in (PENDING, None), timeout=60_000)
    assert window.document.terrain_figures(0).le90_m == pytest.approx(expected.le90_m, rel=1e-6)
    view.wait()


def test_a_dem_whose_window_is_too_large_to_hold_is_evaluated_by_windows(make_window, qtbot, tif_project,
                                                                         monkeypatch):
    reference = _absolute(load(tif_project), tif_project)
    expected = held_figures(reference, 0)
    monkeypatch.setattr("planner_gui.terrain.source.HELD_CELLS", 5_000)  # less than the block's window
    assert isinstance(project_dem(reference, None), DemFile)
    from child_lanes import patched_lane

    import planner_gui.project.terrain_process as terrain_process

    lane = patched_lane({"planner_gui.terrain.source.HELD_CELLS": 5_000})  # the window's child, too
    monkeypatch.setitem(terrain_process._LANES, "terrain", lane)
    window = make_window(tif_project)
    view = window.terrain_map
    window.select_row(0)
    try:
        qtbot.waitUntil(lambda: view.data is not None, timeout=60_000)
        view.wait()
        window.document.terrain.wait(60)
    finally:
        lane.close()
    result = view.data.result
    assert set(result.variances) == {"range", "across", "vertical", "orthogonality"}  # the read-out's shares
    assert result.figures.cells == expected.cells
    assert result.figures.share_within_requirement == pytest.approx(expected.share_within_requirement, abs=1e-12)
    assert result.figures.mean_sigma_z_m == pytest.approx(expected.mean_sigma_z_m, rel=1e-9)
    text = view.data.describe(*_a_visible_cell(view.data))
    assert "σz" in text and "range" in text and "%" in text, text  # each source's share, as over a held DEM
    view.wait()


def _absolute(project, project_file):
    """``project`` with its DEM's path made absolute (read without the project file beside it)."""
    import dataclasses

    from planner_gui.project.terrain import terrain_path

    block = project.block
    terrain = {**block.extra["terrain"], "path": str(terrain_path(project, project_file))}
    return dataclasses.replace(project, block=dataclasses.replace(block, extra={**block.extra, "terrain": terrain}))


def _a_visible_cell(data):
    import numpy as np

    i, j = np.argwhere(data.result.mask == 0)[0]
    dem: Dem = data.result.dem
    return dem.x0 + (j + 0.5) * dem.dx, dem.y0 - (i + 0.5) * dem.dy


def test_the_what_if_map_over_a_dem_too_large_to_hold_is_on_its_overview(make_window, qtbot, tif_project,
                                                                        monkeypatch):
    from planner_gui.terrain.dem import read_dem
    from planner_gui.terrain.evaluate import evaluate_terrain
    from planner_gui.terrain.overview import overview

    monkeypatch.setattr("planner_gui.terrain.source.HELD_CELLS", 5_000)
    window = make_window(tif_project)
    row = 3
    window.select_row(row)
    window.whatif_action.trigger()
    view = window.whatif
    qtbot.waitUntil(lambda: view.row == row, timeout=10_000)
    for axis, (start, stop, points) in ((view.x_axis, (1_500.0, 2_500.0, 3)), (view.y_axis, (5_000.0, 7_000.0, 3))):
        axis.start.setValue(start)
        axis.stop.setValue(stop)
        axis.points.setValue(points)
    with qtbot.waitSignal(view.mapped, timeout=180_000):
        assert view.compute()
    assert "coarse overview of the DEM" in view.caption
    factor = int(view.caption.split(" × ")[0].rsplit("(", 1)[1])
    project = _absolute(window.document.project, tif_project)
    # The held DEM's overview: its k × k blocks counted from the DEM's corner, the file's from its window's,
    # so the two overviews' cells differ a little and their shares with them.
    whole = read_dem(project.block.extra["terrain"]["path"])
    figures = evaluate_terrain(project.scenarios[row], project.block, overview(whole, factor),
                               project.bid.run_in_m).figures
    assert view.result.share_within_requirement[1, 1] == pytest.approx(figures.share_within_requirement, abs=0.05)
    assert view.result.share_within_requirement[1, 1] < 1.0  # the ridges' shadow and layover, as held
    window.terrain_map.wait()
    window.document.terrain.wait(20)
