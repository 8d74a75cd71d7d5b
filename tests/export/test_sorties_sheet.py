"""The workbook's Sorties sheet: recalculated by LibreOffice, the Summary's job bid equals the core's."""

from __future__ import annotations

import dataclasses

import openpyxl
import pytest

from planner_gui.export.excel import export_workbook
from planner_gui.project import fileformat
from planner_gui.project.bidding import job_bid
from planner_gui.project.client_price import client_price
from planner_gui.resources import example_project_path

from .test_excel_libreoffice import SOFFICE, _missing, edit_inputs, load_values, recalculate

pytestmark = pytest.mark.slow
JOB = example_project_path().parent / "job-two-blocks.json"


def named(wb, name):
    (sheet, coordinate), = list(wb.defined_names[name].destinations)
    return wb[sheet][coordinate.replace("$", "")].value


def test_the_sheet_s_formulas_and_the_summary_equal_the_core(tmp_path):
    if SOFFICE is None:
        _missing("LibreOffice (soffice) is not on PATH")
    project = fileformat.load(JOB)
    source = tmp_path / "job.xlsx"
    export_workbook(project, source, resolution=8)
    raw = openpyxl.load_workbook(source)
    assert "Sorties" in raw.sheetnames
    # A hand edit: flyable share 0.25 doubles the days on site; the bid follows.
    edit_inputs(source, tmp_path / "edited.xlsx", {"job_flyable_share": 0.25})
    done, edited = recalculate([source, tmp_path / "edited.xlsx"], tmp_path / "out", tmp_path / "profile")
    wb, wb_edited = load_values(done), load_values(edited)
    result = job_bid(project)
    plan = result.sorties
    assert named(wb, "job_ferry_h") == pytest.approx(plan.ferry_hours, rel=1e-9)
    assert named(wb, "job_turns_h") == pytest.approx(plan.turn_hours, rel=1e-9)
    assert named(wb, "job_on_line_h") == pytest.approx(plan.on_line_hours, rel=1e-9)
    assert named(wb, "job_days_on_site") == plan.days.days_on_site
    assert named(wb, "job_standby_days") == plan.days.standby_days
    assert named(wb, "job_crew_person_days") == pytest.approx(plan.days.crew_days)
    # The client's grand total: the job's items at the client's rates, rounded as printed (SPEC §21).
    assert named(wb, "grand_total") == pytest.approx(client_price(result.bid, project.bid).grand_total, abs=0.005)
    # The estimator's rows under the printed page build the job's price, not the offered scenario's, and no
    # line the client would read is hidden (the per diem and standby days of a job had been).
    assert named(wb, "subtotal") == pytest.approx(result.bid.subtotal, rel=1e-9)
    summary = wb["Summary"]
    hidden = [r for r, d in raw["Summary"].row_dimensions.items() if d.hidden]
    printed_items = {item.key for item in client_price(result.bid, project.bid).items}
    assert {"crew", "standby"} <= printed_items
    for r in hidden:
        assert summary.cell(r, 5).value in (0, None), (r, summary.cell(r, 1).value)
    # By hand: 2 flying days / 0.25 = 8 on site, 6 standby at the day rate, 4 × (8 + 2) crew days.
    assert named(wb_edited, "job_days_on_site") == 8
    bid = project.bid
    extra = (6 - plan.days.standby_days) * bid.standby_day_rate + (40 - plan.days.crew_days) * bid.per_diem
    # Before the client's rounding the edit adds `extra` with contingency (margin and tax are 0 here) ...
    unrounded = result.bid.grand_total + extra * (1 + bid.contingency_pct / 100)
    edited_job = dataclasses.replace(project.job, days=dataclasses.replace(project.job.days, flyable_share=0.25))
    edited_bid = job_bid(dataclasses.replace(project, job=edited_job)).bid
    assert edited_bid.grand_total == pytest.approx(unrounded, rel=1e-12)
    # ... and the workbook's figure is the client's price of the edited job, to the cent (hours printed to
    # 0.01 h at the client's hourly rate: within a few 0.005 h × rate of the unrounded figure).
    assert abs(named(wb_edited, "grand_total") - unrounded) <= 5 * 0.005 * project.job.aircraft.hourly_rate * 1.5
    assert named(wb_edited, "grand_total") == pytest.approx(client_price(edited_bid, bid).grand_total, abs=0.005)


def test_a_job_without_a_base_prices_every_block_on_the_summary(tmp_path):
    """No base (SPEC §17): the Summary prices the typed transit and turn time over every block's lines at the
    aircraft's rate, the reduction per block — the client's price of `job_bid`, to the cent, also after a hand
    edit of the turn time; not the offered scenario's one block."""
    if SOFFICE is None:
        _missing("LibreOffice (soffice) is not on PATH")
    loaded = fileformat.load(JOB)
    project = dataclasses.replace(loaded, job=dataclasses.replace(loaded.job, base=None))
    source = tmp_path / "nobase.xlsx"
    export_workbook(project, source, resolution=8)
    raw = openpyxl.load_workbook(source)
    assert "Job" in raw.sheetnames and "Sorties" not in raw.sheetnames
    edit_inputs(source, tmp_path / "edited.xlsx", {"turn_time_min": 12.0})
    done, edited = recalculate([source, tmp_path / "edited.xlsx"], tmp_path / "out", tmp_path / "profile")
    wb, wb_edited = load_values(done), load_values(edited)
    result = job_bid(project)
    assert result.sorties is None
    assert named(wb, "job_lines") == result.bid.lines == sum(b[2] for b in result.blocks)
    assert named(wb, "job_line_km") == pytest.approx(result.bid.line_km, rel=1e-12)
    assert named(wb, "grand_total") == pytest.approx(client_price(result.bid, project.bid).grand_total, abs=0.005)
    # By hand: 12 minutes a turn instead of the typed value, over every block's lines, at the job's rate.
    edited_project = dataclasses.replace(project, bid=dataclasses.replace(project.bid, turn_time_min=12.0))
    edited_bid = job_bid(edited_project).bid
    extra_h = result.bid.lines * (12.0 - project.bid.turn_time_min) / 60
    turns = {i.key: i for i in edited_bid.items}["turns"]
    assert turns.quantity == pytest.approx(result.bid.lines * 12.0 / 60)
    assert turns.rate == project.job.aircraft.hourly_rate
    assert edited_bid.subtotal == pytest.approx(result.bid.subtotal + extra_h * project.job.aircraft.hourly_rate
                                                * (1 + project.bid.qa_pm_pct / 100), rel=1e-12)
    assert named(wb_edited, "grand_total") == pytest.approx(client_price(edited_bid, project.bid).grand_total,
                                                            abs=0.005)
    # The offered scenario's own bid (one block, typed) is another figure: the Summary is not it.
    from planner_gui.project.bidding import scenario_bid

    offered = scenario_bid(project.scenarios[0], project.bid, project.block)
    assert named(wb, "grand_total") != pytest.approx(client_price(offered, project.bid).grand_total, rel=1e-3)


def test_a_project_without_a_job_has_no_sorties_sheet(tmp_path):
    export_workbook(fileformat.load(example_project_path()), tmp_path / "gems.xlsx", resolution=4)
    assert "Sorties" not in openpyxl.load_workbook(tmp_path / "gems.xlsx").sheetnames


def test_the_proposal_states_the_sorties_and_days_and_prices_the_job(tmp_path):
    import shutil
    import subprocess

    from planner_gui.export.pdf import export_proposal

    if shutil.which("pdftotext") is None:
        _missing("pdftotext is not on PATH")
    project = fileformat.load(JOB)
    export_proposal(project, tmp_path / "job.pdf", resolution=8)
    text = subprocess.run(["pdftotext", "-layout", str(tmp_path / "job.pdf"), "-"], capture_output=True, text=True,
                          check=True).stdout
    text = " ".join(text.split())  # lines wrap anywhere
    result = job_bid(project)
    days = result.sorties.days
    def words(number, noun):  # the noun agreeing with its number: "1 flying day", "2 sorties"
        return f"{number} {noun if number == 1 else noun + 's'}"

    assert f"{words(len(result.sorties.sorties), 'sortie')} over {words(days.flying_days, 'flying day')}" in text
    assert f"{words(days.days_on_site, 'day')} on site ({days.standby_days} standby)" in text
    assert f"{client_price(result.bid, project.bid).grand_total:,.2f}" in text


def test_the_printed_summary_of_a_job_states_each_blocks_accuracy(tmp_path, capsys):
    # Found in review: the job workbook's page stated one option's accuracy ("Accuracy of the offered option",
    # 100 % within), which the job does not fly; each block's, as evaluate --json's job blocks, is stated now.
    import json
    import math

    from planner_gui.cli import main

    capsys.readouterr()
    assert main(["evaluate", str(JOB), "--json", "--resolution", "16"]) == 0
    blocks = json.loads(capsys.readouterr().out)["job"]["blocks"]
    export_workbook(fileformat.load(JOB), tmp_path / "job.xlsx", resolution=16, project_file=JOB)
    ws = openpyxl.load_workbook(tmp_path / "job.xlsx")["Summary"]
    cells = {(r, c): ws.cell(r, c).value for r in range(1, 60) for c in range(1, 6)}
    texts = [str(v) for v in cells.values() if v is not None]
    assert "Accuracy of each block (from the planner)" in texts
    assert not any(t.startswith("Accuracy of the offered option") for t in texts)
    for block, figures in zip(fileformat.load(JOB).job.blocks, blocks):
        row = next(r for (r, c), v in cells.items() if c == 1 and isinstance(v, str) and v.startswith(block.name))
        assert ws.cell(row, 4).value == pytest.approx(math.floor(figures["share_within_requirement"] * 1000) / 1000)
        assert ws.cell(row, 5).value == "its polygon"
