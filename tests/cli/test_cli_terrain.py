"""planner-gui terrain and evaluate --json over the project's DEM; terrain.path in the project file."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from planner_gui.core.plan_error import PlanError
from planner_gui.project import fileformat
from planner_gui.resources import resources_dir

EXAMPLE = resources_dir() / "examples" / "terrain-jacksboro.json"
EXAMPLES = resources_dir() / "examples"
TERRAIN_KEYS = {"mean_sigma_z_m", "le90_m", "share_within_requirement", "share_shadow", "share_layover",
                "share_no_stereo"}


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "planner_gui", *args], capture_output=True, text=True, timeout=120)


def read_grid(path):
    lines = path.read_text().splitlines()
    header = {k.lower(): float(v) for k, v in (line.split() for line in lines[:6])}
    values = np.array([[float(v) for v in line.split()] for line in lines[6:]])
    return header, values


def test_evaluate_json_has_the_terrain_figures_of_every_scenario():
    result = run("evaluate", str(EXAMPLE), "--json", "--resolution", "32")
    assert result.returncode == 0, result.stderr
    scenarios = json.loads(result.stdout)["scenarios"]
    assert len(scenarios) >= 4
    for scenario in scenarios:
        terrain = scenario["terrain"]
        assert TERRAIN_KEYS <= set(terrain)
        assert 0 <= terrain["share_within_requirement"] <= 1 - terrain["share_shadow"] - terrain["share_no_stereo"] + 1e-12
    # The steep look (near 1 km under 6 km) lays over on the Pine Mountain slopes; the low one shadows.
    # SPEC §16: a cell counts as layover only when no visible pair of its other images remains (the
    # steep look's 4.5 % of Jacksboro; §12's fixed pair gave more), so the bar is 3 %.
    by_name = {s["name"]: s["terrain"] for s in scenarios}
    assert any(t["share_layover"] > 0.05 for t in by_name.values())  # the steep look: 5.4 % (tests/terrain)
    assert any(t["share_shadow"] > 0.05 for t in by_name.values())


def test_evaluate_json_without_terrain_has_no_terrain_key():
    from planner_gui.resources import example_project_path

    result = run("evaluate", str(example_project_path()), "--json", "--resolution", "8")
    assert result.returncode == 0
    assert all("terrain" not in s for s in json.loads(result.stdout)["scenarios"])


def test_evaluate_text_has_a_table_over_the_terrain_with_the_json_figures():
    from planner_gui.textformat import percent

    text = run("evaluate", str(EXAMPLE), "--resolution", "16")
    data = run("evaluate", str(EXAMPLE), "--json", "--resolution", "16")
    assert text.returncode == data.returncode == 0, text.stderr
    section = text.stdout.split("Over the terrain (jacksboro.asc, ", 1)[1]
    for scenario in json.loads(data.stdout)["scenarios"]:
        t = scenario["terrain"]
        row = next(line for line in section.splitlines() if line.startswith(scenario["name"]))
        expected = [f"{t['mean_sigma_z_m']:.1f}", f"{t['rmse_z_m']:.1f}", f"{t['le90_m']:.1f}",
                    percent(t["share_within_requirement"]),
                    percent(t["share_shadow"]), percent(t["share_layover"]), percent(t["share_no_stereo"])]
        assert row[len(scenario["name"]):].split() == " ".join(expected).split(), row
    plain = run("evaluate", str(resources_dir() / "examples" / "gems-1975.json"), "--resolution", "8")
    assert "Over the terrain" not in plain.stdout


def test_terrain_writes_sigma_and_mask_on_the_dems_grid_with_prj(tmp_path):
    sigma_path, mask_path = tmp_path / "sigma.asc", tmp_path / "mask.asc"
    result = run("terrain", str(EXAMPLE), "--scenario", "4", "-o", str(sigma_path), "--mask", str(mask_path))
    assert result.returncode == 0, result.stderr
    dem_header, dem = read_grid(resources_dir() / "examples" / "terrain" / "jacksboro.asc")
    header, sigma = read_grid(sigma_path)
    _mask_header, mask = read_grid(mask_path)
    # On the DEM's grid, cropped to the block's window (SPEC §18): a whole number of cells from its corner,
    # and the first and last rows and columns each hold a cell of the block.
    assert sigma.shape == mask.shape and sigma.shape[0] < 344 and sigma.shape[1] < 403
    assert header["cellsize"] == pytest.approx(dem_header["cellsize"], abs=1e-12)
    for corner in ("xllcorner", "yllcorner"):
        cells = (header[corner] - dem_header[corner]) / dem_header["cellsize"]
        assert cells == pytest.approx(round(cells), abs=1e-6) and cells >= 0
    outside = mask == -9999
    for edge in (~outside[0], ~outside[-1], ~outside[:, 0], ~outside[:, -1]):
        assert edge.any()
    assert 0 < np.count_nonzero(~outside) < mask.size
    assert set(np.unique(mask[~outside])) <= {0, 1, 2, 3, 4}
    # σz where the mask says visible stereo, NODATA outside the block and wherever masked.
    assert (sigma[outside] == -9999).all()
    assert (sigma[(mask > 0) & ~outside] == -9999).all()
    assert (sigma[mask == 0] > 0).all()
    assert np.count_nonzero(mask == 2) > 0
    assert "GEOGCS" in sigma_path.with_suffix(".prj").read_text()
    # Its RMSEz: the root mean square of the σz cells written, each weighted by its ground (in degrees, a
    # row's cells cover cos(latitude) of the equator's), to the 0.1 m printed.
    rows = sigma.shape[0]
    latitude = header["yllcorner"] + (rows - np.arange(rows) - 0.5) * header["cellsize"]
    weight = np.broadcast_to(np.cos(np.radians(latitude))[:, None], sigma.shape)
    visible = mask == 0
    rmse = float(np.sqrt(np.sum(weight[visible] * sigma[visible] ** 2) / np.sum(weight[visible])))
    assert f"RMSEz {rmse:.1f} m" in result.stdout, (rmse, result.stdout)
    assert mask_path.with_suffix(".prj").exists()
    assert "layover" in result.stdout


@pytest.mark.parametrize("edit, words", [
    (lambda d: d["project"]["block"].pop("terrain"), "has no terrain"),
    (lambda d: d["project"]["block"].update(terrain={"path": "nowhere.asc"}), "nowhere.asc: does not exist"),
    (lambda d: d["project"]["block"].update(terrain={"path": 3}), "terrain.path = 3: must name the DEM file"),
    (lambda d: d["project"]["block"].update(terrain="dem.asc"), "terrain = 'str': must be a JSON object"),
    (lambda d: d["project"]["block"].update(polygon=[[-84.5, 36.3], [-84.0, 36.3], [-84.0, 36.9], [-84.5, 36.9]]),
     "does not cover the block and the lines' swaths"),
])
def test_terrain_problems_are_one_line_and_exit_1(tmp_path, edit, words):
    data = json.loads(EXAMPLE.read_text())
    edit(data)
    shutil.copytree(EXAMPLE.parent / "terrain", tmp_path / "terrain")
    project = tmp_path / "p.json"
    project.write_text(json.dumps(data))
    result = run("terrain", str(project), "-o", str(tmp_path / "s.asc"))
    assert result.returncode == 1
    assert words in result.stderr and result.stderr.count("\n") == 1, result.stderr
    assert not (tmp_path / "s.asc").exists()


def test_terrain_refuses_other_names_and_overwriting_the_project(tmp_path):
    assert "must end in .asc" in run("terrain", str(EXAMPLE), "-o", str(tmp_path / "s.xyz")).stderr
    same = run("terrain", str(EXAMPLE), "-o", str(tmp_path / "s.asc"), "--mask", str(tmp_path / "s.asc"))
    assert same.returncode == 1 and "another name" in same.stderr
    assert "scenarios" in run("terrain", str(EXAMPLE), "--scenario", "99", "-o", str(tmp_path / "s.asc")).stderr


def test_terrain_never_writes_over_the_projects_dem(tmp_path):
    shutil.copytree(EXAMPLE.parent / "terrain", tmp_path / "terrain")
    project = tmp_path / "p.json"
    shutil.copy(EXAMPLE, project)
    dem = tmp_path / "terrain" / "jacksboro.asc"
    before = dem.read_bytes(), dem.with_suffix(".prj").read_bytes()
    for flags in (["-o", str(dem)], ["-o", str(tmp_path / "s.asc"), "--mask", str(dem)]):
        result = run("terrain", str(project), *flags)
        assert result.returncode == 1 and "would overwrite the project's DEM" in result.stderr
        assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert (dem.read_bytes(), dem.with_suffix(".prj").read_bytes()) == before


def test_terrain_path_survives_a_round_trip_and_is_relative_to_the_project_file(tmp_path):
    from planner_gui.project.terrain import terrain_path

    project = fileformat.load(EXAMPLE)
    assert terrain_path(project, EXAMPLE) == EXAMPLE.parent / "terrain" / "jacksboro.asc"
    saved = tmp_path / "again.json"
    fileformat.save(project, saved)
    assert json.loads(saved.read_text())["project"]["block"]["terrain"] == {"path": "terrain/jacksboro.asc"}
    with pytest.raises(PlanError, match="terrain.path"):
        data = json.loads(EXAMPLE.read_text())
        data["project"]["block"]["terrain"] = {"path": ""}
        bad = tmp_path / "bad.json"
        bad.write_text(json.dumps(data))
        fileformat.load(bad)


def test_a_dem_without_prj_is_taken_as_wgs84_and_the_commands_say_so(tmp_path):
    shutil.copytree(EXAMPLE.parent / "terrain", tmp_path / "terrain")
    (tmp_path / "terrain" / "jacksboro.prj").unlink()
    project = tmp_path / "p.json"
    project.write_text(EXAMPLE.read_text())
    for args in (("terrain", str(project), "-o", str(tmp_path / "s.asc")), ("evaluate", str(project), "--json")):
        result = run(*args)
        assert result.returncode == 0, result.stderr
        assert "jacksboro.asc has no .prj beside it" in result.stderr and "WGS 84" in result.stderr


def test_a_project_written_elsewhere_by_block_or_optimise_still_finds_its_dem(tmp_path):
    # The DEM's path is relative to the project file: written into another folder it is made relative to
    # the new file, and `block` (a new area of interest) keeps it.
    shutil.copytree(EXAMPLE.parent / "terrain", tmp_path / "terrain")
    project = tmp_path / "p.json"
    shutil.copy(EXAMPLE, project)
    aoi = tmp_path / "aoi.geojson"
    ring = json.loads(project.read_text())["project"]["block"]["polygon"]
    aoi.write_text(json.dumps({"type": "Feature", "properties": {},
                               "geometry": {"type": "Polygon", "coordinates": [ring + [ring[0]]]}}))
    (tmp_path / "sub").mkdir()
    located = tmp_path / "sub" / "turned.json"
    assert run("block", str(project), "--aoi", str(aoi), "--heading", "90", "-o", str(located)).returncode == 0
    assert json.loads(located.read_text())["project"]["block"]["terrain"]["path"] == "../terrain/jacksboro.asc"
    optimised = tmp_path / "sub" / "deeper" / "opt.json"
    optimised.parent.mkdir()
    assert run("optimise", str(located), "-o", str(optimised)).returncode == 0
    data = run("evaluate", str(optimised), "--json", "--resolution", "8")
    assert data.returncode == 0, data.stderr
    assert all("terrain" in s for s in json.loads(data.stdout)["scenarios"])


def test_block_dem_sets_the_terrain_from_the_command_line_and_refuses_a_dem_elsewhere(tmp_path):
    # Issue 24, item 14: the command line could not set a DEM (only editing the JSON could).
    shutil.copytree(EXAMPLES / "terrain", tmp_path / "terrain")
    data = json.loads((EXAMPLES / "terrain-jacksboro.json").read_text())
    del data["project"]["block"]["terrain"]
    bare = tmp_path / "bare.json"
    bare.write_text(json.dumps(data))
    out = tmp_path / "out" / "with-dem.json"
    out.parent.mkdir()
    done = run("block", str(bare), "--dem", str(tmp_path / "terrain" / "jacksboro.asc"), "-o", str(out))
    assert done.returncode == 0, done.stderr
    assert "terrain ../terrain/jacksboro.asc" in done.stdout
    assert fileformat.load(out).block.extra["terrain"] == {"path": "../terrain/jacksboro.asc"}
    evaluated = run("evaluate", str(out), "--json")
    assert evaluated.returncode == 0, evaluated.stderr
    assert json.loads(evaluated.stdout)["scenarios"][0]["terrain"] is not None
    # A block in Nevada under the Tennessee DEM: refused in one line, nothing written.
    nevada = tmp_path / "nevada.geojson"
    nevada.write_text(json.dumps({"type": "Polygon", "coordinates": [[[-116.0, 38.0], [-115.8, 38.0], [-115.8, 38.2],
                                                                       [-116.0, 38.2], [-116.0, 38.0]]]}))
    refused = run("block", str(bare), "--aoi", str(nevada), "--dem", str(tmp_path / "terrain" / "jacksboro.asc"),
                  "-o", str(tmp_path / "nevada.json"))
    assert refused.returncode == 1 and "does not cover the block" in refused.stderr
    assert "Traceback" not in refused.stderr and not (tmp_path / "nevada.json").exists()
    neither = run("block", str(bare), "-o", str(tmp_path / "x.json"))
    assert neither.returncode == 1 and "--dem" in neither.stderr


def test_optimise_takes_the_apps_depression_angle_limit():
    # Issue 24, item 14: the search dialog's lowest depression angle was not in `optimise`.
    example = str(resources_dir() / "examples" / "gems-1975.json")
    common = ("optimise", example, "--json", "--modes", "same-side", "--max-coverage", "2", "--require-sigma-z", "400")
    free, steep = run(*common), run(*common, "--min-depression", "10")
    assert free.returncode == 0 and steep.returncode == 0, steep.stderr
    free, steep = json.loads(free.stdout), json.loads(steep.stdout)
    assert 0 < steep["candidates"] < free["candidates"]
    best = steep["best"]  # the swath's far edge seen at ≥ 10° below the horizon: h ≥ (near + W)·tan 10°
    assert best["altitude_m"] - best["terrain_m"] >= (best["near_range_m"] + best["swath_m"]) * 0.17632698 - 1e-6
    assert free["best"]["altitude_m"] < (free["best"]["near_range_m"] + free["best"]["swath_m"]) * 0.17632698 \
        or free["best"] == best
    bad = run("optimise", example, "--min-depression", "95")
    assert bad.returncode == 2 and "--min-depression" in bad.stderr


def test_terrain_writes_geotiffs_gdal_reads_with_the_ascii_grids_values(tmp_path):
    import shutil

    result = run("terrain", str(EXAMPLE), "--scenario", "4", "-o", str(tmp_path / "sigma.tif"), "--mask",
                 str(tmp_path / "mask.tif"))
    assert result.returncode == 0, result.stderr
    assert run("terrain", str(EXAMPLE), "--scenario", "4", "-o", str(tmp_path / "sigma.asc"), "--mask",
               str(tmp_path / "mask.asc")).returncode == 0
    from planner_gui.terrain.dem import read_dem

    for name in ("sigma", "mask"):
        tif, asc = read_dem(tmp_path / f"{name}.tif"), read_dem(tmp_path / f"{name}.asc")
        assert tif.shape == asc.shape and (tif.x0, tif.y0) == pytest.approx((asc.x0, asc.y0), abs=1e-9)
        np.testing.assert_allclose(tif.heights_m, asc.heights_m, atol=0.0005 + 1e-6)  # 3 decimals in the .asc
        assert tif.is_geographic
    if shutil.which("gdalinfo"):
        info = json.loads(subprocess.run(["gdalinfo", "-json", str(tmp_path / "sigma.tif")], check=True,
                                         capture_output=True, text=True).stdout)
        assert info["metadata"]["IMAGE_STRUCTURE"]["COMPRESSION"] == "DEFLATE"
        assert info["bands"][0]["block"] == [256, 256] and info["bands"][0]["noDataValue"] == -9999
        for name in ("sigma.asc", "mask.tif", "mask.asc"):  # GDAL reads every grid written, with its CRS
            info = json.loads(subprocess.run(["gdalinfo", "-json", str(tmp_path / name)], check=True,
                                             capture_output=True, text=True).stdout)
            assert info["size"] == [tif.shape[1], tif.shape[0]] and "WGS" in info["coordinateSystem"]["wkt"]


def test_a_scenario_whose_swaths_leave_the_dem_has_null_terrain_and_a_warning_the_others_their_figures(tmp_path):
    # SPEC §18: scenario 1's swaths reach 42 km out, beyond the 0.34° DEM; it alone loses its terrain figures.
    before = json.loads(run("evaluate", str(EXAMPLE), "--json").stdout)["scenarios"]
    data = json.loads(EXAMPLE.read_text())
    data["scenarios"][0]["swath_m"] = 40_000
    shutil.copytree(EXAMPLE.parent / "terrain", tmp_path / "terrain")
    project = tmp_path / "p.json"
    project.write_text(json.dumps(data))
    result = run("evaluate", str(project), "--json")
    assert result.returncode == 0, result.stderr
    after = json.loads(result.stdout)["scenarios"]
    assert after[0]["terrain"] is None
    warning = [line for line in result.stderr.splitlines() if "warning" in line]
    assert len(warning) == 1 and "scenario 1" in warning[0] and "does not cover" in warning[0]
    for old, new in zip(before[1:], after[1:]):
        assert new["terrain"] == pytest.approx(old["terrain"], rel=1e-9)
    text = run("evaluate", str(project))
    assert text.returncode == 0 and "Over the terrain" in text.stdout
