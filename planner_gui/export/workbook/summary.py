"""The Summary sheet: the bid a client receives (SPEC §14) and the option it offers."""

from __future__ import annotations

import math
from typing import Sequence

from openpyxl import Workbook
from openpyxl.formatting.rule import FormulaRule
from openpyxl.styles import Alignment, Border, Font, PatternFill, Side
from openpyxl.utils import get_column_letter, quote_sheetname
from openpyxl.workbook.defined_name import DefinedName
from openpyxl.worksheet.datavalidation import DataValidation
from openpyxl.worksheet.worksheet import Worksheet

from ...core.evaluation import Evaluation
from ...core.standards import LE90_FACTOR, NMAS_CONTOUR_FACTOR, NVA_95_FACTOR, PLAIN_REQUIREMENT
from ...project.accuracy_statement import VERIFICATION, rmse_label
from ...project.bidding import block_result, job_bid, scenario_bid
from ...project.client_price import MONEY_DECIMALS, SHARE_UNIT, client_price, quantity_decimals, round_formula
from ...project.project import Project
from ...project.schema import BID_FIELD
from ...terrain.evaluate import TerrainFigures
from .columns import COLUMN_LETTER, FIRST_SCENARIO_ROW
from .common import (
    AREA_NAME,
    BOLD,
    BOX,
    CHECK_INPUTS,
    CURRENCY_NAME,
    FLAG_FONT,
    FONT_NAME,
    FORMULA_FILL,
    HEADER_FILL,
    INPUT_FONT,
    INPUT_PROBLEMS_NAME,
    METRES_1,
    MONEY_CENTS,
    NOTE_FONT,
    PERCENT,
    SCENARIOS_SHEET,
    SHARE,
    SUMMARY_SHEET,
    THIN,
    TITLE_FONT,
    UNDERLINE,
    WRAP_CENTER,
    WRAP_TOP,
    _page_setup,
    _protect,
    _style_input,
    _title_font,
    put_text,
    share_down,
)


# --- Summary ------------------------------------------------------------------------------------------------

def offered_scenario(project: Project, evaluations: Sequence[Evaluation],
                     terrain: Sequence[TerrainFigures] | None = None) -> int | None:
    """The scenario (0-based) the bid offers by default, or None for a project without scenarios.

    The project's ``selected_scenario`` when it names one; otherwise the
    cheapest (lowest Total) that meets the requirement over the whole block
    (`BlockFigures.share_within_requirement` = 1); otherwise the cheapest.
    With ``terrain`` (each scenario's figures over the project's DEM) the
    block is judged over the DEM: of the scenarios that meet it on the flat
    block (all when none does), the cheapest of those whose share within the
    requirement over the DEM, rounded down to 0.1 % as the bid shows it, is
    the highest (shadow and layover may keep every plan below 100 %).
    """
    scenarios = list(project.scenarios)
    if not scenarios:
        return None
    wanted = project.bid.selected_scenario.strip()
    for index, scenario in enumerate(scenarios):
        if wanted and scenario.name == wanted:
            return index
    # The bid and the block's figures over the polygon when the block is located, as the sheets give them.
    totals = [scenario_bid(scenario, project.bid, project.block).total for scenario in scenarios]
    meeting = [i for i, (s, e) in enumerate(zip(scenarios, evaluations))
               if block_result(s, e, project.bid, project.block).share_within_requirement >= 1.0]
    candidates = meeting or list(range(len(scenarios)))
    if terrain is not None:
        over_dem = {i: share_down(terrain[i].share_within_requirement) or 0.0 for i in candidates}
        best = max(over_dem.values())
        candidates = [i for i in candidates if over_dem[i] == best]
    return min(candidates, key=lambda i: (totals[i] if math.isfinite(totals[i]) else math.inf, i))


SUMMARY_WIDTHS = (44, 14, 14, 14, 17)
OFFER_NAME = "selected_scenario"
OFFER_ROW_NAME = "offered_row"
BID_OK_NAME = "bid_ok"
CLIENT_ROWS = ("client", "project_reference", "revision", "date", "validity", "prepared_by")
ACCURACY_ROWS = (
    ("Viewing mode", "viewing_mode", "General"),
    ("Required σz (m, 1σ)", "required_sigma_z_m", METRES_1),
    ("Requirement stated as", "requirement_source", "General"),
    (rmse_label(False, "m"), "rmse_z", METRES_1),
    ("ASPRS 2023 class: NVA RMSEz ≤ (cm)", "asprs_class", "#,##0.0"),
    ("NVA at 95 % (1.96 RMSEz, m)", "nva_95", METRES_1),
    ("LE90 (1.6449 RMSEz, m)", "le90_rmse", METRES_1),
    ("NMAS contour int. (3.2898 RMSEz, m)", "nmas_ci", METRES_1),
    ("Mean σz over the region (m, 1σ)", "mean", METRES_1),
    ("Block within the requirement", "share", SHARE),
    ("Block with stereo", "stereo_share", SHARE),
)
# The legacy figures of SPEC §21, each a factor × the RMSEz column: (column, factor).
LEGACY = {"nva_95": ("rmse_z", NVA_95_FACTOR), "le90_rmse": ("rmse_z", LE90_FACTOR),
          "nmas_ci": ("rmse_z", NMAS_CONTOUR_FACTOR)}
# With terrain: the same figures over the project's DEM (SPEC §12).
TERRAIN_ACCURACY_ROWS = (
    ("Over the terrain (DEM): mean σz (m, 1σ)", "terrain_mean", METRES_1),
    ("Over the terrain: LE90 (m)", "terrain_le90", METRES_1),
    ("Over the terrain: block within the requirement", "terrain_share", SHARE),
    ("Over the terrain: shadow", "terrain_shadow", SHARE),
    ("Over the terrain: layover", "terrain_layover", SHARE),
    ("Over the terrain: no stereo", "terrain_no_stereo", SHARE),
)
TERRAIN_NOTE = (" Over the terrain: σz at every DEM cell of the block from the real lines and their heights "
                "above it; shadow, layover and ground without stereo fail the requirement. The RMSEz, its class "
                "and the legacy figures are over the DEM's cells of the block, as the proposal states them.")
# (label, quantity formula, unit, rate formula, key of the core's `LineItem`)
SUMMARY_ITEMS = (
    ("Mobilisation", "1", "lot", "mobilisation", "mobilisation"),
    ("Demobilisation", "1", "lot", "demobilisation", "demobilisation"),
    ("Transit (ferry)", "transit_time_h", "h", "hourly_rate", "transit"),
    ("Hours on line", "{line_km}/ground_speed_kmh", "h", "hourly_rate", "on_line"),
    ("Turns", "{lines}*turn_time_min/60", "h", "hourly_rate", "turns"),
    ("Crew per diem (people × days)", "crew_people*crew_days", "person-days", "per_diem", "crew"),
    ("Standby / weather days", "standby_days", "days", "standby_day_rate", "standby"),
    ("Data reduction (km² × stereo models)", f"{AREA_NAME}*{{images_reduced}}/2",
     "km² × models", "reduction_rate_per_km2", "data_reduction"),
)


def _lookup(key: str, last_row: int) -> str:
    """The offered scenario's value in Scenarios column ``key`` (INDEX over the rows by `offered_row`)."""
    letter = COLUMN_LETTER[key]
    column = f"{quote_sheetname(SCENARIOS_SHEET)}!${letter}${FIRST_SCENARIO_ROW}:${letter}${last_row}"
    return f"INDEX({column},{OFFER_ROW_NAME})"


def _paragraph_height(text: str, chars_per_line: int = 95, least_lines: int = 3) -> float:
    lines = sum(max(1, math.ceil(len(part) / chars_per_line)) for part in (text or "").split("\n"))
    return 15.0 * max(least_lines, lines) + 4


def _write_summary(workbook: Workbook, ws: Worksheet, project: Project, evaluations: Sequence[Evaluation],
                   offered: int | None, terrain: bool = False,
                   job_items: dict[str, tuple[str, str | None]] | None = None,
                   imagery: tuple[list, dict[int, str]] | None = None,
                   job_accuracy: Sequence | None = None) -> None:
    """The bid a client receives (SPEC §14, §21): client block, offered option, accuracy, the client's price
    (contingency and margin folded into the rates, `project.client_price`'s rounding), signature; below the
    printed page, for the estimator only, how the price is built.  ``imagery`` (the images scenarios' figures
    and their Images-sheet totals, `images_sheet.write_images_sheet`) lists the satellite imagery options
    offered beside the flight.  ``job_items``
    (`sorties_sheet.write_sorties_sheet`) replace the quantities and rates a job's sorties price, and
    ``job_accuracy`` (`project.job_figures.job_block_accuracy`) states each block's accuracy in place of one
    option's: the job flies each block's own scenario."""
    bid = project.bid
    scenarios = list(project.scenarios)
    last_row = FIRST_SCENARIO_ROW + max(len(scenarios), 1) - 1
    for letter, width in zip("ABCDE", SUMMARY_WIDTHS):
        ws.column_dimensions[letter].width = width
    put_text(ws["A1"], f"Proposal: {project.name}").font = _title_font(project.name)
    ws["A2"] = "Stereo radar mapping: the offered flight plan, its accuracy and its price."
    ws["A2"].font = NOTE_FONT

    row = 4
    for name in CLIENT_ROWS:
        ws.cell(row, 1, BID_FIELD[name].label).font = BOLD
        _style_input(put_text(ws.cell(row, 2), getattr(bid, name)))
        ws.cell(row, 2).font = INPUT_FONT
        row += 1

    row += 1
    # In a job the option only sets what the Scenarios sheet compares: each block flies its own scenario.
    ws.cell(row, 1, "Offered option" if job_accuracy is None else "Option compared").font = BOLD
    choice = put_text(ws.cell(row, 2), scenarios[offered].name if offered is not None else "")
    _style_input(choice)
    if scenarios:
        names = f"{quote_sheetname(SCENARIOS_SHEET)}!$B${FIRST_SCENARIO_ROW}:$B${last_row}"
        pick = DataValidation(type="list", formula1=names, allow_blank=False, showErrorMessage=True,
                              errorTitle="Offered option", error="Pick a scenario from the list")
        ws.add_data_validation(pick)
        pick.add(choice)
    workbook.defined_names[OFFER_NAME] = DefinedName(
        OFFER_NAME, attr_text=f"{quote_sheetname(SUMMARY_SHEET)}!$B${row}")
    row += 1
    flag_row = row  # the warning's formula is written once the hidden lines are known
    flag = ws.cell(flag_row, 1)
    flag.font = FLAG_FONT
    flag.alignment = WRAP_TOP
    ws.merge_cells(start_row=flag_row, start_column=1, end_row=flag_row, end_column=5)
    ws.row_dimensions[flag_row].height = 30  # room for a warning of two lines

    row += 2
    if job_accuracy is not None:
        row = _job_accuracy_rows(ws, row, job_accuracy)
    else:
        row = _offered_accuracy_rows(ws, row, terrain, last_row)
    row += 1
    _note(ws, row, VERIFICATION)

    row += 2
    headers = ("Line item", "Quantity", "Unit", None, None)
    for column, header in enumerate(headers, 1):
        cell = ws.cell(row, column, header)
        cell.font, cell.fill, cell.border, cell.alignment = BOLD, HEADER_FILL, BOX, WRAP_CENTER
    ws.cell(row, 4).value = f'="Rate ("&{CURRENCY_NAME}&")"'
    ws.cell(row, 5).value = f'="Amount ("&{CURRENCY_NAME}&")"'
    row += 1
    first_item = row
    # The lines a client would read as zero are hidden (the sums still count them; a warning says when one
    # no longer is zero), judged on the offered option's price as exported.
    # In a job, the job's price (its sorties, days and blocks: `job_items`) is what the client reads.
    shown_keys = set()
    if job_items:
        shown_keys = {item.key for item in client_price(job_bid(project).bid, bid).items}
    elif offered is not None:
        shown_keys = {item.key for item in client_price(scenario_bid(scenarios[offered], bid, project.block),
                                                        bid).items}
    hidden_rows: list[int] = []
    terms: list[tuple[str, str]] = []
    lookups = {key: _lookup(key, last_row) for key in ("line_km", "lines", "images_reduced")}
    for label, quantity, unit, rate, key in SUMMARY_ITEMS:
        if (job_items or offered is not None) and key not in shown_keys:
            hidden_rows.append(row)
        quantity, job_rate = (job_items or {}).get(key, (quantity.format(**lookups), None))
        terms.append((quantity, job_rate or rate))
        row = _summary_item(ws, row, label, quantity, unit, job_rate or rate)
    qa_row = row
    _summary_share_item(ws, row, "QA / project management (% of the above)", first_item, row - 1, "qa_pm_pct")
    if (job_items or offered is not None) and "qa_pm" not in shown_keys:
        hidden_rows.append(qa_row)
    row += 1

    def total_row(label: str, formula: str, name: str | None = None, pct: str | None = None,
                  bold: bool = False, column: int = 5) -> int:
        nonlocal row
        ws.cell(row, 1, label).font = BOLD if bold else Font(name=FONT_NAME)
        if pct:
            shown = ws.cell(row, column - 1, f"={pct}")
            shown.number_format, shown.fill, shown.border = PERCENT, FORMULA_FILL, BOX
        cell = ws.cell(row, column, f'=IF({BID_OK_NAME}=1,{formula},"{CHECK_INPUTS}")')
        cell.number_format, cell.fill, cell.border = MONEY_CENTS, FORMULA_FILL, BOX
        cell.alignment = Alignment(horizontal="right")
        if bold:
            cell.font = BOLD
        if name:
            workbook.defined_names[name] = DefinedName(
                name, attr_text=f"{quote_sheetname(SUMMARY_SHEET)}!${get_column_letter(column)}${row}")
        row += 1
        return row - 1

    # SPEC §21: the price is the sum of the amounts as printed, the tax rounded as they are.
    price = total_row("Price", round_formula(f"SUM(E{first_item}:E{qa_row})", MONEY_DECIMALS), "price", bold=True)
    tax = total_row("Tax", round_formula(f"E{price}*tax_pct", MONEY_DECIMALS), pct="tax_pct")
    if not bid.tax_pct:
        hidden_rows.append(tax)
    grand = total_row("Grand total", f"E{price}+E{tax}", "grand_total", bold=True)
    ws.cell(grand, 1).font = TITLE_FONT
    ws.cell(grand, 5).font = TITLE_FONT
    ws.cell(grand, 5).border = Border(left=THIN, right=THIN, top=THIN, bottom=Side(style="double"))
    currency_note = ws.cell(grand, 3, f"={CURRENCY_NAME}")
    currency_note.font = BOLD
    _note(ws, row, "Rates are all-inclusive; amounts are quantity × rate as printed, and the price is their sum.")
    row += 1
    if imagery is not None and imagery[0]:
        from .images_sheet import write_imagery_options

        row = write_imagery_options(ws, row + 1, *imagery)

    for kind, name in (("Assumptions", "assumptions"), ("Exclusions", "exclusions")):
        row += 1
        ws.cell(row, 1, kind).font = BOLD
        row += 1
        text = getattr(bid, name)
        cell = put_text(ws.cell(row, 1), text)
        _style_input(cell)
        cell.alignment = WRAP_TOP
        ws.merge_cells(start_row=row, start_column=1, end_row=row, end_column=5)
        ws.row_dimensions[row].height = _paragraph_height(text)
        row += 1

    row += 1
    ws.cell(row, 1, "For the contractor").font = BOLD
    ws.cell(row, 3, "Accepted for the client").font = BOLD
    for label in ("Signature", "Name", "Date"):
        row += 1
        ws.row_dimensions[row].height = 24
        ws.cell(row, 1, label).alignment = Alignment(vertical="bottom")
        ws.cell(row, 2).border = UNDERLINE
        ws.cell(row, 3, label).alignment = Alignment(vertical="bottom")
        ws.cell(row, 4).border = UNDERLINE
        ws.cell(row, 5).border = UNDERLINE
    print_bottom = row

    # --- below the printed page: the estimator's view of the same price -------------------------------------
    row += 3
    ws.cell(row, 1, "Internal (not printed): how the price is built").font = BOLD
    row += 1
    ws.cell(row, 1, "Yellow cells are editable; every figure follows the Inputs and Scenarios sheets.").font = \
        NOTE_FONT
    row += 1
    ws.cell(row, 1, "Scenario # on the Scenarios sheet")
    names_range = f"{quote_sheetname(SCENARIOS_SHEET)}!$B${FIRST_SCENARIO_ROW}:$B${last_row}"
    number = ws.cell(row, 2, f"=IF(ISNA(MATCH({OFFER_NAME},{names_range},0)),0,MATCH({OFFER_NAME},{names_range},0))")
    number.number_format, number.fill = "0", FORMULA_FILL
    workbook.defined_names[OFFER_ROW_NAME] = DefinedName(
        OFFER_ROW_NAME, attr_text=f"{quote_sheetname(SUMMARY_SHEET)}!$B${row}")
    row += 1
    ws.cell(row, 1, "Bid complete (inputs in range, an option offered)")
    ok = ws.cell(row, 2, f"=IF(AND({INPUT_PROBLEMS_NAME}=0,{OFFER_ROW_NAME}>0),1,0)")
    ok.number_format, ok.fill = '"yes";"yes";"no"', FORMULA_FILL
    workbook.defined_names[BID_OK_NAME] = DefinedName(
        BID_OK_NAME, attr_text=f"{quote_sheetname(SUMMARY_SHEET)}!$B${row}")
    row += 1
    if job_items:  # the job's items at the Inputs' and the Sorties sheet's rates, QA/PM a share of them
        cost = "(" + "+".join(f"({quantity})*({rate})" for quantity, rate in terms) + ")*(1+qa_pm_pct)"
        subtotal = total_row("Cost subtotal (the job: its sorties, days and blocks)", cost, "subtotal")
        contingency = total_row("Contingency", f"E{subtotal}*contingency_pct", pct="contingency_pct")
        before = total_row("Cost + contingency (the job's price before margin and tax)", f"E{subtotal}+E{contingency}")
    else:
        cost = "+".join(_lookup(key, last_row) for key in ("collection", "reduction_cost", "qa_pm"))
        subtotal = total_row("Cost subtotal (the Scenarios sheet)", cost, "subtotal")
        contingency = total_row("Contingency", _lookup("contingency", last_row), pct="contingency_pct")
        before = total_row("Cost + contingency (the Scenarios sheet's price before margin and tax)",
                           f"E{subtotal}+E{contingency}")
    margin = total_row("Margin", f"E{before}*margin_pct", pct="margin_pct")
    unrounded = total_row("Price before rounding", f"E{before}+E{margin}")
    total_row("Rounding in the client's price (its quantities and rates as printed)", f"E{price}-E{unrounded}")
    markup = ws.cell(row, 1, "Rates above: the Inputs sheet's rate × (1 + contingency) × (1 + margin), to cents")
    markup.font = NOTE_FONT

    hidden = "+".join(f"N(E{r})" for r in hidden_rows)  # amounts are never negative
    for r in hidden_rows:
        ws.row_dimensions[r].hidden = True
    warnings = [
        (f"{INPUT_PROBLEMS_NAME}>0", f'"⚠ "&{INPUT_PROBLEMS_NAME}&" bid input(s) blank or out of range: see the '
                                     'Check column of the Inputs sheet"'),
        (f"{OFFER_ROW_NAME}=0", '"⚠ Pick the offered option from the list"'),
        (f"N({_lookup('share', last_row)})<1",
         '"⚠ The offered option does not meet the requirement over the whole block: see the accuracy below"'),
    ]
    if terrain:
        warnings.append((f"N({_lookup('terrain_share', last_row)})<1",
                         '"⚠ Over the terrain the offered option does not meet the requirement over the whole '
                         'block: see the accuracy below"'))
    if hidden_rows:
        warnings.append((f"({hidden})>0", f'"⚠ A hidden line is no longer zero: unhide rows '
                                          f'{hidden_rows[0]}–{hidden_rows[-1]} before printing"'))
    formula = '""'
    for condition, text in reversed(warnings):
        formula = f"IF({condition},{text},{formula})"
    flag.value = f"={formula}"
    ws.conditional_formatting.add(f"A{flag_row}", FormulaRule(formula=[f"LEN(A{flag_row})>0"],
                                                              fill=PatternFill("solid", bgColor="FFDCDC")))
    _protect(ws)
    _page_setup(ws, landscape=False)
    ws.page_setup.fitToHeight = 1
    ws.print_area = f"A1:E{print_bottom}"


def _note(ws: Worksheet, row: int, text: str) -> None:
    """A note across the printed width (A:E), wrapped, its row as tall as its lines."""
    cell = ws.cell(row, 1, text)
    cell.font, cell.alignment = NOTE_FONT, WRAP_TOP
    ws.merge_cells(start_row=row, start_column=1, end_row=row, end_column=5)
    ws.row_dimensions[row].height = _paragraph_height(text, chars_per_line=110, least_lines=1)


def _offered_accuracy_rows(ws: Worksheet, row: int, terrain: bool, last_row: int) -> int:
    """The offered option's accuracy statement, live from the Scenarios sheet; the row after its note."""
    ws.cell(row, 1, "Accuracy of the offered option (from the planner)").font = BOLD
    row += 1
    for label, key, number_format in ACCURACY_ROWS + (TERRAIN_ACCURACY_ROWS if terrain else ()):
        if key == "rmse_z":  # over the DEM's cells when there is terrain (SPEC §21)
            label = rmse_label(terrain, "m")
        ws.cell(row, 1, label).border = UNDERLINE
        value = _lookup(LEGACY.get(key, (key, 1.0))[0], last_row)
        if key in LEGACY:
            value = f"{LEGACY[key][1]!r}*{value}"
        if key == "requirement_source":
            value = f'IF({value}="","{PLAIN_REQUIREMENT}",{value})'
        cell = ws.cell(row, 2, f'=IF({OFFER_ROW_NAME}=0,"",{value})')
        cell.number_format, cell.fill, cell.border = number_format, FORMULA_FILL, BOX
        cell.alignment = Alignment(horizontal="left" if key in ("viewing_mode", "requirement_source") else "right")
        row += 1
    _note(ws, row, "Shares of the whole block, rounded down to 0.1 %; σz from Graham's (1975) model; RMSEz = "
                   "√(mean σz²) over the block's ground with stereo." + (TERRAIN_NOTE if terrain else ""))
    return row


def _job_accuracy_rows(ws: Worksheet, row: int, accuracy: Sequence) -> int:
    """Each block's accuracy statement (`project.job_figures.BlockAccuracy`, as the proposal's page 1): the
    planner's figures for the job as exported; the row after its note."""
    ws.cell(row, 1, "Accuracy of each block (from the planner)").font = BOLD
    row += 1
    for column, header in enumerate(("Block (its own scenario)", "RMSEz (m)", "ASPRS (2023) class: NVA RMSEz ≤ (cm)",
                                     "Within the requirement", "Over"), 1):
        cell = ws.cell(row, column, header)
        cell.font, cell.fill, cell.border, cell.alignment = BOLD, HEADER_FILL, BOX, WRAP_CENTER
    ws.row_dimensions[row].height = 44  # three lines of the class's heading
    row += 1
    for block in accuracy:
        within = share_down(block.share_within_requirement)
        asprs = block.statement.asprs_class_cm
        values = ((f"{block.name}: {block.scenario}", None), (block.statement.rmse_z_m, "0.0"),
                  (asprs if math.isfinite(asprs) else "no class", "#,##0.#"), (within, "0.0%"),
                  ("its DEM" if block.over_dem else "its polygon", None))
        for column, (value, number_format) in enumerate(values, 1):
            cell = put_text(ws.cell(row, column), value) if isinstance(value, str) else ws.cell(row, column, value)
            cell.border, cell.alignment = BOX, WRAP_TOP
            if number_format:
                cell.number_format = number_format
        ws.row_dimensions[row].height = 28
        row += 1
    _note(ws, row, "Each block flies its own scenario; shares of each block rounded down to 0.1 %, over its DEM "
                   "(shadow and layover failing) when it names one; σz from Graham's (1975) model; RMSEz = "
                   "√(mean σz²) over the block's ground with stereo.")
    return row


def _summary_item(ws: Worksheet, row: int, label: str, quantity: str, unit: str, rate: str) -> int:
    """One line item, each a live formula: the quantity and the client rate (the rate with contingency and
    margin) rounded as printed, amount = their product rounded (`project.client_price`); empty or a word
    while the bid is incomplete."""
    ws.cell(row, 1, label).border = BOX
    decimals = quantity_decimals(unit)
    client_rate = round_formula(f"{rate}*(1+contingency_pct)*(1+margin_pct)", MONEY_DECIMALS)
    cells = (
        (2, f'=IF({BID_OK_NAME}=1,{round_formula(quantity, decimals)},"")',
         "#,##0" + ("." + "0" * decimals if decimals else "")),
        (4, f"={client_rate}", MONEY_CENTS),
        (5, f'=IF({BID_OK_NAME}=1,{round_formula(f"B{row}*D{row}", MONEY_DECIMALS)},"{CHECK_INPUTS}")',
         MONEY_CENTS),
    )
    for column, formula, number_format in cells:
        cell = ws.cell(row, column, formula)
        cell.number_format, cell.fill, cell.border = number_format, FORMULA_FILL, BOX
        cell.alignment = Alignment(horizontal="right")
    ws.cell(row, 3, unit).border = BOX
    return row + 1


def _summary_share_item(ws: Worksheet, row: int, label: str, first: int, last: int, pct: str) -> None:
    """QA / PM: a share (``pct``) of the amounts above it as printed, rounded as they are."""
    ws.cell(row, 1, label).border = BOX
    cells = (
        (2, f'=IF({BID_OK_NAME}=1,{round_formula(f"SUM(E{first}:E{last})", MONEY_DECIMALS)},"")', MONEY_CENTS),
        (4, f"={pct}", PERCENT),
        (5, f'=IF({BID_OK_NAME}=1,{round_formula(f"B{row}*D{row}", MONEY_DECIMALS)},"{CHECK_INPUTS}")',
         MONEY_CENTS),
    )
    for column, formula, number_format in cells:
        cell = ws.cell(row, column, formula)
        cell.number_format, cell.fill, cell.border = number_format, FORMULA_FILL, BOX
        cell.alignment = Alignment(horizontal="right")
    ws.cell(row, 3, SHARE_UNIT).border = BOX
