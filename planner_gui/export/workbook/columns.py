"""The Scenarios sheet's columns and its live money formulas (they reproduce `core.cost.bid_cost`)."""

from __future__ import annotations

from dataclasses import dataclass

from openpyxl.utils import get_column_letter

from ...core.cost import CEIL_DECIMALS
from ...project.accuracy_statement import rmse_label
from ...project.schema import SCENARIO_FIELD
from ...textformat import RELATIVE_COST_NUMBER_FORMAT
from .common import AREA_NAME, CHECK_INPUTS, INPUT_PROBLEMS_NAME, METRES, METRES_1, MONEY, SHARE
# Scenarios: row 1 the title, rows 2-4 the notes (one short line each, so that each prints whole on
# page 1 without merged cells), row 5 the column groups, row 6 the headers, then one row a scenario.
SUBTITLE_ROWS = (2, 3, 4)
GROUP_ROW = 5
FIRST_SCENARIO_ROW = 7


# --- the scenario table -------------------------------------------------------------------------

@dataclass(frozen=True)
class Column:
    """One column of the Scenarios sheet."""

    key: str
    header: str
    group: str
    width: float
    number_format: str = "General"
    kind: str = "value"  # "value" (from the planner), "text" (user text) or "formula"


def _field_column(name: str, group: str, width: float) -> Column:
    """A Scenarios column for a scenario field, titled and formatted from the schema."""
    spec = SCENARIO_FIELD[name]
    number_format = {"length": METRES_1 if group == "budget" else METRES, "angle": "0.00", "count": "0"}
    return Column(name, spec.title, group, width, number_format.get(spec.kind, "General"))


COLUMNS: tuple[Column, ...] = (
    Column("index", "#", "scenario", 4.5, "0"),
    Column("name", "Scenario", "scenario", 50, kind="text"),
    Column("mean", "Mean σz (m)", "accuracy", 8, METRES_1),
    Column("rigorous_mean", "Rigorous mean σz (m)", "accuracy", 9, METRES_1),
    Column("min", "Min σz (m)", "accuracy", 8, METRES_1),
    Column("max", "Max σz (m)", "accuracy", 8, METRES_1),
    Column("le90", "LE90 (m)", "accuracy", 8, METRES_1),
    # SPEC §21: √(mean σz²) over the block's points with stereo, and the ASPRS (2023) class it meets.
    Column("rmse_z", rmse_label(False, "m"), "accuracy", 9, METRES_1),  # over the DEM with terrain: scenarios.py
    Column("asprs_class", "ASPRS 2023 class: NVA RMSEz ≤ (cm)", "accuracy", 11, "#,##0.0"),
    Column("required_sigma_z_m", "Required σz (m)", "accuracy", 9, METRES_1),
    Column("stereo_share", "Stereo (% of block)", "accuracy", 10, SHARE),
    Column("share", "Within requirement (% of block)", "accuracy", 13, SHARE),
    Column("region_share", "Within requirement (% of region)", "accuracy", 13, SHARE),
    # Hidden unless some scenario has ground with no stereo geometry (rays converging at < 1°).
    Column("no_geometry", "No stereo geometry (%)", "accuracy", 10, "0.0%"),
    # Over the project's DEM (SPEC §12), hidden without one: masked cells fail and are left out of mean, LE90.
    Column("terrain_mean", "Terrain: mean σz (m)", "accuracy", 9, METRES_1),
    Column("terrain_le90", "Terrain: LE90 (m)", "accuracy", 9, METRES_1),
    Column("terrain_share", "Terrain: within requirement (% of the block over the DEM)", "accuracy", 13, SHARE),
    Column("terrain_shadow", "Terrain: shadow (%)", "accuracy", 9, SHARE),
    Column("terrain_layover", "Terrain: layover (%)", "accuracy", 9, SHARE),
    Column("terrain_no_stereo", "Terrain: no stereo (%)", "accuracy", 9, SHARE),
    Column("relative_cost", "Relative cost", "accuracy", 8, RELATIVE_COST_NUMBER_FORMAT),
    # The line rule of the scenario's mode: per strip × ⌈extent / strip⌉ + extra, for each set.
    Column("strip_a", "Strip A (m)", "money", 9, METRES),
    Column("per_strip_a", "Lines per strip A", "money", 7, "0"),
    Column("extra_a", "Extra lines A", "money", 7, "0"),
    Column("strip_b", "Strip B (m)", "money", 9, METRES),
    Column("per_strip_b", "Lines per strip B", "money", 7, "0"),
    Column("extra_b", "Extra lines B", "money", 7, "0"),
    Column("images_reduced", "Images reduced k", "money", 8.5, "0"),
    Column("located_lines", "Lines over the polygon", "money", 8, "0"),
    Column("imaged_km", "Imaged km over the polygon", "money", 9, "#,##0.0"),
    Column("lines_along_length", "Lines along the block", "money", 8, "0", "formula"),
    Column("lines_across", "Lines across the block", "money", 8, "0", "formula"),
    Column("lines", "Lines", "money", 7, "0", "formula"),
    Column("line_km", "Line-km (km)", "money", 8, "#,##0", "formula"),
    Column("flight_hours", "Flight hours (h)", "money", 8, "0.0", "formula"),
    Column("collection", "Collection", "money", 12, MONEY, "formula"),
    Column("reduction_cost", "Data reduction", "money", 12, MONEY, "formula"),
    Column("qa_pm", "QA / PM", "money", 11, MONEY, "formula"),
    Column("contingency", "Contingency", "money", 12, MONEY, "formula"),
    # SPEC §14's "Total": the price before margin and tax, named for what it is.
    Column("total", "Cost + contingency", "money", 13, MONEY, "formula"),
    Column("viewing_mode", "Viewing mode", "plan", 16),
    _field_column("mode", "plan", 11),
    _field_column("look", "plan", 13),
    _field_column("altitude_m", "plan", 9),
    _field_column("altitude2_m", "plan", 9),
    _field_column("terrain_m", "plan", 8.5),
    _field_column("near_range_m", "plan", 9),
    _field_column("swath_m", "plan", 9),
    _field_column("spacing_m", "plan", 9),
    _field_column("coverage", "plan", 8),
    _field_column("reduction", "plan", 10),
    _field_column("sigma_range_m", "budget", 8),
    _field_column("sigma_across_m", "budget", 8),
    _field_column("sigma_vertical_m", "budget", 8.5),
    _field_column("sigma_ortho_deg", "budget", 9),
    Column("grid", "σz grid", "scenario", 9, kind="text"),
    # Last, after the print blocks: the Summary's accuracy statement names it for the offered option.
    Column("requirement_source", SCENARIO_FIELD["requirement_source"].label, "scenario", 28, kind="text"),
)
CENTRED_COLUMNS = frozenset({"mode", "look", "coverage", "reduction", "grid", "viewing_mode"})
NOT_APPLICABLE = "n/a"
COLUMN_LETTER: dict[str, str] = {c.key: get_column_letter(i) for i, c in enumerate(COLUMNS, 1)}
GROUP_TITLES = {
    "plan": "Flight plan (from the planner)",
    "budget": "Error budget, 1σ",
    "accuracy": "Accuracy (from the planner)",
}


def _ceil(quotient: str) -> str:
    """`core.cost.lines_to_cover` as a formula: ceiling of the quotient rounded to 9 places."""
    return f"ROUNDUP(ROUND({quotient},{CEIL_DECIMALS}),0)"


def scenario_formulas(row: int) -> dict[str, str]:
    """The live money formulas of one Scenarios row (reproduce `core.cost.bid_cost`).

    The line counts follow the row's line rule (`core.plan.LineSet`, written by
    the planner): lines per strip × ⌈extent / strip⌉ + extra lines, the extent
    being the block's width for set A and its length for the crossing set B.
    Only functions every Excel since 2007 and LibreOffice know: IF, N, ROUND,
    ROUNDUP, MIN, MAX.  Percentages are fractions (contingency_pct 0.1 is 10 %),
    and every formula shows `CHECK_INPUTS` while an input is out of range.
    """
    c = {key: f"{letter}{row}" for key, letter in COLUMN_LETTER.items()}
    strips_a = _ceil(f"block_width_m/{c['strip_a']}")
    strips_b = _ceil(f"block_length_m/{c['strip_b']}")
    formulas = {
        "lines_along_length": f"{c['per_strip_a']}*{strips_a}+{c['extra_a']}",
        "lines_across": f"IF(N({c['strip_b']})=0,0,{c['per_strip_b']}*{strips_b}+{c['extra_b']})",
        # A located block: the lines laid over its polygon (count and imaging km from the planner).
        "lines": f"IF(N({c['located_lines']})>0,{c['located_lines']},{c['lines_along_length']}+{c['lines_across']})",
        "line_km": f"IF(N({c['located_lines']})>0,{c['imaged_km']}+{c['located_lines']}*run_in_m/1000,"
                   f"({c['lines_along_length']}*(block_length_m+run_in_m)"
                   f"+{c['lines_across']}*(block_width_m+run_in_m))/1000)",
        "flight_hours": f"{c['line_km']}/ground_speed_kmh+{c['lines']}*turn_time_min/60+transit_time_h",
        "collection": f"{c['flight_hours']}*hourly_rate+mobilisation+demobilisation"
                      "+crew_people*crew_days*per_diem+standby_days*standby_day_rate",
        "reduction_cost": f"reduction_rate_per_km2*{AREA_NAME}*({c['images_reduced']}/2)",
        "qa_pm": f"qa_pm_pct*({c['collection']}+{c['reduction_cost']})",
        "contingency": f"contingency_pct*({c['collection']}+{c['reduction_cost']}+{c['qa_pm']})",
        "total": f"{c['collection']}+{c['reduction_cost']}+{c['qa_pm']}+{c['contingency']}",
    }
    # A blank or out-of-range input shows a word, not #DIV/0! or a silently wrong number.
    return {key: f'=IF({INPUT_PROBLEMS_NAME}>0,"{CHECK_INPUTS}",{formula})' for key, formula in formulas.items()}


def grid_sheet_title(index: int) -> str:
    """Sheet name of scenario ``index`` (0-based)'s σz grid: ``Grid 01``, …"""
    return f"Grid {index + 1:02d}"


def _column(key: str) -> Column:
    return next(c for c in COLUMNS if c.key == key)
