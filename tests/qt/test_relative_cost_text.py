"""The relative cost reads the same in the table, the panel, the workbook and the proposal (issue 24, item 12):
1.125 was 1.125 in the table, 1.12 in the panel and the PDF and 1.13 in the workbook.

Two scenarios whose relative cost (Table 1: W/(4d) for same-side lines every d, plus k/4 = 0.5 for the pair)
is a tie at the old precisions: 37 km swath every 14.8 km: 0.625 + 0.5 = 1.125; 36 km every 16 km:
0.5625 + 0.5 = 1.0625.  What a spreadsheet shows is read back from LibreOffice (the workbook converted to
text by it), not from our code.
"""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
from pathlib import Path

import pytest

pytest.importorskip("PySide6")
pytest.importorskip("pytestqt")

from planner_gui.core.evaluation import evaluate  # noqa: E402
from planner_gui.export.excel import export_workbook  # noqa: E402
from planner_gui.export.pdf import export_proposal  # noqa: E402
from planner_gui.export.workbook.columns import COLUMN_LETTER, FIRST_SCENARIO_ROW  # noqa: E402
from planner_gui.project import fileformat  # noqa: E402
from planner_gui.resources import example_project_path  # noqa: E402
from planner_gui.textformat import RELATIVE_COST_NUMBER_FORMAT, relative_cost_text  # noqa: E402

pytestmark = pytest.mark.qt

CASES = [(37_000.0, 14_800.0, "1.125"), (36_000.0, 16_000.0, "1.063")]


def test_the_text_rounds_half_away_from_zero_at_three_places() -> None:
    assert [relative_cost_text(v) for v in (1.0, 1.125, 1.0625, 0.8083333, 2.0)] == \
        ["1.000", "1.125", "1.063", "0.808", "2.000"]
    assert relative_cost_text(float("nan")) == "—"
    assert RELATIVE_COST_NUMBER_FORMAT == "0.000"


@pytest.fixture
def tie_project(tmp_path: Path) -> Path:
    data = json.loads(example_project_path().read_text(encoding="utf-8"))
    first = data["scenarios"][0]  # GEMS normal stereo: same side, n = 2
    data["scenarios"] = [{**first, "name": f"tie {i}", "swath_m": swath, "spacing_m": spacing}
                         for i, (swath, spacing, _text) in enumerate(CASES)]
    path = tmp_path / "ties.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


def test_table_panel_workbook_and_proposal_agree(make_window, qtbot, tie_project: Path, tmp_path: Path) -> None:
    project = fileformat.load(tie_project)
    values = [evaluate(s, 16, project.bid.block).relative_cost.total for s in project.scenarios]
    # The hand algebra: W/(4d) + 1/2.
    assert values == [pytest.approx(sw / (4 * d) + 0.5, abs=1e-12) for sw, d, _ in CASES]
    expected = [text for _sw, _d, text in CASES]
    assert [relative_cost_text(v) for v in values] == expected

    window = make_window(tie_project)
    model, panel = window.model, window.views_panel
    column = model.column_of("relative_cost")
    for row in range(len(CASES)):
        model.summary(row)
    assert model.wait_summaries()
    from PySide6.QtCore import Qt

    table = [model.data(model.index(row, column), Qt.ItemDataRole.DisplayRole) for row in range(len(CASES))]
    assert table == expected
    for row, text in enumerate(expected):
        window.select_row(row)
        qtbot.waitUntil(lambda row=row: panel.data is not None
                        and panel.data.scenario == model.scenario(row), timeout=10_000)
        assert f"relative cost {text}" in panel.header.text()

    workbook = tmp_path / "bid.xlsx"
    export_workbook(project, workbook, resolution=8)
    import openpyxl

    ws = openpyxl.load_workbook(workbook)["Scenarios"]
    cells = [ws[f"{COLUMN_LETTER['relative_cost']}{FIRST_SCENARIO_ROW + i}"] for i in range(len(CASES))]
    assert [c.number_format for c in cells] == [RELATIVE_COST_NUMBER_FORMAT] * len(CASES)
    assert [c.value for c in cells] == pytest.approx(values, abs=1e-12)
    office = shutil.which("soffice")
    if office is not None:  # what a spreadsheet shows: the Scenarios sheet as LibreOffice formats it
        out = tmp_path / "office"
        sheet = 2  # Summary, Scenarios, …
        subprocess.run([office, "--headless", f"-env:UserInstallation=file://{tmp_path / 'lo-profile'}",
                        "--convert-to", f"csv:Text - txt - csv (StarCalc):44,34,76,1,,0,false,true,true,false,"
                                        f"false,{sheet}", "--outdir", str(out), str(workbook)],
                       check=True, capture_output=True, timeout=240)
        with next(out.glob("*.csv")).open(encoding="utf-8", newline="") as stream:
            rows = list(csv.reader(stream))
        index = ord(COLUMN_LETTER["relative_cost"]) - ord("A")
        shown = [rows[FIRST_SCENARIO_ROW - 1 + i][index] for i in range(len(CASES))]
        assert shown == expected

    if shutil.which("pdftotext"):
        proposal = tmp_path / "bid.pdf"
        export_proposal(project, proposal, resolution=8, offered=0)
        text = subprocess.run(["pdftotext", "-layout", str(proposal), "-"], capture_output=True, text=True,
                              check=True).stdout
        comparison = [line for line in text.splitlines() if "tie " in line and "(satellite" not in line]
        for name, shown in zip(("tie 0", "tie 1"), expected):
            assert any(name in line and f" {shown} " in f" {line} " for line in comparison), (name, comparison)
