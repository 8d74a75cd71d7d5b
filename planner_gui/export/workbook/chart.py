"""The Cost vs accuracy sheet: mean σz against relative cost and against the total bid."""

from __future__ import annotations

import math
from typing import Sequence

from openpyxl.cell.cell import ILLEGAL_CHARACTERS_RE
from openpyxl.chart import Reference, ScatterChart, Series
from openpyxl.chart.label import DataLabelList
from openpyxl.chart.marker import Marker
from openpyxl.chart.data_source import StrData, StrRef, StrVal
from openpyxl.chart.shapes import GraphicalProperties
from openpyxl.chart.text import Text
from openpyxl.chart.title import Title
from openpyxl.styles import Font
from openpyxl.utils import get_column_letter, quote_sheetname
from openpyxl.utils.cell import coordinate_from_string
from openpyxl.worksheet.worksheet import Worksheet

from ...core.evaluation import Evaluation
from ...core.modes import viewing_mode
from ...project.bidding import scenario_bid
from ...project.project import Project
from ...project.scenario import Scenario
from .columns import COLUMNS, FIRST_SCENARIO_ROW, _column
from .common import BOLD, CURRENCY_NAME, FONT_NAME, NOTE_FONT, SCENARIOS_SHEET, TITLE_FONT, _page_setup, put_text


# --- charts ----------------------------------------------------------------------------------------------

def _mode_colour(scenario: Scenario) -> tuple[str, str]:
    """The scenario's viewing mode's colour on the charts and its label: the mode's own (`ViewingMode.colour`)."""
    mode = viewing_mode(scenario)
    return mode.colour, mode.label


LABEL_POSITIONS = {"r": (1.0, 0.0), "l": (-1.0, 0.0), "t": (0.0, 1.0), "b": (0.0, -1.0)}


def label_positions(points: Sequence[tuple[float, float] | None]) -> list[str]:
    """Where each point's number goes (right, left, above, below) so that labels stay clear of the other points
    and of the labels placed before them (SPEC §21: no overlapping labels), greedily in order.

    ``points`` are (x, y) in data units (None: not drawn); each axis is scaled to its range first.
    """
    shown = [p for p in points if p is not None and all(math.isfinite(v) for v in p)]
    if not shown:
        return ["r"] * len(points)
    xs, ys = [p[0] for p in shown], [p[1] for p in shown]
    span_x, span_y = (max(xs) - min(xs)) or 1.0, (max(ys) - min(ys)) or 1.0
    unit = [None if p is None or not all(math.isfinite(v) for v in p)
            else ((p[0] - min(xs)) / span_x, (p[1] - min(ys)) / span_y) for p in points]
    placed: list[tuple[float, float]] = []
    positions = []
    for here in unit:
        if here is None:
            positions.append("r")
            continue

        def crowding(key: str) -> float:
            dx, dy = LABEL_POSITIONS[key]
            centre = (here[0] + 0.04 * dx, here[1] + 0.05 * dy)
            others = [q for q in unit if q is not None and q is not here] + placed
            return sum(math.exp(-((centre[0] - q[0]) ** 2 + (centre[1] - q[1]) ** 2) / 0.03 ** 2) for q in others)

        best = min(LABEL_POSITIONS, key=lambda key: (crowding(key), key != "r"))
        dx, dy = LABEL_POSITIONS[best]
        placed.append((here[0] + 0.04 * dx, here[1] + 0.05 * dy))
        positions.append(best)
    return positions


def _scatter(ws: Worksheet, project: Project, x_key: str, title: str, x_title: str,
             x_format: str, positions: Sequence[str] | None = None) -> ScatterChart:
    """Mean σz (y) against a cost (x), one labelled point per scenario: the app's chart, Graham's Fig. 6."""
    chart = ScatterChart()
    chart.title = title
    chart.style = 2
    chart.legend = None
    chart.height, chart.width = 11, 22
    chart.x_axis.title = x_title
    chart.y_axis.title = "Mean σz over the region (m, 1σ)"
    chart.x_axis.number_format = x_format
    chart.y_axis.number_format = "0"
    chart.x_axis.delete = False
    chart.y_axis.delete = False
    scenarios_ws = ws.parent[SCENARIOS_SHEET]
    mean_col = COLUMNS.index(_column("mean")) + 1
    x_col = COLUMNS.index(_column(x_key)) + 1
    for index, scenario in enumerate(project.scenarios):
        row = FIRST_SCENARIO_ROW + index
        series = Series(Reference(scenarios_ws, min_col=mean_col, min_row=row),
                        Reference(scenarios_ws, min_col=x_col, min_row=row),
                        title=str(index + 1))
        colour = _mode_colour(scenario)[0]
        series.marker = Marker(symbol="circle", size=7)
        series.graphicalProperties.line.noFill = True
        series.marker.graphicalProperties = GraphicalProperties(solidFill=colour)
        series.marker.graphicalProperties.line.solidFill = colour
        series.dLbls = DataLabelList(showSerName=True, showVal=False, showCatName=False,
                                     showLegendKey=False, showPercent=False, showLeaderLines=False)
        series.dLbls.position = positions[index] if positions else "r"
        chart.series.append(series)
    return chart


CHART_TITLE_CELL = "Z1"
CHART_AXIS_CELL = "Z2"


def _cell_title(ws: Worksheet, coordinate: str, shown: str) -> Title:
    """A chart or axis title that shows a cell's text (and follows it); ``shown`` is its text today."""
    column, row = coordinate_from_string(coordinate)
    ref = f"{quote_sheetname(ws.title)}!${column}${row}"
    cache = StrData(ptCount=1, pt=[StrVal(idx=0, v=ILLEGAL_CHARACTERS_RE.sub("\ufffd", shown))])
    return Title(tx=Text(strRef=StrRef(f=ref, strCache=cache)), overlay=False)


def _write_chart_sheet(ws: Worksheet, project: Project, evaluations: Sequence[Evaluation] = ()) -> None:
    ws["A1"] = "Accuracy against cost (Graham 1975, Fig. 6)"
    ws["A1"].font = TITLE_FONT
    ws["A2"] = ("Each point is one scenario, labelled with its number (#) on the Scenarios sheet; "
                "lower left is cheaper and more accurate. The money chart follows the Inputs sheet.")
    ws["A2"].font = NOTE_FONT
    if project.scenarios:
        means = [e.mean_sigma_z_m for e in evaluations]
        relative = [(e.relative_cost.total, m) for e, m in zip(evaluations, means)]
        totals = [(scenario_bid(s, project.bid, project.block).total, m) for s, m in zip(project.scenarios, means)]
        ws.add_chart(_scatter(ws, project, "relative_cost", "Mean σz against relative cost (Table 1)",
                              "Relative cost (normal stereo = 1)", "0.0",
                              label_positions(relative) if evaluations else None), "A4")
        money_chart = _scatter(ws, project, "total", "Mean σz against cost + contingency",
                               "Cost + contingency", "#,##0", label_positions(totals) if evaluations else None)
        # The title and the axis read cells that follow the currency cell (a fixed "USD" went stale).  Their
        # cached text, which LibreOffice shows, names no currency: it would be the exported one.
        ws[CHART_TITLE_CELL] = f'="Mean σz against cost + contingency ("&{CURRENCY_NAME}&")"'
        ws[CHART_AXIS_CELL] = f'="Cost + contingency, before margin and tax ("&{CURRENCY_NAME}&")"'
        for key in (CHART_TITLE_CELL, CHART_AXIS_CELL):
            ws[key].font = Font(name=FONT_NAME, color="FFFFFF")  # kept for the chart, not for reading
        money_chart.title = _cell_title(ws, CHART_TITLE_CELL, "Mean σz against cost + contingency")
        money_chart.x_axis.title = _cell_title(ws, CHART_AXIS_CELL,
                                               "Cost + contingency, before margin and tax (Inputs sheet's currency)")
        ws.add_chart(money_chart, "A27")
    key_col = 14
    ws.cell(4, key_col, "#").font = BOLD
    ws.cell(4, key_col + 1, "Scenario").font = BOLD
    ws.cell(4, key_col + 2, "Kind").font = BOLD
    for index, scenario in enumerate(project.scenarios):
        row = 5 + index
        ws.cell(row, key_col, index + 1)
        put_text(ws.cell(row, key_col + 1), scenario.name)
        colour, label = _mode_colour(scenario)
        kind = ws.cell(row, key_col + 2, label)
        kind.font = Font(name=FONT_NAME, color=colour, bold=True)
    ws.column_dimensions[get_column_letter(key_col)].width = 4.5
    ws.column_dimensions[get_column_letter(key_col + 1)].width = 60
    ws.column_dimensions[get_column_letter(key_col + 2)].width = 24
    _page_setup(ws, landscape=True)
    # The chart titles' cells (column Z) stay off the page.
    ws.print_area = f"A1:{get_column_letter(key_col + 2)}{max(50, 5 + len(project.scenarios))}"
