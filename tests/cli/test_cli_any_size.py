"""The command line over a DEM of any size (SPEC §19): a 7201 × 7201 grid (more cells than one read takes)
under the example's block, and a DEM whose window under the block is itself too large to hold, evaluated
by windows.  The reference is the example's own small DEM, held whole in memory."""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest

from planner_gui.resources import resources_dir

EXAMPLES = resources_dir() / "examples"
SIDE = 7201
STEP = 1.0 / 1200.0


@pytest.fixture
def projects(tmp_path):
    """The example naming its GeoTIFF, and the same naming a 7201 × 7201 VRT (GDAL's gdalbuildvrt) that holds
    the tile 3000 cells from its corner, NODATA elsewhere."""
    if shutil.which("gdalbuildvrt") is None:
        pytest.skip("gdal-bin is not installed")
    shutil.copytree(EXAMPLES / "terrain", tmp_path / "terrain")
    text = (EXAMPLES / "terrain-jacksboro.json").read_text()
    small = tmp_path / "small.json"
    small.write_text(text.replace("terrain/jacksboro.asc", "terrain/jacksboro.tif"))
    x0, top = -84.41375 - 3000 * STEP, 36.732916666666668 + 3000 * STEP
    vrt = tmp_path / "terrain" / "big.vrt"
    subprocess.run(["gdalbuildvrt", "-q", "-te", repr(x0), repr(top - SIDE * STEP), repr(x0 + SIDE * STEP), repr(top),
                    "-tr", repr(STEP), repr(STEP), "-vrtnodata", "-9999", str(vrt),
                    str(tmp_path / "terrain" / "jacksboro.tif")], check=True)
    big = tmp_path / "big.json"
    big.write_text(text.replace("terrain/jacksboro.asc", "terrain/big.vrt"))
    return small, big


def evaluated(capsys, project) -> list[dict]:
    from planner_gui.cli import main

    assert main(["evaluate", str(project), "--json"]) == 0
    return [s["terrain"] for s in json.loads(capsys.readouterr().out)["scenarios"]]


def assert_same(found: list[dict], expected: list[dict]) -> None:
    assert len(found) == len(expected)
    for f, e in zip(found, expected):
        assert f["cells"] == e["cells"]
        for key, value in e.items():
            assert f[key] == pytest.approx(value, rel=1e-6, abs=1e-12), key


def test_evaluate_over_a_7201_square_dem_reads_the_window_under_the_block(capsys, projects):
    small, big = projects
    assert_same(evaluated(capsys, big), evaluated(capsys, small))


def test_evaluate_and_export_by_windows_when_the_window_is_too_large_to_hold(capsys, projects, monkeypatch, tmp_path):
    from planner_gui.cli import main

    small, big = projects
    expected = evaluated(capsys, small)
    monkeypatch.setattr("planner_gui.terrain.source.HELD_CELLS", 5_000)  # less than the block's window
    assert_same(evaluated(capsys, big), expected)
    assert main(["evaluate", str(big)]) == 0
    assert f"Over the terrain (big.vrt, {expected[0]['cells']:,} cells in the block" in capsys.readouterr().out
    pdf = tmp_path / "bid.pdf"
    assert main(["export", str(big), "-o", str(pdf)]) == 0
    text = subprocess.run(["pdftotext", "-layout", str(pdf), "-"], capture_output=True, text=True, check=True).stdout
    assert "7,201 × 7,201 cells of 3″ × 3″" in " ".join(text.split())  # the file's grid, not the map's sample
