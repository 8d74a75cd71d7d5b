"""The bid workbook recalculated by a real spreadsheet engine (LibreOffice, headless).

The exported file holds formulas without cached results.  LibreOffice opens it
with recalculation forced (a throwaway profile sets ``OOXMLRecalcMode`` to 0,
"always") and saves it again as .xlsx, now with the computed values, which
openpyxl reads with ``data_only=True``.  One LibreOffice run per module
converts every workbook the tests need.
"""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import subprocess
import warnings
from pathlib import Path

import openpyxl
import pytest

import numpy as np

from planner_gui.core.cost import BidInputs, bid_cost, block_plan, images_reduced
from planner_gui.core.evaluation import evaluate
from planner_gui.export import excel
from planner_gui.geo.located import make_block
from planner_gui.project.bidding import scenario_bid
from planner_gui.export.excel import COLUMN_LETTER, FIRST_SCENARIO_ROW, export_workbook, grid_sheet_title
from planner_gui.project import fileformat
from planner_gui.project.project import BID_FIELD_INFO, BID_FIELD_MAX, Project, validate_bid
from planner_gui.project.scenario import Scenario
from planner_gui.resources import example_project_path

from .conftest import CURRENCY, INJECTION_NAMES, NO_GEOMETRY, PART_NO_GEOMETRY, PROJECT_NAME, TEST_BID, mixed_project

pytestmark = pytest.mark.slow

SOFFICE = shutil.which("soffice") or shutil.which("libreoffice")
PDFTOTEXT = shutil.which("pdftotext")
EDITED = {"hourly_rate": 7_250.0, "block_width_m": 90_000.0, "run_in_m": 0.0, "contingency_pct": 5.0,
          "reduction_rate_per_km2": 20.0, "turn_time_min": 4.0}
ERROR_VALUES = {"#NULL!", "#DIV/0!", "#VALUE!", "#REF!", "#NAME?", "#NUM!", "#N/A", "Err:502", "Err:504",
                "Err:508", "Err:522"}
RECALC_PROFILE = """<?xml version="1.0" encoding="UTF-8"?>
<oor:items xmlns:oor="http://openoffice.org/2001/registry" xmlns:xs="http://www.w3.org/2001/XMLSchema"
           xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <item oor:path="/org.openoffice.Office.Calc/Formula/Load">
    <prop oor:name="OOXMLRecalcMode" oor:op="fuse"><value>0</value></prop>
  </item>
</oor:items>
"""
MONEY = ("lines", "line_km", "flight_hours", "collection", "reduction_cost", "contingency", "total")


def recalculate(sources: list[Path], out_dir: Path, profile: Path, to: str = "xlsx") -> list[Path]:
    """Open each workbook in LibreOffice with recalculation forced; save the results as .xlsx (or `to`)."""
    (profile / "user").mkdir(parents=True, exist_ok=True)
    (profile / "user" / "registrymodifications.xcu").write_text(RECALC_PROFILE, encoding="utf-8")
    out_dir.mkdir(parents=True, exist_ok=True)
    command = [SOFFICE, "--headless", "--norestore", f"-env:UserInstallation={profile.as_uri()}",
               "--convert-to", to, "--outdir", str(out_dir), *map(str, sources)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    converted = [out_dir / s.with_suffix("." + to).name for s in sources]
    missing = [p.name for p in converted if not p.exists()]
    assert not missing, f"LibreOffice did not convert {missing}: {result.stdout} {result.stderr}"
    return converted


def load_values(path: Path) -> openpyxl.Workbook:
    with warnings.catch_warnings():
        # LibreOffice writes its own extension lists; openpyxl drops them (and says so) on read.
        warnings.filterwarnings("ignore", message=".*extension is not supported.*", category=UserWarning)
        return openpyxl.load_workbook(path, data_only=True)


def edit_inputs(source: Path, target: Path, changes: dict[str, float]) -> None:
    """Change bid inputs in a copy of the exported workbook, found through their defined names."""
    wb = openpyxl.load_workbook(source)
    for name, value in changes.items():
        (sheet, coordinate), = list(wb.defined_names[name].destinations)
        # A percent cell holds the fraction: 5 % is typed as 5 % and stored as 0.05.
        wb[sheet][coordinate.replace("$", "")].value = value / 100 if name.endswith("_pct") else value
    wb.save(target)


# Decimal block sizes whose quotient by the spacing is a whole number, but not in floating point:
# 3503.5 / 140.14 = 25.000000000000004 and 4304.3 / 614.9 = 7.000000000000001.
NOISE_BID = dataclasses.replace(TEST_BID, block_length_m=3_503.5, block_width_m=4_304.3)
NOISE_SCENARIOS = (
    Scenario.create(name="d = 614.9 m", spacing_m=614.9),
    Scenario.create(name="right angle, d = 140.14 m", mode="right-angle", spacing_m=140.14),
)


@dataclasses.dataclass
class Recalculated:
    project: Project
    original: openpyxl.Workbook
    edited: openpyxl.Workbook
    gems_project: Project
    gems: openpyxl.Workbook
    noise_project: Project
    noise: openpyxl.Workbook
    located_project: Project
    located: openpyxl.Workbook


def _missing(reason: str) -> None:
    """Skip on a developer's machine; in CI, which installs them, a missing engine is a failure."""
    if os.environ.get("CI"):
        pytest.fail(reason)
    pytest.skip(reason)


@pytest.fixture(scope="module")
def recalculated(tmp_path_factory: pytest.TempPathFactory) -> Recalculated:
    if SOFFICE is None:
        _missing("LibreOffice (soffice) is not on PATH: the real-engine checks need it")
    base = tmp_path_factory.mktemp("libreoffice")
    sources = base / "src"
    sources.mkdir()
    project = mixed_project()
    export_workbook(project, sources / "mixed.xlsx", resolution=8)
    edit_inputs(sources / "mixed.xlsx", sources / "edited.xlsx", EDITED)
    gems_project = fileformat.load(example_project_path())
    export_workbook(gems_project, sources / "gems.xlsx", resolution=8)
    noise_project = Project(name="noise", bid=validate_bid(NOISE_BID), scenarios=list(NOISE_SCENARIOS))
    export_workbook(noise_project, sources / "noise.xlsx", resolution=4)
    located_project = fileformat.load(example_project_path())
    located_project.block = make_block([(-122.61, 47.02), (-122.10, 47.02), (-122.10, 47.35), (-122.40, 47.45),
                                        (-122.61, 47.35)], heading_deg=30.0)
    export_workbook(located_project, sources / "located.xlsx", resolution=8)
    names = ("mixed.xlsx", "edited.xlsx", "gems.xlsx", "noise.xlsx", "located.xlsx")
    mixed, edited, gems, noise, located = recalculate([sources / n for n in names], base / "out", base / "profile")
    return Recalculated(project, load_values(mixed), load_values(edited), gems_project, load_values(gems),
                        noise_project, load_values(noise), located_project, load_values(located))


def scenario_value(wb: openpyxl.Workbook, key: str, index: int):
    return wb["Scenarios"][f"{COLUMN_LETTER[key]}{FIRST_SCENARIO_ROW + index}"].value


def core_money(project: Project, bid: BidInputs, index: int) -> dict[str, float]:
    cost = bid_cost(project.scenarios[index], bid)
    return {"lines": cost.lines, "line_km": cost.line_km, "flight_hours": cost.flight_hours,
            "collection": cost.collection, "reduction_cost": cost.reduction,
            "contingency": cost.contingency, "total": cost.total}


@pytest.mark.parametrize("which", ["original", "edited", "gems", "noise"])
def test_no_cell_is_an_error_and_every_formula_has_a_value(recalculated, which):
    wb = getattr(recalculated, which)
    for ws in wb.worksheets:
        for row in ws.iter_rows():
            for cell in row:
                assert cell.data_type != "e", (ws.title, cell.coordinate, cell.value)
                assert cell.value not in ERROR_VALUES, (ws.title, cell.coordinate, cell.value)
    project = {"gems": recalculated.gems_project, "noise": recalculated.noise_project}.get(
        which, recalculated.project)
    for index in range(len(project.scenarios)):
        for key in MONEY:
            assert isinstance(scenario_value(wb, key, index), (int, float)), (which, key, index)


def test_every_money_figure_equals_the_core(recalculated):
    project = recalculated.project
    for index in range(len(project.scenarios)):
        for key, expected in core_money(project, project.bid, index).items():
            assert scenario_value(recalculated.original, key, index) == pytest.approx(expected, rel=1e-9), key


def test_the_bundled_example_totals_equal_the_core(recalculated):
    project = recalculated.gems_project
    for index in range(len(project.scenarios)):
        for key, expected in core_money(project, project.bid, index).items():
            assert scenario_value(recalculated.gems, key, index) == pytest.approx(expected, rel=1e-9), key


def test_gems_normal_stereo_by_hand(recalculated):
    # 100 × 60 km block, d = 15 km: ⌈60/15⌉ + 1 = 5 lines of 100 km + 10 km run-in each.
    wb = recalculated.gems
    hours = 550.0 / 650.0 + 5 * 6.0 / 60.0 + 4.0
    collection = hours * 6000.0 + 40_000.0
    reduction = 10.0 * 6000.0 * 1.0  # 6000 km², two images = one stereo model
    assert scenario_value(wb, "lines", 0) == 5
    assert scenario_value(wb, "line_km", 0) == pytest.approx(550.0, rel=1e-12)
    assert scenario_value(wb, "flight_hours", 0) == pytest.approx(hours, rel=1e-12)
    assert scenario_value(wb, "total", 0) == pytest.approx(1.1 * (collection + reduction), rel=1e-12)


def test_each_line_count_branch_by_hand(recalculated):
    wb, B, L = recalculated.original, TEST_BID.block_width_m, TEST_BID.block_length_m
    ceil = math.ceil
    expected_lines = [
        ceil(B / 15_000) + 1,          # same side, n = 2
        ceil(B / 12_000) + 2,          # n = 3
        ceil(B / 9_000) + 3,           # n = 4, best pair: still four lines flown
        2 * ceil(B / 37_000),          # opposite side: a facing pair per 37 km strip
        2 * ceil(B / 37_000),          # stacked at two altitudes over one track
        ceil(B / 10_000) + 1,          # two altitudes offset by d
        ceil(B / 37_000) + 1 + ceil(L / 37_000) + 1,   # right angle, single coverage
        ceil(B / 18_500) + 1 + ceil(L / 18_500) + 1,   # right angle, double
    ]
    assert [scenario_value(wb, "lines", i) for i in range(8)] == expected_lines
    run_in = TEST_BID.run_in_m
    right_angle_km = ((ceil(B / 18_500) + 1) * (L + run_in) + (ceil(L / 18_500) + 1) * (B + run_in)) / 1000
    assert scenario_value(wb, "line_km", 7) == pytest.approx(right_angle_km, rel=1e-12)
    area_km2 = L * B / 1e6
    assert scenario_value(wb, "reduction_cost", 1) == pytest.approx(12.75 * area_km2 * 3 / 2, rel=1e-12)
    assert scenario_value(wb, "reduction_cost", 2) == pytest.approx(12.75 * area_km2, rel=1e-12)


def test_line_rules_and_images_reduced_match_the_core_plan(recalculated):
    bid = recalculated.project.bid
    for index, scenario in enumerate(recalculated.project.scenarios):
        plan = block_plan(scenario, bid)
        assert scenario_value(recalculated.original, "images_reduced", index) == images_reduced(scenario)
        # The recalculated counts are the lines the core lays out one by one over the block.
        assert scenario_value(recalculated.original, "lines", index) == plan.line_count
        assert scenario_value(recalculated.original, "line_km", index) == pytest.approx(plan.line_km, rel=1e-12)


def test_a_located_blocks_totals_are_the_bid_over_its_polygon(recalculated):
    """The lines laid over the polygon and its area, not its extent L × B, recalculated by LibreOffice."""
    project = recalculated.located_project
    for index, scenario in enumerate(project.scenarios):
        cost = scenario_bid(scenario, project.bid, project.block)
        assert scenario_value(recalculated.located, "lines", index) == cost.lines
        assert scenario_value(recalculated.located, "line_km", index) == pytest.approx(cost.line_km, rel=1e-9)
        assert scenario_value(recalculated.located, "total", index) == pytest.approx(cost.total, rel=1e-9)
        assert cost.area_km2 == pytest.approx(project.block.frame.area_km2)
    # The flat L × B rule would have flown more: some lines' swaths miss the polygon and are dropped.
    unlocated = [bid_cost(s, project.bid).lines for s in project.scenarios]
    assert any(scenario_value(recalculated.located, "lines", i) < n for i, n in enumerate(unlocated))


def test_edited_inputs_change_every_total_as_the_core_says(recalculated):
    project = recalculated.project
    edited_bid = validate_bid(dataclasses.replace(project.bid, **EDITED))
    for index in range(len(project.scenarios)):
        before = scenario_value(recalculated.original, "total", index)
        for key, expected in core_money(project, edited_bid, index).items():
            assert scenario_value(recalculated.edited, key, index) == pytest.approx(expected, rel=1e-9), key
        assert scenario_value(recalculated.edited, "total", index) != pytest.approx(before, rel=1e-6)


def test_lowest_and_highest_totals(recalculated):
    ws = recalculated.original["Scenarios"]
    project = recalculated.project
    totals = [bid_cost(s, project.bid).total for s in project.scenarios]
    last = FIRST_SCENARIO_ROW + len(totals) - 1
    column = COLUMN_LETTER["total"]
    assert ws[f"{column}{last + 2}"].value == pytest.approx(min(totals), rel=1e-9)
    assert ws[f"{column}{last + 3}"].value == pytest.approx(max(totals), rel=1e-9)


def test_injection_strings_come_back_as_text(recalculated):
    ws = recalculated.original["Scenarios"]
    assert (ws["A1"].value, ws["A1"].data_type) == (PROJECT_NAME, "s")
    for index, name in enumerate(INJECTION_NAMES):
        cell = ws[f"{COLUMN_LETTER['name']}{FIRST_SCENARIO_ROW + index}"]
        assert (cell.value, cell.data_type) == (name, "s")
    (sheet, coordinate), = list(recalculated.original.defined_names["currency"].destinations)
    assert recalculated.original[sheet][coordinate.replace("$", "")].value == CURRENCY
    # The unit next to the hourly rate is a formula over the currency's name: text in, text out.
    (sheet, coordinate), = list(recalculated.original.defined_names["hourly_rate"].destinations)
    rate = recalculated.original[sheet][coordinate.replace("$", "")]
    assert recalculated.original[sheet].cell(rate.row, rate.column + 1).value == f"{CURRENCY}/h"


def test_line_counts_forgive_float_noise_in_the_core_and_the_spreadsheet_alike(recalculated):
    wb, project = recalculated.noise, recalculated.noise_project
    same_side = 7 + 1                                 # 4304.3 / 614.9 = 7 strips, + (n − 1)
    right_angle = (30 + 1) + 1 + (25 + 1)             # ⌈4304.3 / 140.14⌉ = 31, 3503.5 / 140.14 = 25
    assert [scenario_value(wb, "lines", i) for i in range(2)] == [same_side, right_angle]
    assert [bid_cost(s, project.bid).lines for s in project.scenarios] == [same_side, right_angle]
    for index in range(2):
        for key, expected in core_money(project, project.bid, index).items():
            assert scenario_value(wb, key, index) == pytest.approx(expected, rel=1e-9), key


def test_no_stereo_geometry_reads_back_as_empty_cells_and_a_share(recalculated):
    wb, project = recalculated.original, recalculated.project
    for name in (PART_NO_GEOMETRY, NO_GEOMETRY):
        index = next(i for i, s in enumerate(project.scenarios) if s.name == name)
        expected = evaluate(project.scenarios[index], 8)
        assert scenario_value(wb, "no_geometry", index) == pytest.approx(expected.no_geometry_share, abs=1e-12)
        ws = wb[grid_sheet_title(index)]
        top = next(r for r in range(1, 80) if ws.cell(r, 1).value == "x (km)")
        for i, sigma in enumerate(expected.sigma_z_m.tolist()):
            cell = ws.cell(top + 1 + i, 2)
            if math.isnan(sigma):
                assert cell.value is None and cell.data_type == "n", (name, i, cell.value)  # empty, not 0
            else:
                assert cell.value == pytest.approx(sigma, rel=1e-12)
    index = next(i for i, s in enumerate(project.scenarios) if s.name == NO_GEOMETRY)
    assert scenario_value(wb, "mean", index) is None
    # MIN/MAX under the table skip the empty cell instead of failing or taking 0.
    means = [m for m in (evaluate(s, 8).mean_sigma_z_m for s in project.scenarios) if np.isfinite(m)]
    last = FIRST_SCENARIO_ROW + len(project.scenarios) - 1
    assert wb["Scenarios"][f"{COLUMN_LETTER['mean']}{last + 2}"].value == pytest.approx(min(means), rel=1e-12)


@pytest.fixture(scope="module")
def scenario_pages(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    """The text of each printed page of the Scenarios sheet (LibreOffice's PDF, read by pdftotext)."""
    if SOFFICE is None or PDFTOTEXT is None:
        _missing("LibreOffice and pdftotext (poppler-utils) are needed to read the printed pages")
    base = tmp_path_factory.mktemp("pdf")
    (base / "src").mkdir()
    export_workbook(mixed_project(), base / "src" / "mixed.xlsx", resolution=4)
    pdf, = recalculate([base / "src" / "mixed.xlsx"], base / "out", base / "profile", to="pdf")
    text = subprocess.run([PDFTOTEXT, "-layout", str(pdf), "-"], capture_output=True, text=True,
                          check=True, timeout=120).stdout
    return [page for page in text.split("\f") if "Scenarios — page" in page]


def test_every_printed_scenarios_page_is_one_whole_block_with_names_and_headers(scenario_pages):
    project = mixed_project()
    assert len(scenario_pages) == len(excel.PRINT_BLOCKS)  # accuracy, money, flight plan, error budget
    first = scenario_pages[0]
    for note in excel.SCENARIO_NOTES[:2] + (excel.NO_GEOMETRY_NOTE,):
        assert " ".join(note.split()) in " ".join(first.split()), note  # whole, on one line
    headers = ("Mean σz", "Collection", "Altitude", "σ range")
    for page, header in zip(scenario_pages, headers):
        flat = " ".join(page.split())
        assert header in flat
        assert PROJECT_NAME in flat  # the page header names the project on every page
        for scenario in project.scenarios[5:]:  # the names print on every page (injection names aside)
            assert " ".join(scenario.name.split()) in flat, scenario.name
    for page in scenario_pages[1:]:
        assert excel.SCENARIO_NOTES[0][:40] not in page  # no cut-off notes on the later pages


def test_libreoffice_keeps_both_bounds_of_every_bid_input(recalculated):
    wb = recalculated.original
    inputs = wb["Inputs"]
    for name, (_label, _unit, least) in BID_FIELD_INFO.items():
        (_sheet, coordinate), = list(wb.defined_names[name].destinations)
        cell = coordinate.replace("$", "")
        rule, = [v for v in inputs.data_validations.dataValidation if cell in v.sqref]
        assert (rule.operator or "between") == "between", name
        scale = 100.0 if name.endswith("_pct") else 1.0  # percent cells hold fractions
        assert (float(rule.formula1), float(rule.formula2)) == (least / scale, BID_FIELD_MAX[name] / scale), name
