"""planner-gui sorties and evaluate --json's job (SPEC §17) on the two-block example job."""

from __future__ import annotations

import csv
import json
import xml.etree.ElementTree as ElementTree

import pytest
from pyproj import Geod

from hand_flight import hand_ferry_h
from planner_gui.cli import main
from planner_gui.core.sorties import Wind
from planner_gui.resources import example_project_path

JOB = example_project_path().parent / "job-two-blocks.json"
GEOD = Geod(ellps="WGS84")


def run(capsys, *args):
    status = main(list(args))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_sorties_json_has_the_spec_keys_and_adds_up(capsys):
    status, out, _ = run(capsys, "sorties", str(JOB), "--json")
    assert status == 0
    data = json.loads(out)
    assert {"sorties", "flying_days", "days_on_site", "standby_days", "flight_hours"} <= set(data)
    for sortie in data["sorties"]:
        assert {"number", "day", "lines", "ferry_out_h", "on_line_h", "turns_h", "ferry_back_h", "flight_h",
                "reserve_left_h"} <= set(sortie)
        parts = sortie["ferry_out_h"] + sortie["transfer_h"] + sortie["on_line_h"] + sortie["turns_h"] + \
            sortie["ferry_back_h"]
        assert sortie["flight_h"] == pytest.approx(parts, abs=1e-5)
        assert sortie["reserve_left_h"] >= 0.75 - 1e-6
        assert sortie["flight_h"] + sortie["reserve_left_h"] == pytest.approx(4.5, abs=1e-5)
    flown = [(line["block"], line["line"]) for s in data["sorties"] for line in s["lines"]]
    # Block by block, every line once; the order said (the example's is shorter than the file's).
    assert sorted(flown) == sorted(set(flown)) and len(flown) == 16
    blocks = [block for block, _ in flown]
    assert blocks == sorted(blocks, key=blocks.index)  # each block's lines together
    assert data["order"] == "shorter" and data["flight_hours"] < data["file_order_flight_hours"]
    assert data["flight_hours"] == pytest.approx(sum(s["flight_h"] for s in data["sorties"]), abs=1e-5)
    assert data["days_on_site"] == -(-data["flying_days"] // 0.5)


def test_evaluate_json_adds_the_job_with_the_bid_from_the_sorties(capsys):
    status, out, _ = run(capsys, "evaluate", str(JOB), "--json", "--resolution", "8")
    assert status == 0
    job = json.loads(out)["job"]
    _, sorties_out, _ = run(capsys, "sorties", str(JOB), "--json")
    sorties = json.loads(sorties_out)
    items = job["bid"]["items"]
    assert set(items) >= {"transit", "turns", "on_line", "standby", "crew"}
    ferry = sum(s["ferry_out_h"] + s["transfer_h"] + s["ferry_back_h"] for s in sorties["sorties"])
    assert items["transit"]["quantity"] == pytest.approx(ferry, abs=1e-5)
    assert items["standby"]["quantity"] == sorties["standby_days"]
    assert job["days_on_site"] == sorties["days_on_site"]
    _, out, _ = run(capsys, "evaluate", str(example_project_path()), "--json", "--resolution", "8")
    assert json.loads(out)["job"] is None


def test_geojson_ferries_and_lines_in_flying_order(tmp_path, capsys):
    target = tmp_path / "sorties.geojson"
    assert run(capsys, "sorties", str(JOB), "-o", str(target))[0] == 0
    features = json.loads(target.read_text())["features"]
    _, out, _ = run(capsys, "sorties", str(JOB), "--json")
    data = json.loads(out)
    lines = [f for f in features if f["properties"]["kind"] == "line"]
    assert [(f["properties"]["block"], f["properties"]["line"]) for f in lines] == [
        (line["block"], line["line"]) for s in data["sorties"] for line in s["lines"]]
    for sortie in data["sorties"]:
        mine = [f for f in features if f["properties"]["sortie"] == sortie["number"]]
        assert mine[0]["properties"]["kind"] == "ferry" and mine[-1]["properties"]["kind"] == "ferry"
        base = json.loads(JOB.read_text())["project"]["job"]["base"]
        assert mine[0]["geometry"]["coordinates"][0] == [base["lon"], base["lat"]]
        assert mine[-1]["geometry"]["coordinates"][-1] == [base["lon"], base["lat"]]
        out_leg = mine[0]
        (lon0, lat0), (lon1, lat1) = out_leg["geometry"]["coordinates"][0], out_leg["geometry"]["coordinates"][-1]
        # The example's wind (40 km/h from 270°) along the great circle, by the geo tests' hand route.
        hours = hand_ferry_h((lon0, lat0), (lon1, lat1), 750, Wind(270, 40))
        assert hours == pytest.approx(sortie["ferry_out_h"], abs=1e-6)
        assert hours != pytest.approx(GEOD.inv(lon0, lat0, lon1, lat1)[2] / 1000 / 750, abs=1e-4)  # not still air
    # Ferries, lines and the turns into the lines add up to each sortie's flight hours (the turns had been left
    # out: the features fell short of the flight by the turns' hours).
    for sortie in data["sorties"]:
        mine = [f["properties"] for f in features if f["properties"]["sortie"] == sortie["number"]]
        total = sum(p["hours"] + p.get("turn_before_h", 0.0) for p in mine)
        assert total == pytest.approx(sortie["flight_h"], abs=2e-3)
        assert sum(p.get("turn_before_h", 0.0) for p in mine) == pytest.approx(sortie["turns_h"], abs=1e-3)
        assert sortie["turns_h"] > 0
    # Direction as flown: consecutive lines of one block alternate (look "both": serpentine).
    north = [f for f in lines if f["properties"]["block"] == "North-west block"]
    going = [f["geometry"]["coordinates"][-1][1] > f["geometry"]["coordinates"][0][1] for f in north]
    assert going == [k % 2 == 0 for k in range(len(going))]


@pytest.mark.parametrize("suffix", [".csv", ".kml", ".gpx"])
def test_the_other_formats_carry_every_feature(tmp_path, capsys, suffix):
    target = tmp_path / f"sorties{suffix}"
    assert run(capsys, "sorties", str(JOB), "-o", str(target))[0] == 0
    geo = tmp_path / "s.geojson"
    run(capsys, "sorties", str(JOB), "-o", str(geo))
    count = len(json.loads(geo.read_text())["features"])
    if suffix == ".csv":
        rows = list(csv.DictReader(target.read_text(encoding="utf-8").splitlines()))
        assert len(rows) == count and {r["kind"] for r in rows} == {"ferry", "line"}
        assert all(r["block"] and r["line"] for r in rows if r["kind"] == "line")
        assert any(float(r["turn_before_h"]) > 0 for r in rows if r["kind"] == "line")
    elif suffix == ".kml":
        root = ElementTree.parse(target).getroot()
        assert len(root.findall(".//{http://www.opengis.net/kml/2.2}Placemark")) == count
    else:
        root = ElementTree.parse(target).getroot()
        assert len(root.findall("{http://www.topografix.com/GPX/1/1}rte")) == count


@pytest.mark.parametrize("args, words", [
    (("sorties", str(example_project_path())), "the project has no job"),
    (("sorties", str(JOB), "-o", "x.shp"), "--output"),
])
def test_sorties_refuses_in_one_line(capsys, args, words):
    status, out, err = run(capsys, *args)
    assert status == 1 and words in err and len(err.strip().splitlines()) == 1


def test_optimise_searches_one_block_of_the_job_priced_over_its_polygon(capsys):
    from planner_gui.project import fileformat
    from planner_gui.project.bidding import scenario_bid
    from planner_gui.project.scenario import scenario_from_dict

    status, out, err = run(capsys, "optimise", str(JOB), "--block", "South-east block", "--json",
                           "--modes", "opposite-side", "--altitude-min", "11000", "--altitude-max", "12000",
                           "--altitude-step", "1000")
    assert status == 0, err
    best = json.loads(out)["best"]
    project = fileformat.load(JOB)
    block = project.job.blocks[1].located
    fields = {k: v for k, v in best.items() if k not in ("bid_total", "block_share_within_requirement",
                                                          "mean_sigma_z_m", "terrain")}
    scenario = scenario_from_dict(fields)
    # The search prices its plans over that block's polygon, not the unlocated L × B of the bid inputs.
    assert best["bid_total"] == pytest.approx(scenario_bid(scenario, project.bid, block).total, rel=1e-9)
    assert best["bid_total"] != pytest.approx(scenario_bid(scenario, project.bid, None).total, rel=1e-3)
    status, _, err = run(capsys, "optimise", str(JOB), "--block", "Nope")
    assert status == 1 and "North-west block" in err and len(err.strip().splitlines()) == 1


def test_evaluate_json_gives_the_jobs_client_price_as_the_proposal_prints_it(capsys, tmp_path):
    """SPEC §21: ``job.bid.client`` as each scenario's ``bid.client`` — amounts that add up, the markup folded in
    (the price within rounding of the job's price after contingency and margin) — and the proposal's page 1
    prints its grand total."""
    import shutil
    import subprocess

    status, out, _ = run(capsys, "evaluate", str(JOB), "--json", "--resolution", "8")
    assert status == 0
    data = json.loads(out)
    bid = data["job"]["bid"]
    client = bid["client"]
    assert set(client) == set(data["scenarios"][0]["bid"]["client"])
    keys = [item["key"] for item in client["items"]]
    assert "contingency" not in keys and "margin" not in keys
    for item in client["items"]:
        if item["unit"] != "of the above":
            assert item["amount"] == pytest.approx(round(item["quantity"] * item["rate"], 2), abs=5e-3)
    assert client["price"] == pytest.approx(sum(item["amount"] for item in client["items"]), abs=5e-3)
    assert client["grand_total"] == pytest.approx(client["price"] + client["tax"], abs=5e-3)
    # Quantities and rates to cents move each amount by at most half a cent a unit of quantity and rate.
    slack = sum(0.005 * (item["quantity"] + item["rate"]) + 0.01 for item in client["items"])
    assert abs(client["price"] - bid["price"]) <= slack
    if shutil.which("pdftotext") is None:
        pytest.skip("pdftotext reads the proposal back")
    pdf = tmp_path / "job.pdf"
    assert main(["export", str(JOB), "-o", str(pdf), "--resolution", "8"]) == 0
    capsys.readouterr()
    page = subprocess.run(["pdftotext", "-layout", "-l", "1", str(pdf), "-"], capture_output=True, text=True,
                          check=True).stdout
    assert f"{client['grand_total']:,.2f}" in page
