"""The commands ``evaluate``, ``export`` and ``reproduce``: no window, and Qt is never imported.

``planner-gui`` itself is :mod:`planner_gui.launcher`, which hands a command word to :func:`main` here and
opens the desktop app otherwise.
"""

from __future__ import annotations

import argparse
import errno
import json
import math
import os
import sys
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from .project import commands
from .project.flight_lines import write_flight_lines
from .project.bidding import block_result, scenario_bid
from .core.evaluation import DEFAULT_RESOLUTION, Evaluation, evaluate
from .core.plan_error import PlanError
from .project import fileformat
from .project.project import Project
from .textformat import percent, format_table

COMMANDS = ("evaluate", "export", "reproduce", "lines", "block", "terrain")
LINE_FORMATS = (".geojson", ".kml", ".kmz", ".shp", ".csv", ".gpx")  # geo.formats.FORMATS, without loading it
MAX_RESOLUTION = 4096
MAX_WORK_SAMPLES = 10_000 * 256**2
"""The most work one command takes on: scenarios × resolution² (10,000 scenarios at the default 256)."""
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
    li = commands.add_parser("lines", help="write a scenario's flight lines over the located block")
    li.add_argument("project", type=Path, help="project file (.json) with a located block")
    li.add_argument("--scenario", type=_positive, default=1, metavar="K", help="scenario number, 1-based (default 1)")
    li.add_argument("-o", "--output", type=Path, required=True,
                    help="file to write; the format follows its extension: " + ", ".join(LINE_FORMATS))
    te = commands.add_parser("terrain", help="write a scenario's σz and mask codes over the project's DEM")
    te.add_argument("project", type=Path, help="project file (.json) with a located block and a terrain")
    te.add_argument("--scenario", type=_positive, default=1, metavar="K", help="scenario number, 1-based (default 1)")
    te.add_argument("-o", "--output", type=Path, required=True,
                    help="σz grid to write (.asc, on the DEM's grid and CRS, with a .prj)")
    te.add_argument("--mask", type=Path, default=None,
                    help="mask-code grid to write (.asc): 0 visible stereo, 1 shadow, 2 layover, 3 both, "
                         "4 no usable stereo pair")
    bl = commands.add_parser("block", help="set the project's block from an area-of-interest file")
    bl.add_argument("project", type=Path, help="project file (.json)")
    bl.add_argument("--aoi", type=Path, required=True, help="area of interest: .kml, .kmz, .geojson/.json, .shp")
    bl.add_argument("--part", type=_positive, default=None, metavar="K",
                    help="which polygon, 1-based, when the file holds several")
    bl.add_argument("--heading", type=float, default=None, metavar="DEG",
                    help="the lines' grid bearing, clockwise from grid north (default: the polygon's long axis)")
    bl.add_argument("--crs", default=None, help="the planning CRS (default: the UTM zone of the centroid)")
    bl.add_argument("-o", "--output", type=Path, required=True, help="project file to write (.json)")
    return parser


class OutputError(Exception):
    """Standard output cannot take the command's output (closed, full disk, ...)."""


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
        _silence_stdout()
        return 0
    except OutputError as error:
        _silence_stdout()
        print(f"planner-gui: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError:
        print(f"planner-gui: {args.command}: out of memory: use a smaller --resolution or split the project "
              "into smaller files", file=sys.stderr)
        return EXIT_BAD_INPUT


def write_output(text: str) -> None:
    """Print ``text`` and a newline to standard output, flushed, or raise `OutputError`.

    Characters the output's encoding cannot hold (a cp1252 console or file on
    Windows) are written as ``?``, with one note on standard error.
    """
    stream = sys.stdout
    if stream is None:  # started with standard output closed
        raise OutputError("cannot write the output: standard output is closed")
    encoding = getattr(stream, "encoding", None) or "utf-8"
    try:
        text.encode(encoding)
    except UnicodeEncodeError:
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="replace")
        # In ASCII: standard error has the same encoding.
        print(f"planner-gui: the output's encoding ({encoding}) cannot hold some characters (such as sigma): "
              "they are written as '?'; set PYTHONIOENCODING=utf-8 to keep them", file=sys.stderr)
    except LookupError:
        pass
    try:
        stream.write(text + "\n")
        stream.flush()
    except BrokenPipeError:
        raise
    except OSError as error:
        if error.errno == errno.EBADF:
            raise OutputError("cannot write the output: standard output is closed") from None
        raise OutputError(f"cannot write the output: {error.strerror or error}") from None
    except (UnicodeEncodeError, ValueError) as error:  # a stream without reconfigure, or one closed
        raise OutputError(f"cannot write the output: {error}") from None


def _silence_stdout() -> None:
    """Send what is left in stdout's buffer to the null device, so the exit stays quiet."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, sys.stdout.fileno())
        os.close(null)
    except (AttributeError, OSError, ValueError):
        pass
    sys.stdout = None  # type: ignore[assignment]


def _run_command(args: argparse.Namespace) -> int:
    if args.command == "reproduce":
        from .reproduce import reproduction_report

        write_output(reproduction_report())
        return 0
    if args.command == "export":
        _refuse_overwriting_the_input(args.project, args.output)
    project = _load(args.project)
    if args.command == "lines":
        return _write_lines(project, args)
    if args.command == "block":
        return _set_block(project, args)
    if args.command == "terrain":
        return _write_terrain(project, args)
    check_work(project, args.resolution)
    if args.command == "evaluate":
        # One scenario at a time: each Evaluation (its grids) is dropped once its figures are taken.
        evaluations = (evaluate(s, args.resolution) for s in project.scenarios)
        if args.json:
            from .project.terrain import project_dem

            dem = project_dem(project, args.project)
            for note in dem.notes if dem is not None else ():
                print(f"planner-gui: note: {note}", file=sys.stderr)
            write_output(json.dumps(evaluation_json(project, evaluations, args.resolution, dem), indent=2,
                                    allow_nan=False))
        else:
            write_output(evaluation_table(project, evaluations))
        return 0
    from .export.excel import export_workbook

    if args.output.suffix.lower() != ".xlsx":
        raise PlanError("--output", str(args.output), "the bid workbook's name must end in .xlsx")
    try:
        export_workbook(project, args.output, resolution=args.resolution)
    except OSError as error:
        raise PlanError("--output", str(args.output), f"cannot write: {error.strerror or error}") from None
    write_output(f"wrote {args.output}")
    return 0


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value}: must be 1 or more")
    return value


def _write_lines(project: Project, args: argparse.Namespace) -> int:
    if project.block is None:
        raise PlanError("", str(args.project), f"{args.project}: the project has no located block: set one with "
                                               "planner-gui block PROJECT --aoi FILE -o OUT.json")
    plan, written = write_flight_lines(project, args.scenario - 1, args.output)
    write_output(f"wrote {plan.line_count} lines ({plan.line_km:,.1f} line-km) of scenario {args.scenario} to "
                 + ", ".join(str(path) for path in written))
    return 0


def _set_block(project: Project, args: argparse.Namespace) -> int:
    from .geo.aoi import read_aoi
    from .geo.located import make_block

    _refuse_overwriting_the_input(args.aoi, args.output)
    outer, holes = read_aoi(args.aoi, args.part)
    try:
        block = make_block([list(p) for p in outer], args.heading, args.crs, [[list(p) for p in h] for h in holes])
    except PlanError as error:
        raise PlanError(f"{args.aoi}: {error.field}", error.value, error.rule) from None
    commands.apply(project, commands.locate_block(project, block))
    frame = block.frame
    try:
        fileformat.save(project, args.output)
    except OSError as error:
        raise PlanError("--output", str(args.output), f"cannot write: {error.strerror or error}") from None
    write_output(f"wrote {args.output}: block of {frame.area_km2:,.1f} km², {frame.length_m / 1000:,.1f} km along "
                 f"the heading {block.heading_deg:.1f}° × {frame.width_m / 1000:,.1f} km across, in {block.crs}")
    return 0


def _write_terrain(project: Project, args: argparse.Namespace) -> int:
    from .project.atomic import write_bytes_atomically
    from .project.terrain import project_dem, scenario_terrain
    from .terrain.dem import NODATA_OUT, ascii_grid_bytes, prj_text
    from .terrain.evaluate import OUTSIDE

    for output in [args.output] + ([args.mask] if args.mask else []):
        _refuse_overwriting_the_input(args.project, output)
        if output.suffix.lower() != ".asc":
            raise PlanError("--output" if output == args.output else "--mask", str(output),
                            "the grid's name must end in .asc (ESRI ASCII grid)")
    if args.mask is not None and os.path.abspath(args.mask) == os.path.abspath(args.output):
        raise PlanError("--mask", str(args.mask), "is the σz grid's file: give the mask another name")
    if project.block is None:
        raise PlanError("", str(args.project), f"{args.project}: the project has no located block: set one with "
                                               "planner-gui block PROJECT --aoi FILE -o OUT.json")
    dem = project_dem(project, args.project)
    if dem is None:
        raise PlanError("", str(args.project), f"{args.project}: the project has no terrain: add "
                                               '"terrain": {"path": "DEM.asc"} to project.block')
    if args.scenario > len(project.scenarios):
        raise PlanError("--scenario", args.scenario, f"the project has {len(project.scenarios)} scenarios")
    result = scenario_terrain(project, args.scenario - 1, dem)
    grids = [(args.output, ascii_grid_bytes(result.sigma_z_m, dem, NODATA_OUT, 3))]
    if args.mask is not None:
        mask = result.mask.astype(np.float32)
        mask[result.mask == OUTSIDE] = np.nan
        grids.append((args.mask, ascii_grid_bytes(mask, dem, NODATA_OUT, 0)))
    prj = prj_text(dem).encode("utf-8")
    for path, data in grids:
        try:
            write_bytes_atomically(path, data)
            write_bytes_atomically(path.with_suffix(".prj"), prj)
        except OSError as error:
            raise PlanError("--output", str(path), f"cannot write: {error.strerror or error}") from None
    for note in dem.notes:
        print(f"planner-gui: note: {note}", file=sys.stderr)
    f = result.figures
    write_output(f"wrote {', '.join(str(p) for p, _ in grids)}: {f.cells:,} cells of the block, mean σz "
                 f"{_metres(f.mean_sigma_z_m)} m, LE90 {_metres(f.le90_m)} m, {percent(f.share_within_requirement)} "
                 f"within the requirement, shadow {percent(f.share_shadow)}, layover {percent(f.share_layover)}, "
                 f"no stereo {percent(f.share_no_stereo)}")
    return 0


def check_work(project: Project, resolution: int) -> None:
    """Refuse more than `MAX_WORK_SAMPLES` (scenarios × resolution²) in one line."""
    work = len(project.scenarios) * resolution**2
    if work > MAX_WORK_SAMPLES:
        raise PlanError(
            "", None,
            f"{len(project.scenarios):,} scenarios × {resolution}² samples = {work:,}: more than this command "
            f"takes on ({MAX_WORK_SAMPLES:,}, e.g. 10,000 scenarios at --resolution 256): lower --resolution "
            "or split the project",
        )


def _refuse_overwriting_the_input(project: Path, output: Path) -> None:
    same = os.path.abspath(project) == os.path.abspath(output)
    if not same:
        try:
            same = os.path.samefile(project, output)
        except OSError:
            same = False  # the output does not exist yet
    if same:
        raise PlanError("--output", str(output), "is the project file itself: writing it would destroy the "
                                                 "project; give the workbook another name")


def _load(path: Path) -> Project:
    try:
        return fileformat.load(path)
    except PlanError as error:
        if error.field:
            raise PlanError(f"{path}: {error.field}", error.value, error.rule) from None
        raise PlanError("", None, f"{path}: {error.rule}") from None


def _number(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def scenario_json(project: Project, index: int, evaluation: Evaluation, dem: Any = None) -> dict[str, Any]:
    """One scenario's results under the SPEC's names (and a few more); ``terrain`` over ``dem`` when given."""
    scenario = project.scenarios[index]
    bid = scenario_bid(scenario, project.bid, project.block)
    block = block_result(scenario, evaluation, project.bid, project.block)
    result = {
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
            "stereo_share": block.stereo_share,
            "share_within_requirement": block.share_within_requirement,
            "located": block.located,
        },
        "warnings": list(block.warnings),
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
    if dem is not None:
        from .project.terrain import scenario_terrain

        result["terrain"] = scenario_terrain(project, index, dem).figures.to_json()
    return result


def evaluation_json(project: Project, evaluations: Iterable[Evaluation], resolution: int,
                    dem: Any = None) -> dict[str, Any]:
    """The ``evaluate --json`` object; ``evaluations`` is consumed one at a time (it may be a generator);
    each scenario gets ``terrain`` figures over ``dem`` (the project's DEM) when given."""
    return {
        "project": project.name,
        "resolution": resolution,
        "scenarios": [scenario_json(project, i, e, dem) for i, e in enumerate(evaluations)],
    }


def evaluation_table(project: Project, evaluations: Iterable[Evaluation]) -> str:
    """The evaluate command's table, one row a scenario (``evaluations`` consumed one at a time)."""
    headers = ("Scenario", "Mean σz", "Min", "Max", "LE90", "Stereo", "≤ req.", "Rel. cost",
               f"Total ({project.bid.currency})")
    rows = []
    notes = []
    for scenario, e in zip(project.scenarios, evaluations):
        total = scenario_bid(scenario, project.bid, project.block).total
        block = block_result(scenario, e, project.bid, project.block)
        rows.append((
            scenario.name,
            _metres(e.mean_sigma_z_m), _metres(e.min_sigma_z_m), _metres(e.max_sigma_z_m),
            _metres(e.le90_m),
            percent(block.stereo_share),
            percent(block.share_within_requirement),
            f"{e.relative_cost.total:.2f}",
            f"{total:,.0f}",
        ))
        for warning in block.warnings:
            notes.append(f"  ! {len(rows)}. {scenario.name}: {warning}")
        if e.no_geometry_points and not e.has_no_stereo_geometry:
            notes.append(f"  {len(rows)}. {scenario.name}: {e.no_geometry_points} points with no stereo geometry")
    lines = [f"{project.name}",
             "σz in metres, 1σ, over each scenario's stereo region; 'Stereo' is the share of the block with "
             "stereo and '≤ req.' the share of the block within the requirement", ""]
    lines += format_table(headers, rows)
    return "\n".join(lines + (["", "Warnings and notes:"] + notes if notes else []))


def _metres(value: float) -> str:
    return "—" if not math.isfinite(value) else f"{value:.1f}"
