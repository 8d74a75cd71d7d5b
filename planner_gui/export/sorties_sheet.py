"""The workbook's Sorties sheet (SPEC §17): a job's sorties, days and blocks, and the bid's hours over them.

The planner fills one row per sortie (its day, lines and hours of ferry, between blocks, on line, in
turns, back); each sortie's flight hours, the totals, the days on site, standby and crew days are live
formulas over those rows and the sheet's inputs (flyable share, mobilisation days, the aircraft's hourly
rate) and the Inputs sheet's ``crew_people``.  The Summary's transit, hours on line, turns, crew, standby
and data reduction then read the sheet's defined names (`summary_items`).
"""

from __future__ import annotations

from typing import Any

from openpyxl.styles import Border, Font, PatternFill, Side
from openpyxl.utils import quote_sheetname
from openpyxl.workbook.defined_name import DefinedName
from openpyxl.workbook.workbook import Workbook
from openpyxl.worksheet.worksheet import Worksheet

from ..core.cost import images_reduced
from ..core.plan import CEIL_DECIMALS
from ..project.bidding import job_bid
from ..project.project import Project
from ..project.job import first_by_name
from ..textformat import counted

SORTIES_SHEET = "Sorties"
BOLD = Font(bold=True)
INPUT_FILL = PatternFill("solid", fgColor="FFF2CC")
FORMULA_FILL = PatternFill("solid", fgColor="EAF1FB")
HEADER_FILL = PatternFill("solid", fgColor="D9E1F2")
THIN = Side(style="thin", color="A6A6A6")
BOX = Border(left=THIN, right=THIN, top=THIN, bottom=THIN)
HOURS = "0.00"
COLUMNS = ("Sortie", "Day", "Lines", "Blocks and lines", "Ferry out (h)", "Between blocks (h)", "On line (h)",
           "Turns (h)", "Ferry back (h)", "Flight (h)", "Left on landing (h)")
# The Summary's items the sorties price: (quantity name, rate name or None to keep the Summary's rate).
SUMMARY_NAMES = {
    "transit": ("job_ferry_h", "job_hourly_rate"),
    "on_line": ("job_on_line_h", "job_hourly_rate"),
    "turns": ("job_turns_h", "job_hourly_rate"),
    "crew": ("job_crew_person_days", None),
    "standby": ("job_standby_days", None),
    "data_reduction": ("job_models_km2", None),
}


def _name(workbook: Workbook, name: str, cell: str, sheet: str = SORTIES_SHEET) -> None:
    column = "".join(c for c in cell if c.isalpha())
    row = cell[len(column):]
    workbook.defined_names[name] = DefinedName(name, attr_text=f"{quote_sheetname(sheet)}!${column}${row}")


def _put(ws: Worksheet, row: int, column: int, value: Any, number_format: str | None = None,
         fill: PatternFill | None = None) -> None:
    cell = ws.cell(row, column, value)
    cell.border = BOX
    if number_format:
        cell.number_format = number_format
    if fill is not None:
        cell.fill = fill


def write_sorties_sheet(workbook: Workbook, project: Project) -> dict[str, tuple[str, str | None]]:
    """Add the Sorties sheet when the project's job has a base; the Summary's item key → (quantity formula,
    rate formula or None) for the items the sheet prices (empty without a base: nothing changes)."""
    job = project.job
    if job is None or not job.blocks:
        return {}
    if job.base is None:
        return write_job_sheet(workbook, project)
    result = job_bid(project)
    plan = result.sorties
    assert plan is not None
    ws = workbook.create_sheet(SORTIES_SHEET)
    ws["A1"] = f"Sorties from {job.base.name}: {job.aircraft.name}"
    ws["A1"].font = Font(bold=True, size=14)
    ws["A2"] = ("Each sortie takes the next lines while ferry + lines + turns + the ferry back + the reserve fit the "
                "endurance (SPEC §17); yellow cells are editable, blue ones formulas.")
    for column, width in zip("ABCDEFGHIJK", (8, 6, 7, 46, 12, 12, 11, 10, 12, 11, 12)):
        ws.column_dimensions[column].width = width

    inputs = (("Endurance (h)", job.aircraft.endurance_h, "job_endurance_h"),
              ("Reserve (h)", job.aircraft.reserve_h, "job_reserve_h"),
              ("Flyable share of days", job.days.flyable_share, "job_flyable_share"),
              ("Mobilisation days", job.days.mobilisation_days, "job_mobilisation_days"),
              ("Aircraft hourly rate", job.aircraft.hourly_rate, "job_hourly_rate"))
    row = 4
    for label, value, name in inputs:
        ws.cell(row, 1, label).font = BOLD
        _put(ws, row, 4, value, "0.00" if "share" not in name else "0%", INPUT_FILL)
        _name(workbook, name, f"D{row}")
        row += 1

    row += 1
    header = row
    for column, title in enumerate(COLUMNS, 1):
        _put(ws, header, column, title, fill=HEADER_FILL)
        ws.cell(header, column).font = BOLD
    first = header + 1
    for offset, sortie in enumerate(plan.sorties):
        r = first + offset
        blocks: dict[str, list[int]] = {}
        for index in sortie.lines:
            blocks.setdefault(plan.lines[index].block, []).append(plan.lines[index].line)
        which = "; ".join(f"{name}: {', '.join(map(str, numbers))}" for name, numbers in blocks.items())
        values = (sortie.number, sortie.day, len(sortie.lines), which, sortie.ferry_out_h, sortie.transfer_h,
                  sortie.on_line_h, sortie.turns_h, sortie.ferry_back_h)
        for column, value in enumerate(values, 1):
            _put(ws, r, column, value, HOURS if column >= 5 else None)
        _put(ws, r, 10, f"=SUM(E{r}:I{r})", HOURS, FORMULA_FILL)
        _put(ws, r, 11, f"=job_endurance_h-J{r}", HOURS, FORMULA_FILL)
    last = first + len(plan.sorties) - 1
    total = last + 1
    ws.cell(total, 1, "Total").font = BOLD
    _put(ws, total, 3, f"=SUM(C{first}:C{last})", "0", FORMULA_FILL)
    for column in "EFGHIJ":
        _put(ws, total, "ABCDEFGHIJ".index(column) + 1, f"=SUM({column}{first}:{column}{last})", HOURS, FORMULA_FILL)

    row = total + 2
    figures = (
        ("Ferry hours (out, between blocks, back)", f"=E{total}+F{total}+I{total}", HOURS, "job_ferry_h"),
        ("Hours on line", f"=G{total}", HOURS, "job_on_line_h"),
        ("Turn hours", f"=H{total}", HOURS, "job_turns_h"),
        ("Flight hours", f"=J{total}", HOURS, "job_flight_h"),
        ("Flying days", f"=MAX(B{first}:B{last})", "0", "job_flying_days"),
        ("Days on site = ⌈flying days / flyable share⌉",
         f"=ROUNDUP(ROUND(job_flying_days/job_flyable_share,{CEIL_DECIMALS}),0)", "0", "job_days_on_site"),
        ("Standby days = days on site − flying days", "=job_days_on_site-job_flying_days", "0", "job_standby_days"),
        ("Crew person-days = crew × (days on site + mobilisation days)",
         "=crew_people*(job_days_on_site+job_mobilisation_days)", "0.0", "job_crew_person_days"),
    )
    for label, formula, number_format, name in figures:
        ws.cell(row, 1, label).font = BOLD
        _put(ws, row, 4, formula, number_format, FORMULA_FILL)
        _name(workbook, name, f"D{row}")
        row += 1

    _blocks_table(workbook, ws, project, result, row + 1, SORTIES_SHEET)
    return {key: (quantity, rate) for key, (quantity, rate) in SUMMARY_NAMES.items()}


def _blocks_table(workbook: Workbook, ws: Worksheet, project: Project, result: Any, row: int, sheet: str) -> int:
    """Each block's lines, line-km, area and stereo models, with their totals named ``job_lines``,
    ``job_line_km`` and ``job_models_km2``; the row after the table."""
    for column, title in enumerate(("Block", "Scenario", "Lines", "Line-km", "Area (km²)", "Stereo models",
                                    "Area × models (km²)"), 1):
        _put(ws, row, column, title, fill=HEADER_FILL)
        ws.cell(row, column).font = BOLD
    by_name = first_by_name(project.scenarios)
    top = row + 1
    for name, scenario, lines, line_km, area in result.blocks:
        row += 1
        values = (name, scenario, lines, line_km, area, images_reduced(by_name[scenario]) / 2.0)
        for column, value in enumerate(values, 1):
            _put(ws, row, column, value, "#,##0.0" if column in (4, 5) else None)
        _put(ws, row, 7, f"=E{row}*F{row}", "#,##0.0", FORMULA_FILL)
    row += 1
    ws.cell(row, 1, "Total").font = BOLD
    _put(ws, row, 3, f"=SUM(C{top}:C{row - 1})", "0", FORMULA_FILL)
    _put(ws, row, 4, f"=SUM(D{top}:D{row - 1})", "#,##0.0", FORMULA_FILL)
    _put(ws, row, 7, f"=SUM(G{top}:G{row - 1})", "#,##0.0", FORMULA_FILL)
    _name(workbook, "job_lines", f"C{row}", sheet)
    _name(workbook, "job_line_km", f"D{row}", sheet)
    _name(workbook, "job_models_km2", f"G{row}", sheet)
    return row + 1


JOB_SHEET = "Job"
# A job without a base (SPEC §17): the typed transit, turn time, standby and crew days, over every block's
# lines, at the aircraft's hourly rate; the reduction per block.
NO_BASE_NAMES = {
    "transit": ("transit_time_h", "job_hourly_rate"),
    "on_line": ("job_line_km/ground_speed_kmh", "job_hourly_rate"),
    "turns": ("job_lines*turn_time_min/60", "job_hourly_rate"),
    "data_reduction": ("job_models_km2", None),
}


def write_job_sheet(workbook: Workbook, project: Project) -> dict[str, tuple[str, str | None]]:
    """The Job sheet of a job without a base: its blocks and their totals, the aircraft's hourly rate; the
    Summary's items it prices (the typed transit and turn time over every block's lines, SPEC §17)."""
    job = project.job
    assert job is not None and job.base is None
    result = job_bid(project)
    ws = workbook.create_sheet(JOB_SHEET)
    ws["A1"] = f"The job: {counted(len(job.blocks), 'block')}, no base"
    ws["A1"].font = Font(bold=True, size=14)
    ws["A2"] = ("Without a base the bid prices the typed transit, turn time, standby and crew days over every "
                "block's lines (SPEC §17); set the base in the app to plan sorties. Yellow cells are editable.")
    for column, width in zip("ABCDEFG", (24, 40, 8, 12, 12, 12, 16)):
        ws.column_dimensions[column].width = width
    ws.cell(4, 1, "Aircraft hourly rate").font = BOLD
    _put(ws, 4, 4, job.aircraft.hourly_rate, "0.00", INPUT_FILL)
    _name(workbook, "job_hourly_rate", "D4", JOB_SHEET)
    _blocks_table(workbook, ws, project, result, 6, JOB_SHEET)
    return dict(NO_BASE_NAMES)
