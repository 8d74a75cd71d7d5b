"""The commands ``evaluate``, ``export`` and ``reproduce``: no window, and Qt is never imported.

``planner-gui`` itself is :mod:`planner_gui.launcher`, which hands a command word to :func:`main` here and
opens the desktop app otherwise.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path
from typing import Any, Sequence

from .core.cost import bid_cost
from .core.evaluation import DEFAULT_RESOLUTION, Evaluation, evaluate
from .core.plan_error import PlanError
from .project import fileformat
from .project.project import Project
from .textformat import percent, format_table

COMMANDS = ("evaluate", "export", "reproduce")
MAX_RESOLUTION = 4096
EXIT_BAD_INPUT = 1
EXIT_USAGE = 2


class OneLineParser(argparse.ArgumentParser):
    """Usage errors as one line, exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see --help)\n")


def _resolution(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--resolution = {text!r}: must be a whole number") from None
    if not 1 <= value <= MAX_RESOLUTION:
        raise argparse.ArgumentTypeError(f"--resolution = {value}: must be from 1 to {MAX_RESOLUTION}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="planner-gui", description="Stereo Radar Flight Planner (Graham 1975).")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    ev = commands.add_parser("evaluate", help="print each scenario's predicted σz and cost")
    ev.add_argument("project", type=Path, help="project file (.json)")
    ev.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ev.add_argument("--resolution", type=_resolution, default=DEFAULT_RESOLUTION,
                    help=f"samples per axis of each region (default {DEFAULT_RESOLUTION})")
    ex = commands.add_parser("export", help="write the Excel bid workbook")
    ex.add_argument("project", type=Path, help="project file (.json)")
    ex.add_argument("-o", "--output", type=Path, required=True, help="workbook to write (.xlsx)")
    ex.add_argument("--resolution", type=_resolution, default=DEFAULT_RESOLUTION,
                    help=f"samples per axis of each region for the statistics and pictures (default "
                         f"{DEFAULT_RESOLUTION}); the grid tables hold at most 64 × 64")
    commands.add_parser("reproduce", help="print Table 2 and Figure 4 beside the paper's values")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command (``evaluate``, ``export``, ``reproduce``) and return the exit status.

    Bad input gives one line on stderr and status 1; a usage error one line and status 2.
    """
    args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    try:
        return _run_command(args)
    except PlanError as error:
        print(f"planner-gui: {error.message}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # planner-gui evaluate … | head
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115  (keeps the exit at shutdown quiet)
        return 0


def _run_command(args: argparse.Namespace) -> int:
    if args.command == "reproduce":
        from .reproduce import reproduction_report

        print(reproduction_report())
        return 0
    project = _load(args.project)
    if args.command == "evaluate":
        evaluations = [evaluate(s, args.resolution) for s in project.scenarios]
        if args.json:
            print(json.dumps(evaluation_json(project, evaluations, args.resolution), indent=2, allow_nan=False))
        else:
            print(evaluation_table(project, evaluations))
        return 0
    from .export.excel import export_workbook

    if args.output.suffix.lower() != ".xlsx":
        raise PlanError("--output", str(args.output), "the bid workbook's name must end in .xlsx")
    try:
        export_workbook(project, args.output, resolution=args.resolution)
    except OSError as error:
        raise PlanError("--output", str(args.output), f"cannot write: {error.strerror or error}") from None
    print(f"wrote {args.output}")
    return 0


def _load(path: Path) -> Project:
    try:
        return fileformat.load(path)
    except PlanError as error:
        if error.field:
            raise PlanError(f"{path}: {error.field}", error.value, error.rule) from None
        raise PlanError("", None, f"{path}: {error.rule}") from None


def _number(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def scenario_json(project: Project, index: int, evaluation: Evaluation) -> dict[str, Any]:
    """One scenario's results under the SPEC's names (and a few more)."""
    scenario = project.scenarios[index]
    bid = bid_cost(scenario, project.bid)
    return {
        "name": scenario.name,
        "mode": str(scenario.mode),
        "look": str(scenario.look),
        "viewing_mode": evaluation.mode.label,
        "mean_sigma_z_m": _number(evaluation.mean_sigma_z_m),
        "min_sigma_z_m": _number(evaluation.min_sigma_z_m),
        "max_sigma_z_m": _number(evaluation.max_sigma_z_m),
        "share_within_requirement": evaluation.share_within_requirement,
        "no_geometry_share": evaluation.no_geometry_share,
        "required_sigma_z_m": scenario.required_sigma_z_m,
        "relative_cost": evaluation.relative_cost.total,
        "relative_cost_collection": evaluation.relative_cost.collection,
        "relative_cost_reduction": evaluation.relative_cost.reduction,
        "contributions_m": {k: _number(v) for k, v in evaluation.mean_contributions_m.items()},
        "le90_m": _number(evaluation.le90_m),
        "le95_m": _number(evaluation.le95_m),
        "no_geometry_points": evaluation.no_geometry_points,
        "samples": int(evaluation.sigma_z_m.size),
        "block": {
            "lines": bid.lines,
            "line_km": _number(bid.line_km),
            "stereo_share": evaluation.block.stereo_share,
            "share_within_requirement": evaluation.block.share_within_requirement,
        },
        "warnings": evaluation.warnings(),
        "bid": {
            "currency": project.bid.currency,
            "lines": bid.lines,
            "line_km": _number(bid.line_km),
            "flight_hours": _number(bid.flight_hours),
            "collection": _number(bid.collection),
            "reduction": _number(bid.reduction),
            "contingency": _number(bid.contingency),
            "total": _number(bid.total),
        },
    }


def evaluation_json(project: Project, evaluations: list[Evaluation], resolution: int) -> dict[str, Any]:
    return {
        "project": project.name,
        "resolution": resolution,
        "scenarios": [scenario_json(project, i, e) for i, e in enumerate(evaluations)],
    }


def evaluation_table(project: Project, evaluations: list[Evaluation]) -> str:
    """The evaluate command's table, one row a scenario."""
    headers = ("Scenario", "Mean σz", "Min", "Max", "LE90", "Stereo", "≤ req.", "Rel. cost",
               f"Total ({project.bid.currency})")
    rows = []
    for scenario, e in zip(project.scenarios, evaluations):
        total = bid_cost(scenario, project.bid).total
        rows.append((
            scenario.name,
            _metres(e.mean_sigma_z_m), _metres(e.min_sigma_z_m), _metres(e.max_sigma_z_m),
            _metres(e.le90_m),
            percent(e.block.stereo_share),
            percent(e.block.share_within_requirement),
            f"{e.relative_cost.total:.2f}",
            f"{total:,.0f}",
        ))
    lines = [f"{project.name}",
             "σz in metres, 1σ, over each scenario's stereo region; 'Stereo' is the share of the block with "
             "stereo and '≤ req.' the share of the block within the requirement", ""]
    lines += format_table(headers, rows)
    notes = []
    for index, (s, e) in enumerate(zip(project.scenarios, evaluations), 1):
        for warning in e.warnings():
            notes.append(f"  ! {index}. {s.name}: {warning}")
        if e.no_geometry_points and not e.has_no_stereo_geometry:
            notes.append(f"  {index}. {s.name}: {e.no_geometry_points} points with no stereo geometry")
    return "\n".join(lines + (["", "Warnings and notes:"] + notes if notes else []))



def _metres(value: float) -> str:
    return "—" if not math.isfinite(value) else f"{value:.1f}"
