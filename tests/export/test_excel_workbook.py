"""The bid workbook read back with openpyxl: names, headers, formulas, text, grids (no Qt, no LibreOffice)."""

from __future__ import annotations

import dataclasses
import math
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import openpyxl
import pytest

from planner_gui.cli import main as cli_main
from planner_gui.core.evaluation import evaluate
from planner_gui.export import excel
from planner_gui.export.excel import (
    COLUMN_LETTER,
    FIRST_SCENARIO_ROW,
    GRID_CAP_2D,
    export_workbook,
    grid_sheet_title,
)
from planner_gui.export.heatmap import color_scale_hex, render_sigma_png, viridis
from planner_gui.project import fileformat
from planner_gui.project.project import BID_FIELD_INFO, BID_FIELD_MAX, Project
from planner_gui.resources import example_project_path

from .conftest import CURRENCY, INJECTION_NAMES, NO_GEOMETRY, PART_NO_GEOMETRY, PROJECT_NAME, mixed_project

MONEY_KEYS = ("lines_along_length", "lines_across", "lines", "line_km",
              "flight_hours", "collection", "reduction_cost", "contingency", "total")
# Functions that Excel 2007 and every LibreOffice know; nothing newer (no IFS, CEILING.MATH, LET...).
PORTABLE_FUNCTIONS = {"IF", "AND", "OR", "MIN", "MAX", "ROUND", "ROUNDUP", "SUM", "N",
                      "INDEX", "MATCH", "ISNA", "ISNUMBER", "LEN", "SUMPRODUCT"}


@pytest.fixture(scope="module")
def workbook_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The mixed project (the same as the ``project`` fixture) exported once for the module."""
    path = tmp_path_factory.mktemp("workbook") / "bid.xlsx"
    export_workbook(mixed_project(), path, resolution=16)
    return path


@pytest.fixture(scope="module")
def workbook(workbook_path: Path) -> openpyxl.Workbook:
    return openpyxl.load_workbook(workbook_path)


def header_columns(ws) -> dict[str, str]:
    """Header text → column letter of the Scenarios header row."""
    row = FIRST_SCENARIO_ROW - 1
    return {cell.value: cell.column_letter for cell in ws[row] if cell.value is not None}


def test_every_bid_input_is_a_defined_name_on_an_unlocked_validated_cell(workbook, project):
    inputs = workbook["Inputs"]
    validations = inputs.data_validations.dataValidation
    for name, (_label, unit, least) in BID_FIELD_INFO.items():
        (sheet, coordinate), = list(workbook.defined_names[name].destinations)
        assert sheet == "Inputs"
        cell = inputs[coordinate.replace("$", "")]
        # Percent cells hold fractions (12.5 % is 0.125) in a percent format.
        scale = 100.0 if unit == "%" else 1.0
        most = BID_FIELD_MAX[name]
        assert cell.value == pytest.approx(getattr(project.bid, name) / scale, rel=1e-15, abs=0)
        if unit == "%":
            assert cell.number_format.endswith("%")
        assert cell.protection.locked is False
        rules = [v for v in validations if cell.coordinate in v.sqref]
        assert len(rules) == 1, name
        assert (rules[0].type, rules[0].operator) == ("decimal", "between")
        assert (float(rules[0].formula1), float(rules[0].formula2)) == (least / scale, most / scale)
        assert re.fullmatch(r"-?[0-9.]+", rules[0].formula2), rules[0].formula2  # no 1e+12
        # The "Allowed" column says both bounds as a bid manager reads them.
        allowed = inputs.cell(cell.row, 5).value
        assert allowed == (f"{least:,.0f} % to {most:,.0f} %" if unit == "%" else f"{least:,.0f} to {most:,.0f}")
        assert rules[0].prompt.startswith(allowed)
        # The unit is on the row, and money units show the currency (a formula over its name).
        unit = inputs.cell(cell.row, cell.column + 1).value
        assert unit.startswith("=currency") if BID_FIELD_INFO[name][1].startswith("money") else unit
    (sheet, coordinate), = list(workbook.defined_names["currency"].destinations)
    currency = workbook[sheet][coordinate.replace("$", "")]
    assert (currency.value, currency.data_type) == (CURRENCY, "s")
    assert inputs.protection.sheet is True


def test_the_allowed_column_reads_like_the_app(workbook):
    inputs = workbook["Inputs"]
    (_sheet, coordinate), = list(workbook.defined_names["block_length_m"].destinations)
    row = inputs[coordinate.replace("$", "")].row
    assert inputs.cell(row, 5).value == "1 to 10,000,000"
    (_sheet, coordinate), = list(workbook.defined_names["hourly_rate"].destinations)
    rule = next(v for v in inputs.data_validations.dataValidation if coordinate.replace("$", "") in v.sqref)
    assert CURRENCY + "/h" in rule.prompt and rule.formula2 == "1000000000"


def test_contingency_is_validated_up_to_100_percent(workbook):
    (_sheet, coordinate), = list(workbook.defined_names["contingency_pct"].destinations)
    rule = next(v for v in workbook["Inputs"].data_validations.dataValidation
                if coordinate.replace("$", "") in v.sqref)
    assert (rule.operator, float(rule.formula1), float(rule.formula2)) == ("between", 0.0, 1.0)  # 0 to 100 %


def test_scenario_rows_in_project_order_with_the_headers_a_bid_manager_reads(workbook, project):
    ws = workbook["Scenarios"]
    headers = header_columns(ws)
    for header in ("Mean σz (m)", "Relative cost", "Cost + contingency", "Scenario", "Line-km (km)", "Flight hours (h)",
                   "Collection", "Data reduction", "Contingency", "Within requirement (% of block)",
                   "Stereo (% of block)"):
        assert header in headers
    names = [ws[f"{headers['Scenario']}{FIRST_SCENARIO_ROW + i}"].value for i in range(len(project.scenarios))]
    assert names == [s.name for s in project.scenarios]
    assert ws.freeze_panes == f"C{FIRST_SCENARIO_ROW}"
    assert ws.protection.sheet is True


def test_accuracy_columns_are_the_core_values(workbook, project):
    ws = workbook["Scenarios"]
    headers = header_columns(ws)
    for i, scenario in enumerate(project.scenarios):
        row = FIRST_SCENARIO_ROW + i
        result = evaluate(scenario, 16, project.bid.block)
        for header, expected in (("Mean σz (m)", result.mean_sigma_z_m), ("Min σz (m)", result.min_sigma_z_m),
                                 ("Max σz (m)", result.max_sigma_z_m), ("LE90 (m)", result.le90_m)):
            value = ws[f"{headers[header]}{row}"].value
            if math.isnan(expected):  # no stereo geometry anywhere: an empty cell, not 0, not an error
                assert value is None, (header, scenario.name)
            else:
                assert value == pytest.approx(expected, rel=1e-12), header
        assert ws[f"{headers['No stereo geometry (%)']}{row}"].value == pytest.approx(
            result.no_geometry_share, abs=1e-15)
        # Shares are shown to 0.1 % and rounded down, never up to 100 %.
        assert ws[f"{headers['Within requirement (% of region)']}{row}"].value == pytest.approx(
            math.floor(result.share_within_requirement * 1000) / 1000, abs=1e-15)
        assert ws[f"{headers['Within requirement (% of block)']}{row}"].value == pytest.approx(
            math.floor(result.block.share_within_requirement * 1000) / 1000, abs=1e-15)
        assert ws[f"{headers['Stereo (% of block)']}{row}"].value == pytest.approx(
            math.floor(result.block.stereo_share * 1000) / 1000, abs=1e-15)
        assert ws[f"{headers['Relative cost']}{row}"].value == pytest.approx(result.relative_cost.total,
                                                                              rel=1e-12)


def test_every_money_figure_is_a_locked_formula_over_the_defined_names(workbook, project):
    ws = workbook["Scenarios"]
    for i in range(len(project.scenarios)):
        row = FIRST_SCENARIO_ROW + i
        for key in MONEY_KEYS:
            cell = ws[f"{COLUMN_LETTER[key]}{row}"]
            assert cell.data_type == "f", (key, cell.value)
            assert cell.protection.locked is True
            assert cell.fill.fgColor.rgb != ws[f"{COLUMN_LETTER['mean']}{row}"].fill.fgColor.rgb
        formulas = {key: ws[f"{COLUMN_LETTER[key]}{row}"].value for key in MONEY_KEYS}
        assert "hourly_rate" in formulas["collection"] and "mobilisation" in formulas["collection"]
        assert "reduction_rate_per_km2" in formulas["reduction_cost"]
        assert "contingency_pct" in formulas["contingency"]
        assert f"{COLUMN_LETTER['strip_a']}{row}" in formulas["lines_along_length"]
        assert "block_width_m" in formulas["lines_along_length"]
        assert "ground_speed_kmh" in formulas["flight_hours"] and "transit_time_h" in formulas["flight_hours"]


def test_formulas_use_only_functions_old_excel_and_libreoffice_know(workbook):
    used: set[str] = set()
    for ws in workbook.worksheets:
        for row in ws.iter_rows():
            for cell in row:
                if cell.data_type == "f":
                    text = re.sub(r'"[^"]*"', "", cell.value)  # not words inside string literals
                    used |= set(re.findall(r"([A-Z][A-Z0-9.]*)\(", text))
    assert used and used <= PORTABLE_FUNCTIONS


def test_user_text_is_never_a_formula(workbook_path, workbook, project):
    ws = workbook["Scenarios"]
    assert (ws["A1"].value, ws["A1"].data_type) == (PROJECT_NAME, "s")
    for i, name in enumerate(INJECTION_NAMES):
        cell = ws[f"{COLUMN_LETTER['name']}{FIRST_SCENARIO_ROW + i}"]
        assert (cell.value, cell.data_type) == (name, "s")
        assert cell.quotePrefix is True
    key = workbook["Cost vs accuracy"]
    key_names = [c.value for c in key["O"][4:4 + len(project.scenarios)]]
    assert key_names == [s.name for s in project.scenarios]
    # And in the file itself: text cells (openpyxl writes inline strings), no <f> holding user text.
    with zipfile.ZipFile(workbook_path) as archive:
        xml = "".join(archive.read(n).decode("utf-8") for n in archive.namelist()
                      if n.startswith("xl/worksheets/sheet"))
    formulas = re.findall(r"<f>(.*?)</f>", xml)
    assert formulas
    for name in INJECTION_NAMES + (PROJECT_NAME,):
        escaped = name.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
        assert not any(escaped in f or name in f for f in formulas)


def test_text_with_characters_xml_cannot_hold_is_written_not_refused(tmp_path, project):
    # Scenario validation allows these; openpyxl would refuse the bell (not XML 1.0).
    project.scenarios[5] = dataclasses.replace(project.scenarios[5], name="bell\x07 and tab\t")
    export_workbook(project, tmp_path / "odd.xlsx", resolution=4)
    ws = openpyxl.load_workbook(tmp_path / "odd.xlsx")["Scenarios"]
    assert ws[f"{COLUMN_LETTER['name']}{FIRST_SCENARIO_ROW + 5}"].value == "bell\ufffd and tab\t"


def test_a_grid_sheet_per_scenario_with_core_sigma_and_a_colour_scale(workbook, project):
    for i, scenario in enumerate(project.scenarios):
        ws = workbook[grid_sheet_title(i)]
        expected = evaluate(scenario, 16)
        values = [[c for c in row] for row in ws.iter_rows(values_only=True)]
        # The data block: the numbers right of/below the header that holds x in km.
        top = next(r for r, row in enumerate(values, 1)
                   if row[0] in ("x (km)", "y \\ x"))
        if scenario.mode == "right-angle":
            x_km = [v for v in values[top - 1][1:] if v is not None]
            np.testing.assert_allclose(x_km, expected.x_m / 1000.0, rtol=1e-12)
            grid = np.array([row[1:1 + len(x_km)] for row in values[top:top + len(x_km)]], dtype=float)
            np.testing.assert_allclose(grid, expected.sigma_z_m, rtol=1e-12)
        else:
            table = np.array([row[:6] for row in values[top:top + 16]], dtype=float)
            np.testing.assert_allclose(table[:, 0], expected.x_m / 1000.0, rtol=1e-12)
            np.testing.assert_allclose(table[:, 1], expected.sigma_z_m, rtol=1e-12)
            # Contributions add up in quadrature to the total at every point.
            np.testing.assert_allclose(np.sqrt((table[:, 2:] ** 2).sum(axis=1)), table[:, 1], rtol=1e-9)
        rules = [r for cf in ws.conditional_formatting for r in cf.rules]
        assert any(r.type == "colorScale" for r in rules)
        assert len(ws._images) == 1


def test_2d_grids_are_capped_but_statistics_use_the_full_resolution(tmp_path, project):
    path = tmp_path / "fine.xlsx"
    right_angle = [s for s in project.scenarios if s.mode == "right-angle"][:1]
    fine = Project(name="fine", bid=project.bid, scenarios=right_angle)
    export_workbook(fine, path, resolution=GRID_CAP_2D + 36)
    wb = openpyxl.load_workbook(path)
    ws = wb[grid_sheet_title(0)]
    top = next(r for r in range(1, 60) if ws.cell(r, 1).value == "y \\ x")
    capped = evaluate(right_angle[0], GRID_CAP_2D)
    x_km = [ws.cell(top, 2 + j).value for j in range(GRID_CAP_2D)]
    np.testing.assert_allclose(x_km, capped.x_m / 1000.0, rtol=1e-12)
    assert ws.cell(top, 2 + GRID_CAP_2D).value is None
    full = evaluate(right_angle[0], GRID_CAP_2D + 36)
    mean = wb["Scenarios"][f"{COLUMN_LETTER['mean']}{FIRST_SCENARIO_ROW}"].value
    assert mean == pytest.approx(full.mean_sigma_z_m, rel=1e-12)
    assert mean != pytest.approx(capped.mean_sigma_z_m, rel=1e-9)


def test_charts_pictures_and_properties(workbook_path, workbook, project):
    with zipfile.ZipFile(workbook_path) as archive:
        names = archive.namelist()
    pictures = [n for n in names if n.startswith("xl/media/") and n.endswith(".png")]
    charts = [n for n in names if n.startswith("xl/charts/chart")]
    assert len(pictures) == len(project.scenarios)
    parallel = sum(s.mode == "parallel" for s in project.scenarios)
    assert len(charts) == 2 + parallel  # two cost charts and a σz profile per parallel scenario
    props = workbook.properties
    assert PROJECT_NAME in props.title
    assert props.creator == "Stereo Radar Flight Planner"
    assert props.subject
    model = "\n".join(str(c.value) for c in workbook["Model"]["A"] if c.value)
    for phrase in ("Graham", "1975", "independent", "same ground swath", "First-order", "n = 4"):
        assert phrase in model


def chart_text(title) -> str:
    if title.tx.strRef is not None:  # a title that reads a cell: the text it shows until recalculated
        return "".join(point.v for point in title.tx.strRef.strCache.pt)
    return "".join(r.t for p in title.tx.rich.p for r in (p.r or []))


def test_cost_charts_have_the_apps_orientation_cost_across_sigma_up(workbook, project):
    # Graham's Figure 6 and the app: x = cost, y = mean σz; first relative cost, then the money.
    relative, money = workbook["Cost vs accuracy"]._charts
    for chart, x_key in ((relative, "relative_cost"), (money, "total")):
        assert len(chart.series) == len(project.scenarios)
        for index, series in enumerate(chart.series):
            row = FIRST_SCENARIO_ROW + index
            assert series.xVal.numRef.f == f"'Scenarios'!${COLUMN_LETTER[x_key]}${row}"
            assert series.yVal.numRef.f == f"'Scenarios'!${COLUMN_LETTER['mean']}${row}"
        assert "σz" in chart_text(chart.y_axis.title)
    assert "Relative cost" in chart_text(relative.x_axis.title)
    # The cached titles name no currency (LibreOffice shows them; they would keep the exported one): the
    # cells they read follow the currency cell (test_chart_and_axis_titles_of_the_money_chart_read_the_currency_cell).
    assert CURRENCY not in chart_text(money.x_axis.title) and "currency" in chart_text(money.x_axis.title)
    assert "relative cost" in chart_text(relative.title) and "contingency" in chart_text(money.title)


def test_the_write_is_atomic(tmp_path, project, monkeypatch):
    path = tmp_path / "bid.xlsx"
    path.write_bytes(b"the previous bid")

    def fail(self, filename):
        Path(filename).write_bytes(b"half a workbook")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(excel.Workbook, "save", fail)
    with pytest.raises(OSError):
        export_workbook(project, path, resolution=4)
    assert path.read_bytes() == b"the previous bid"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bid.xlsx"]


def test_progress_reports_every_scenario_then_the_sheets_then_the_save(tmp_path, project):
    calls: list[tuple[int, int]] = []
    export_workbook(project, tmp_path / "bid.xlsx", resolution=4, progress=lambda d, t: calls.append((d, t)))
    total = len(project.scenarios) + 2
    assert calls == [(done, total) for done in range(total + 1)]


def test_an_empty_project_still_writes_a_workbook(tmp_path, project):
    empty = Project(name="empty", bid=project.bid, scenarios=[])
    export_workbook(empty, tmp_path / "empty.xlsx")
    wb = openpyxl.load_workbook(tmp_path / "empty.xlsx")
    assert wb.sheetnames == ["Summary", "Scenarios", "Inputs", "Cost vs accuracy", "Lines", "Model"]


def test_the_export_command_writes_the_bundled_example(tmp_path, capsys):
    out = tmp_path / "gems.xlsx"
    assert cli_main(["export", str(example_project_path()), "-o", str(out), "--resolution", "8"]) == 0
    wb = openpyxl.load_workbook(out)
    assert len([n for n in wb.sheetnames if n.startswith("Grid ")]) == len(
        fileformat.load(example_project_path()).scenarios)


def test_export_imports_no_qt(tmp_path):
    script = f"""
import sys
class Refuse:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("PySide6", "shiboken6", "pyqtgraph"):
            raise ImportError("Qt is not allowed here: " + name)
        return None
sys.meta_path.insert(0, Refuse())
from planner_gui.cli import main
assert main(["export", {str(example_project_path())!r}, "-o", {str(tmp_path / 'x.xlsx')!r},
             "--resolution", "4"]) == 0
assert not any(m.split(".")[0] in ("PySide6", "shiboken6", "pyqtgraph") for m in sys.modules)
"""
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr


def test_viridis_runs_dark_to_light_and_the_cell_scale_keeps_that_order():
    ends = viridis(np.array([0.0, 1.0]))
    assert [bytes(c).hex().upper() for c in ends] == ["440154", "FDE725"]
    ramp = viridis(np.linspace(0, 1, 50)).astype(float)
    luminance = ramp @ np.array([0.2126, 0.7152, 0.0722])
    assert np.all(np.diff(luminance) > 0)
    scale = [tuple(int(h[i:i + 2], 16) for i in (0, 2, 4)) for h in color_scale_hex()]
    lum = [np.dot(c, [0.2126, 0.7152, 0.0722]) for c in scale]
    assert lum[0] < lum[1] < lum[2] and lum[0] > 110  # light enough for black digits
    assert tuple(viridis(np.array([math.nan]))[0]) == (200, 200, 200)


def test_heatmap_png_is_a_picture_of_the_grid():
    from io import BytesIO

    from PIL import Image

    sigma = np.array([[1.0, 2.0], [3.0, math.nan]])
    png = render_sigma_png(sigma, (9.0, 46.0), (9.0, 46.0), size_px=100)
    with Image.open(BytesIO(png)) as image:
        pixels = np.asarray(image.convert("RGB"))
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    plot = pixels[26:126, 56:156]  # margins of render_sigma_png
    assert tuple(plot[10, 10]) == tuple(viridis(np.array([0.0]))[0])      # the lowest σz: darkest
    assert tuple(plot[60, 10]) == tuple(viridis(np.array([1.0]))[0])      # the highest
    assert tuple(plot[60, 60]) == (200, 200, 200)                         # no geometry


def test_scenarios_print_one_block_a_page_with_names_and_headers_repeated(workbook, project):
    ws = workbook["Scenarios"]
    last = FIRST_SCENARIO_ROW + len(project.scenarios) - 1
    ranges = [r.split("!")[-1].replace("$", "") for r in ws.print_area.split(",")]
    starts = [re.match(r"([A-Z]+)(\d+):([A-Z]+)(\d+)", r).groups() for r in ranges]
    # Accuracy (with the title), money, flight plan, error budget: contiguous, every column once.
    assert [s[0] for s in starts] == ["A", COLUMN_LETTER["strip_a"], COLUMN_LETTER["viewing_mode"],
                                      COLUMN_LETTER["sigma_range_m"]]
    assert [s[2] for s in starts] == [COLUMN_LETTER[k] for k in ("relative_cost", "total", "reduction", "grid")]
    assert starts[0][1] == "1" and all(int(s[1]) == excel.GROUP_ROW for s in starts[1:])
    assert all(int(s[3]) >= last for s in starts)
    assert ws.print_title_rows.replace("$", "") == f"{excel.GROUP_ROW}:{FIRST_SCENARIO_ROW - 1}"
    assert ws.print_title_cols.replace("$", "") == "A:B"
    setup = ws.page_setup
    assert (setup.orientation, setup.fitToWidth) == ("landscape", 1)
    assert ws.sheet_properties.pageSetUpPr.fitToPage is True
    assert not ws.col_breaks.brk  # a fit ignores manual breaks; the print ranges are the blocks


def test_scenarios_title_and_notes_are_short_unmerged_cells_in_column_a(workbook):
    ws = workbook["Scenarios"]
    for merged in ws.merged_cells.ranges:
        assert merged.min_row == excel.GROUP_ROW == merged.max_row  # only the group titles
    notes = [ws.cell(row, 1).value for row in excel.SUBTITLE_ROWS]
    assert notes[0].startswith("σz") and "Inputs" in notes[1]
    # One line each that fits the first page (the accuracy block is ~120 characters wide).
    assert all(len(n) <= 120 for n in notes if n)
    for row in range(1, FIRST_SCENARIO_ROW - 2):
        assert all(ws.cell(row, c).value is None for c in range(2, 40)), row
    assert ws.oddHeader.left.text == PROJECT_NAME.replace("&", "&&")


def test_no_stereo_geometry_is_a_column_only_when_some_scenario_has_it(tmp_path, workbook, project):
    ws = workbook["Scenarios"]
    letter = COLUMN_LETTER["no_geometry"]
    assert ws.column_dimensions[letter].hidden is False
    shares = {s.name: ws[f"{letter}{FIRST_SCENARIO_ROW + i}"].value for i, s in enumerate(project.scenarios)}
    assert shares[NO_GEOMETRY] == 1.0 and 0 < shares[PART_NO_GEOMETRY] < 1
    assert "1°" in " ".join(str(ws.cell(r, 1).value) for r in excel.SUBTITLE_ROWS)
    clean = Project(name="clean", bid=project.bid, scenarios=project.scenarios[:2])
    export_workbook(clean, tmp_path / "clean.xlsx", resolution=8)
    clean_ws = openpyxl.load_workbook(tmp_path / "clean.xlsx")["Scenarios"]
    assert clean_ws.column_dimensions[letter].hidden is True
    assert ws.cell(FIRST_SCENARIO_ROW - 1, ws[letter + "1"].column).value == "No stereo geometry (%)"


def test_grid_cells_without_stereo_geometry_are_empty_and_grey(workbook, project):
    index = next(i for i, s in enumerate(project.scenarios) if s.name == PART_NO_GEOMETRY)
    ws = workbook[grid_sheet_title(index)]
    expected = evaluate(project.scenarios[index], 16)
    assert 0 < np.isnan(expected.sigma_z_m).sum() < 16
    top = next(r for r in range(1, 80) if ws.cell(r, 1).value == "x (km)")
    sigma = [ws.cell(top + 1 + i, 2).value for i in range(16)]
    assert [v is None for v in sigma] == np.isnan(expected.sigma_z_m).tolist()
    for i in np.flatnonzero(np.isnan(expected.sigma_z_m)):  # the per-source columns are empty too
        assert [ws.cell(top + 1 + i, j).value for j in range(2, 7)] == [None] * 5
    assert all(isinstance(v, float) for v in sigma if v is not None)
    rules = [r for cf in ws.conditional_formatting for r in cf.rules]
    blank = next(r for r in rules if r.type == "expression")
    assert blank.formula == [f"LEN(B{top + 1})=0"] and blank.stopIfTrue
    assert blank.priority < next(r for r in rules if r.type == "colorScale").priority
    summary = {ws.cell(r, 1).value: ws.cell(r, 4).value for r in range(4, 20)}
    assert summary["No stereo geometry (share of region)"] == pytest.approx(expected.no_geometry_share)


def test_every_part_of_the_workbook_is_well_formed_xml_even_with_hostile_text(tmp_path, project):
    """Every part parses with a strict XML parser (expat refuses what XML 1.0 cannot hold)."""
    import dataclasses
    import xml.parsers.expat
    import zipfile

    bid = dataclasses.replace(project.bid, client="Client & <Co> \"quoted\" ☺", assumptions="One.\nTwo < three.",
                              exclusions="=1+1", prepared_by="@SUM(A1)")
    # Past the validation (a project built in code): U+FFFF, a lone surrogate, U+2028 in names.
    names = ["A\uffffB", "C\ud800D", "E\u2028F\u202eG"]
    scenarios = [dataclasses.replace(s, name=names[i]) if i < len(names) else s
                 for i, s in enumerate(project.scenarios)]
    hostile = Project(name=project.name, bid=bid, scenarios=scenarios)
    path = tmp_path / "hostile.xlsx"
    export_workbook(hostile, path, resolution=4)
    with zipfile.ZipFile(path) as archive:
        parts = [n for n in archive.namelist() if n.endswith((".xml", ".rels"))]
        assert "xl/worksheets/sheet1.xml" in parts
        for name in parts:
            parser = xml.parsers.expat.ParserCreate()
            parser.Parse(archive.read(name), True)  # raises ExpatError on any ill-formed part


def test_chart_and_axis_titles_of_the_money_chart_read_the_currency_cell(workbook):
    ws = workbook["Cost vs accuracy"]
    money_chart = ws._charts[1]
    for title in (money_chart.title, money_chart.x_axis.title):
        ref = title.tx.strRef.f
        sheet, coordinate = ref.rsplit("!", 1)
        assert "currency" in ws[coordinate.replace("$", "")].value


def test_no_number_format_names_a_currency(workbook, project):
    # SPEC §21: a format cannot follow the currency cell (a workbook switched to EUR kept "USD" in every money
    # cell), so the currency is in the headers' formulas and never in a number format.
    from planner_gui.export.excel import COLUMN_LETTER, FIRST_SCENARIO_ROW

    cell = workbook["Scenarios"][f"{COLUMN_LETTER['total']}{FIRST_SCENARIO_ROW}"]
    assert cell.number_format.startswith("#,##0")
    currency = project.bid.currency.strip("=")
    for ws in workbook.worksheets:
        for row in ws.iter_rows():
            for c in row:
                assert currency not in c.number_format and "USD" not in c.number_format, (ws.title, c)


@pytest.mark.parametrize("stop_after", [1, 3, "save"])
def test_a_cancelled_export_leaves_the_previous_file_and_no_temporary(tmp_path, project, stop_after):
    # Issue 24, item 8: Cancel at a scenario, or while the file is saved, writes nothing.
    from planner_gui.export.cancel import ExportCancelled

    path = tmp_path / "bid.xlsx"
    path.write_bytes(b"the previous bid")
    calls: list[int] = []

    def progress(done: int, total: int) -> None:
        calls.append(done)

    def cancelled() -> bool:
        if stop_after == "save":  # the sheets are written, the workbook is being saved
            return bool(calls) and calls[-1] == len(project.scenarios) + 1
        return len(calls) > stop_after

    with pytest.raises(ExportCancelled):
        export_workbook(project, path, resolution=4, progress=progress, cancelled=cancelled)
    assert path.read_bytes() == b"the previous bid"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bid.xlsx"]
    assert calls[-1] == (len(project.scenarios) + 1 if stop_after == "save" else stop_after)
