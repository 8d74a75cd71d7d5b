"""The Excel bid workbook: bid inputs as defined names, money as live formulas.

Sheets, in order:

- **Scenarios**: one row per scenario in project order: the computed accuracy
  (values), the bid in money as live formulas over the Inputs sheet's defined
  names and the row's own cells (they reproduce `planner_gui.core.cost.bid_cost`),
  then the flight plan and error budget (values from the planner).  A column
  "No stereo geometry (%)" shows when some scenario has ground where the rays
  meet at < 1° (hidden otherwise).  Printed one page wide per block of columns
  (separate print ranges), the # and name columns and the headers repeated.
- **Inputs**: every bid input as a workbook defined name (``hourly_rate``, …,
  the `BidInputs` field names), unlocked, validated between its least value
  (`BID_FIELD_INFO`) and its most (`BID_FIELD_MAX`), with its unit.
- **Cost vs accuracy**: native scatter charts of mean σz (y) against the
  relative cost and the total bid (x), as in the app and Graham's Figure 6.
- **Model**: the model, its assumptions and the citation.
- **Grid NN**: per scenario, σz over its evaluation region (2-D for right
  angle, a profile for parallel modes) with a colour scale, the per-source
  contributions and an embedded heatmap picture.  No stereo geometry (NaN in
  the core) is an empty cell, grey like the picture's.

User text (project and scenario names, the currency) is always written as a
text cell, never as a formula.  Each sheet is written by its own module of
`planner_gui.export.workbook`; this module puts them together.
"""

from __future__ import annotations

import os
import dataclasses
from pathlib import Path
from typing import Callable

from openpyxl import Workbook
from openpyxl.cell.cell import ILLEGAL_CHARACTERS_RE

from ..core.evaluation import Evaluation, evaluate
from ..project.fields import replace_unsafe
from ..project.project import Project
from ..project.scenario import with_unique_names
from ..project.accuracy_statement import AccuracyStatement, accuracy_statement
from ..project.terrain import scenario_terrain
from ..terrain.dem import Dem
from ..terrain.evaluate import TerrainCancelled, TerrainFigures
from .cancel import Cancelled, ExportCancelled, stop_if_cancelled
from .limits import check_export_size
from .sorties_sheet import write_sorties_sheet
from .workbook.chart import _write_chart_sheet
from .workbook.columns import grid_sheet_title
from .workbook.common import (
    APP_NAME,
    CHART_SHEET,
    INPUTS_SHEET,
    LINES_SHEET,
    MODEL_SHEET,
    SCENARIOS_SHEET,
    SUMMARY_SHEET,
    _page_header,
)
from .workbook.grids import GridScale, _write_grid_sheet, _write_terrain_map
from .workbook.inputs import _write_inputs
from .workbook.lines import _write_lines_sheet
from .workbook.model_sheet import _write_model_sheet
from .workbook.scenarios import _write_scenarios
from .workbook.summary import _write_summary, offered_scenario
# Also read here by other modules and the tests (the sheets themselves live in `workbook/`).
from .workbook.columns import COLUMN_LETTER, FIRST_SCENARIO_ROW, GROUP_ROW, SUBTITLE_ROWS
from .workbook.common import CHECK_INPUTS, CITATION, share_down
from .workbook.grids import GRID_CAP_2D
from .workbook.scenarios import NO_GEOMETRY_NOTE, PRINT_BLOCKS, SCENARIO_NOTES

__all__ = [
    "APP_NAME", "CHECK_INPUTS", "CITATION", "COLUMN_LETTER", "FIRST_SCENARIO_ROW", "GRID_CAP_2D", "GROUP_ROW",
    "GridScale", "NO_GEOMETRY_NOTE", "PRINT_BLOCKS", "SCENARIO_NOTES", "SUBTITLE_ROWS", "Workbook",
    "export_workbook", "grid_sheet_title", "offered_scenario", "share_down",
]


Progress = Callable[[int, int], None]


# --- entry point ----------------------------------------------------------------------------------

def export_workbook(
    project: Project,
    path: str | os.PathLike[str],
    resolution: int = 64,
    progress: Progress | None = None,
    offered: int | None = None,
    dem: Dem | None = None,
    cancelled: Cancelled | None = None,
    project_file: str | os.PathLike[str] | None = None,
) -> int | None:
    """Write the project's bid workbook (.xlsx), atomically; return the scenario (0-based) its Summary offers.

    Parameters
    ----------
    project : Project
        The scenarios (in table order) and the bid inputs.
    path : path-like
        The workbook to write; replaced only once the new file is complete.
    resolution : int
        Samples per axis of each scenario's evaluation region for the
        statistics and the pictures.  The σz numbers on the grid sheets use at
        most `GRID_CAP_2D` (right angle) or `PROFILE_CAP` (parallel) samples.
    progress : callable, optional
        Called as ``progress(done, total)`` from the calling thread (the GUI runs this in a worker):
        ``total`` is the scenarios + 2; ``done`` counts the scenarios written, then the other sheets
        (``done == total - 1`` while the file is saved), then the save.
    offered : int, optional
        The scenario (0-based) the Summary offers, such as the app's selected
        row; by default `offered_scenario` picks it.
    dem : Dem, optional
        The project's DEM (`planner_gui.project.terrain.project_dem`): each scenario's figures over the
        terrain go on the Scenarios sheet and in the Summary's accuracy statement, its terrain map on its
        grid sheet.
    cancelled : callable, optional
        Looked at between the steps (and within a scenario's figures over the DEM): True stops the export
        with `ExportCancelled` and the file is not touched (a save under way is thrown away).
    project_file : path-like, optional
        The project's file: a job's blocks' DEMs (relative to it) judge the Summary's statement of each block.

    Raises
    ------
    OSError
        The file cannot be written.
    PlanError
        The DEM does not cover the block and a scenario's swaths.
    ExportCancelled
        ``cancelled()`` returned True.
    """
    if resolution < 1:
        raise ValueError("resolution must be at least 1")
    check_export_size(project, "bid workbook")
    # The Summary looks its offer up by name: a name repeated further down is numbered in the workbook.
    project = dataclasses.replace(project, scenarios=with_unique_names(project.scenarios))
    scenarios = list(project.scenarios)
    total_steps = len(scenarios) + 2
    report = progress or (lambda _done, _total: None)
    report(0, total_steps)

    workbook = Workbook()
    summary_ws = workbook.active
    summary_ws.title = SUMMARY_SHEET
    scenarios_ws = workbook.create_sheet(SCENARIOS_SHEET)
    inputs_ws = workbook.create_sheet(INPUTS_SHEET)
    chart_ws = workbook.create_sheet(CHART_SHEET)
    lines_ws = workbook.create_sheet(LINES_SHEET)
    model_ws = workbook.create_sheet(MODEL_SHEET)
    _write_inputs(workbook, inputs_ws, project)
    job_items = write_sorties_sheet(workbook, project)  # a job with a base: the Summary's hours over its sorties

    evaluations: list[Evaluation] = []
    # Each scenario's figures over the DEM; its whole result (grids) only while its map is drawn.
    terrains: list[TerrainFigures] | None = [] if dem is not None and project.block is not None else None
    statements: list[AccuracyStatement] | None = [] if terrains is not None else None  # RMSEz over the DEM
    scale = GridScale.of(scenarios)
    for index, scenario in enumerate(scenarios):
        stop_if_cancelled(cancelled)
        evaluation = evaluate(scenario, resolution, project.bid.block)
        evaluations.append(evaluation)
        grid_ws = workbook.create_sheet(grid_sheet_title(index))
        _write_grid_sheet(grid_ws, index, scenario, evaluation, resolution, scale)
        if terrains is not None:
            try:
                result = scenario_terrain(project, index, dem, cancelled=cancelled)
            except TerrainCancelled:
                raise ExportCancelled() from None
            _write_terrain_map(grid_ws, project, scenario, result, evaluation.is_2d)
            terrains.append(result.figures)
            statements.append(accuracy_statement(scenario, evaluation, project.bid, project.block, result))
        report(index + 1, total_steps)

    _write_scenarios(scenarios_ws, project, evaluations, terrains, statements)
    chosen = offered if offered is not None and 0 <= offered < len(scenarios) else offered_scenario(
        project, evaluations, terrains)
    imagery = None
    if project.images:  # images scenarios (SPEC §20): their own sheet, after the flown scenarios'
        from .workbook.images_sheet import IMAGES_SHEET, write_images_sheet
        from ..project.images import images_figures

        figures = images_figures(project)
        imagery = (figures, write_images_sheet(workbook.create_sheet(IMAGES_SHEET, 2), project, figures))
    accuracy = None
    if project.job is not None and project.job.blocks:  # the job's blocks each fly their own scenario
        from ..project.job_figures import job_block_accuracy

        accuracy = job_block_accuracy(project, project_file, resolution)
    _write_summary(workbook, summary_ws, project, evaluations, chosen, terrain=terrains is not None,
                   job_items=job_items, imagery=imagery, job_accuracy=accuracy)
    _write_chart_sheet(chart_ws, project, evaluations)
    _write_lines_sheet(lines_ws, project)
    _write_model_sheet(model_ws, resolution)
    _set_properties(workbook, project)
    for ws in workbook.worksheets:
        _page_header(ws, project.name)
    workbook.active = 0
    stop_if_cancelled(cancelled)
    report(total_steps - 1, total_steps)
    _save_atomically(workbook, Path(path), cancelled)
    report(total_steps, total_steps)
    return chosen


def _save_atomically(workbook: Workbook, path: Path, cancelled: Cancelled | None = None) -> None:
    from ..project.atomic import write_file_atomically  # imported here: the rest of this module is edited elsewhere

    def save(temporary: Path) -> None:
        workbook.save(temporary)
        stop_if_cancelled(cancelled)  # cancelled while saving: the temporary goes, the file is untouched

    write_file_atomically(path, save)


def _set_properties(workbook: Workbook, project: Project) -> None:
    props = workbook.properties
    props.title = replace_unsafe(ILLEGAL_CHARACTERS_RE.sub("\ufffd", f"Radar stereo mapping bid: {project.name}"))
    props.subject = "Radar stereo mapping flight plan and bid (Graham 1975 error model)"
    props.creator = APP_NAME
    props.lastModifiedBy = APP_NAME
    props.keywords = "radar stereo, radargrammetry, flight planning, bid"
    props.description = (
        "Money figures on the Scenarios sheet are live formulas over the Inputs sheet's defined names."
    )
