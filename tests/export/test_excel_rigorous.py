"""The workbook's rigorous column (SPEC §15)."""

from __future__ import annotations

import openpyxl
import pytest

from planner_gui.export.excel import FIRST_SCENARIO_ROW, export_workbook
from planner_gui.project import fileformat
from planner_gui.resources import example_project_path


def test_the_scenarios_sheet_has_the_rigorous_mean(tmp_path):
    project = fileformat.load(example_project_path())
    path = tmp_path / "bid.xlsx"
    export_workbook(project, path, resolution=64)
    ws = openpyxl.load_workbook(path)["Scenarios"]
    headers = {cell.value: cell.column_letter for cell in ws[FIRST_SCENARIO_ROW - 1] if cell.value is not None}
    names = [s.name for s in project.scenarios]
    n3 = FIRST_SCENARIO_ROW + names.index("Table 2, realistic, h 12 km, n = 3, all data")
    n2 = FIRST_SCENARIO_ROW + names.index("Table 2, realistic, h 12 km, n = 2, one pair")
    column, mean = headers["Rigorous mean σz (m)"], headers["Mean σz (m)"]
    # All three images by least squares: about 114 m where the paper says 94 (tests/core/test_rigorous.py).
    assert ws[f"{column}{n3}"].value == pytest.approx(114, rel=0.02)
    assert ws[f"{mean}{n3}"].value == pytest.approx(94, rel=0.03)
    assert ws[f"{column}{n2}"].value == pytest.approx(ws[f"{mean}{n2}"].value, rel=1e-12)
