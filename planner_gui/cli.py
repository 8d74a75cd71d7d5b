"""The commands (evaluate, export, reproduce, lines, block, check, optimise): no window, and Qt is never imported.

``planner-gui`` itself is :mod:`planner_gui.launcher`, which hands a command word to :func:`main` here and
opens the desktop app otherwise.
"""

from __future__ import annotations

import argparse
import dataclasses
import errno
import json
import math
import os
import sys
from pathlib import Path
from typing import Any, Iterable, Sequence

from .project import commands
from .project.bidding import block_result, scenario_bid
from .project.client_price import client_price
from .core.evaluation import DEFAULT_RESOLUTION, Evaluation, evaluate
from .core.geometry import combination_label
from .core.plan_error import PlanError
from .geo.safe_paths import one_line
# The commands' own modules are imported where a command needs them: `project.terrain`, `project.outputs` and
# the lines bring pyproj, shapely and the DEM's readers, which a project without a located block never needs
# (issue 24, item 14: most of a one-scenario `evaluate`'s start).
from .core.simulation import DEFAULT_TRIALS, MAX_TRIALS, MIN_TRIALS, SimulationCheck, check_by_simulation
from .project import fileformat
from .project.project import Project
from .textformat import format_table, percent, relative_cost_text

COMMANDS = ("evaluate", "export", "reproduce", "lines", "block", "terrain", "check", "optimise", "validate",
            "sorties")
LINE_FORMATS = (".geojson", ".kml", ".kmz", ".shp", ".csv", ".gpx")  # geo.formats.FORMATS, without loading it
MAX_RESOLUTION = 4096
MAX_WORK_SAMPLES = 10_000 * 256**2
"""The most work one command takes on: scenarios × resolution² (10,000 scenarios at the default 256)."""
EXIT_BAD_INPUT = 1
SCENARIO_HELP = "the scenario: its number in the project (from 1) or its name (default 1)"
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


def _trials(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--trials = {text!r}: must be a whole number") from None
    if not MIN_TRIALS <= value <= MAX_TRIALS:
        raise argparse.ArgumentTypeError(f"--trials = {value}: must be from {MIN_TRIALS:,} to {MAX_TRIALS:,}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="planner-gui", description="Stereo Radar Flight Planner (Graham 1975).")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    ev = commands.add_parser("evaluate", help="print each scenario's predicted σz and cost")
    ev.add_argument("project", type=Path, help="project file (.json)")
    ev.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ev.add_argument("--resolution", type=_resolution, default=DEFAULT_RESOLUTION,
                    help=f"samples per axis of each region (default {DEFAULT_RESOLUTION})")
    ex = commands.add_parser("export", help="write the Excel bid workbook (.xlsx) or the PDF proposal (.pdf)")
    ex.add_argument("project", type=Path, help="project file (.json)")
    ex.add_argument("-o", "--output", type=Path, required=True, help="workbook (.xlsx) or proposal (.pdf) to write")
    ex.add_argument("--resolution", type=_resolution, default=DEFAULT_RESOLUTION,
                    help=f"samples per axis of each region for the statistics and pictures (default "
                         f"{DEFAULT_RESOLUTION}); the grid tables hold at most 64 × 64")
    commands.add_parser("reproduce", help="print Table 2 and Figure 4 beside the paper's values")
    li = commands.add_parser("lines", help="write a scenario's flight lines over the located block")
    li.add_argument("project", type=Path, help="project file (.json) with a located block")
    li.add_argument("--scenario", default="1", metavar="K", help=SCENARIO_HELP)
    li.add_argument("-o", "--output", type=Path, required=True,
                    help="file to write; the format follows its extension: " + ", ".join(LINE_FORMATS))
    te = commands.add_parser("terrain", help="write a scenario's σz and mask codes over the project's DEM")
    te.add_argument("project", type=Path, help="project file (.json) with a located block and a terrain")
    te.add_argument("--scenario", default="1", metavar="K", help=SCENARIO_HELP)
    te.add_argument("-o", "--output", type=Path, required=True,
                    help="σz grid to write: .asc (with a .prj) or .tif (GeoTIFF, Deflate, tiled), on the DEM's "
                         "grid and CRS cropped to the block")
    te.add_argument("--mask", type=Path, default=None,
                    help="mask-code grid to write (.asc or .tif): 0 visible stereo, 1 shadow, 2 layover, 3 both, "
                         "4 no usable stereo pair")
    te.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="where the DEM's windows are evaluated (SPEC §19): 'threads' (Dask's threaded scheduler), "
                         "the address of a dask.distributed scheduler (tcp://HOST:8786; the DEM on a disk every "
                         "worker reads at the same path), or 'none' (one after another, without Dask); default "
                         "$PLANNER_GUI_SCHEDULER, else 'threads' when Dask is installed (pip install "
                         "'planner-gui[cluster]'), else 'none'")
    bl = commands.add_parser("block", help="set the project's block from an area-of-interest file")
    bl.add_argument("project", type=Path, help="project file (.json)")
    bl.add_argument("--aoi", type=Path, default=None,
                    help="area of interest: any vector GDAL reads (.gpkg, .shp or zipped .zip, .geojson/.json, "
                         ".topojson, .fgb, .kml, .kmz, .gml) (default: keep the project's block)")
    bl.add_argument("--layer", default=None, metavar="NAME", help="the layer, when the file holds several")
    bl.add_argument("--where", default=None, metavar="SQL",
                    help="the features whose attributes meet an OGR SQL condition, e.g. \"NAME = 'Lux'\"")
    bl.add_argument("--feature", default=None, metavar="NAME", help="the feature with this name")
    bl.add_argument("--dem", type=Path, default=None,
                    help="the located block's DEM (any raster GDAL reads: .tif, .hgt, .dt2, .img, .vrt; or .asc): "
                         "σz over the terrain; refused when it leaves part of the block uncovered (the app's "
                         "File ▸ Set Terrain)")
    bl.add_argument("--part", type=_positive, default=None, metavar="K",
                    help="which feature, 1-based, when the file (after --where) holds several")
    bl.add_argument("--polygon", type=_positive, default=None, metavar="N",
                    help="which polygon of a multi-part feature, 1-based")
    bl.add_argument("--hull", action="store_true",
                    help="a multi-part feature as one block: the convex hull of its polygons")
    bl.add_argument("--heading", type=float, default=None, metavar="DEG",
                    help="the lines' grid bearing, clockwise from grid north (default: the polygon's long axis)")
    bl.add_argument("--crs", default=None, help="the planning CRS (default: the UTM zone of the centroid)")
    bl.add_argument("-o", "--output", type=Path, required=True, help="project file to write (.json)")
    ch = commands.add_parser("check", help="check one scenario's σz by a Monte Carlo of the exact geometry")
    ch.add_argument("project", type=Path, help="project file (.json)")
    ch.add_argument("--scenario", default="1", metavar="K", help=SCENARIO_HELP)
    ch.add_argument("--trials", type=_trials, default=DEFAULT_TRIALS,
                    help=f"error draws per sample point (default {DEFAULT_TRIALS:,})")
    ch.add_argument("--json", action="store_true", help="print JSON instead of a table")
    add_optimise_parser(commands)
    add_validate_parser(commands)
    add_sorties_parser(commands)
    return parser


def _positive_metres(option: str) -> Any:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} = {text!r}: must be a number of metres") from None
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"{option} = {text}: must be a number of metres greater than 0")
        return value

    return parse


def _depression(text: str) -> float:
    try:
        value = float(text.strip().removesuffix("°"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--min-depression = {text!r}: must be an angle in degrees, e.g. 20") \
            from None
    if not (math.isfinite(value) and 0 <= value < 90):
        raise argparse.ArgumentTypeError(f"--min-depression = {text}: must be from 0 to less than 90°")
    return value


def _share(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--within = {text!r}: must be a share of the block, e.g. 0.95") from None
    if not (math.isfinite(value) and 0 < value <= 1):
        raise argparse.ArgumentTypeError(f"--within = {text}: must be a share of the block greater than 0 and "
                                         "at most 1 (0.95 for 95 %)")
    return value


def _whole(option: str, low: int, high: int) -> Any:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} = {text!r}: must be a whole number") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{option} = {value}: must be from {low} to {high}")
        return value

    return parse


def _mode_list(text: str) -> tuple[str, ...]:
    from .core.modes import REGISTRY

    keys = [m.key for m in REGISTRY]
    chosen = tuple(word.strip() for word in text.split(",") if word.strip())
    for word in chosen:
        if word not in keys:
            raise argparse.ArgumentTypeError(f"{word!r} is not a viewing mode: use a comma-separated "
                                             f"list of {', '.join(keys)}")
    if not chosen:
        raise argparse.ArgumentTypeError(f"name at least one viewing mode: {', '.join(keys)}")
    return chosen


def add_optimise_parser(commands: Any) -> None:
    """The ``optimise`` command's options (SPEC §13)."""
    op = commands.add_parser("optimise", help="find the cheapest plan that meets the requirement over the block")
    op.add_argument("project", type=Path, help="project file (.json)")
    op.add_argument("--scenario", default=None, metavar="K",
                    help="the base scenario, its number (from 1) or its name (default 1): its sensor, error budget, "
                         "terrain and requirement; a job (file version 3) searches every block from the "
                         "scenario flown on it")
    op.add_argument("--within", type=_share, default=1.0, metavar="P",
                    help="share of the block that must meet the requirement (default 1: everywhere)")
    op.add_argument("--require-sigma-z", type=_positive_metres("--require-sigma-z"), metavar="M",
                    help="the 1σ requirement in metres (default: the base scenario's)")
    op.add_argument("--modes", type=_mode_list, metavar="LIST",
                    help="comma-separated viewing modes to try (default: every mode)")
    op.add_argument("--altitude-min", type=_positive_metres("--altitude-min"), metavar="M",
                    help="lowest altitude (default: 3,000 m above the terrain)")
    op.add_argument("--altitude-max", type=_positive_metres("--altitude-max"), metavar="M",
                    help="highest altitude (default: the base scenario's)")
    op.add_argument("--altitude-step", type=_positive_metres("--altitude-step"), default=500.0, metavar="M",
                    help="altitude step (default 500 m)")
    op.add_argument("--max-coverage", type=_whole("--max-coverage", 2, 20), default=6, metavar="N",
                    help="largest coverage n tried (default 6)")
    op.add_argument("--min-depression", type=_depression, default=0.0, metavar="DEG",
                    help="lowest depression angle at the far edge of the swath, as the app's search dialog "
                         "(default 0°: no limit)")
    op.add_argument("--json", action="store_true", help="print JSON instead of text")
    op.add_argument("--block", metavar="NAME", default=None,
                    help="search for this block of the job (file version 3) only, from the scenario flown on it "
                         "(without it a job's every block is searched and the job priced from its sorties)")
    op.add_argument("-o", "--output", type=Path, metavar="OUT.json",
                    help="write the project with the best and the Pareto plans appended as scenarios")


# The search's bounds as the command line names them (for its one-line messages).
OPTION_OF_BOUND = {
    "altitude_min_m": "--altitude-min", "altitude_max_m": "--altitude-max", "altitude_step_m": "--altitude-step",
    "max_coverage": "--max-coverage", "within": "--within", "required_sigma_z_m": "--require-sigma-z",
    "modes": "--modes",
}


class OutputError(Exception):
    """Standard output cannot take the command's output (closed, full disk, ...)."""


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command (``evaluate``, ``export``, ``reproduce``, ``optimise``) and return the exit status.

    Bad input gives one line on stderr and status 1; a usage error one line and status 2.
    """
    args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    try:
        return _run_command(args)
    except PlanError as error:
        print(f"planner-gui: {one_line(error.message)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # planner-gui evaluate … | head
        _silence_stdout()
        return 0
    except OutputError as error:
        _silence_stdout()
        print(f"planner-gui: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError:
        # Only the options the command has (optimise has no --resolution).
        advice = ("a smaller --resolution or split the project into smaller files" if hasattr(args, "resolution")
                  else "a smaller project (a smaller block or DEM, a narrower search)")
        print(f"planner-gui: {args.command}: out of memory: use {advice}", file=sys.stderr)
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
    if args.command == "optimise":
        return _optimise(args)
    if args.command == "validate":
        return _validate(args)
    if args.command == "export":
        _refuse_overwriting_the_input(args.project, args.output)
    images: list = []  # evaluate: the file's images scenarios (SPEC §20), with their places
    if args.command == "evaluate":
        project, images = _load_with_images(args.project)
    else:
        project = _load(args.project)
    if args.command in ("export", "block"):
        refuse_protected([args.output], project, args.project)
    if args.command == "lines":
        return _write_lines(project, args)
    if args.command == "block":
        return _set_block(project, args)
    if args.command == "check":
        scenario = project.scenarios[pick_scenario(project, args.scenario)]
        result = check_by_simulation(scenario, args.trials)
        write_output(json.dumps(check_json(result), indent=2, allow_nan=False) if args.json else check_table(result))
        return 0
    if args.command == "terrain":
        return _write_terrain(project, args)
    if args.command == "sorties":
        return _sorties(project, args)
    check_work(project, args.resolution)
    if args.command == "evaluate":
        # One scenario at a time: each Evaluation (its grids) is dropped once its figures are taken.
        evaluations = (evaluate(s, args.resolution, project.bid.block) for s in project.scenarios)
        dem = None
        if project.block is not None:  # a DEM needs a located block: without one, no terrain module is loaded
            from .project.terrain import project_dem

            dem = project_dem(project, args.project)
        for note in dem.notes if dem is not None else ():
            print(f"planner-gui: note: {note}", file=sys.stderr)
        if args.json:
            result = evaluation_json(project, evaluations, args.resolution, dem, args.project)
            if images:
                result["scenarios"] = _with_images_json(result["scenarios"], images, project)
            write_output(json.dumps(result, indent=2, allow_nan=False))
        else:
            flown = evaluation_table(project, evaluations, dem) if project.scenarios or not images else project.name
            write_output(flown + _images_table(images))
        return 0
    suffix = args.output.suffix.lower()
    if suffix not in (".xlsx", ".pdf"):
        raise PlanError("--output", str(args.output), "the bid's name must end in .xlsx (the workbook) or .pdf "
                                                      "(the proposal)")
    if suffix == ".pdf":
        from .export.pdf import export_proposal as export
    else:
        from .export.excel import export_workbook as export
    from .project.terrain import project_dem

    dem = project_dem(project, args.project)  # before writing: a DEM it cannot read is its own one-line error
    try:
        # A job's blocks' DEMs are relative to the project file: the bid states each block over its own.
        export(project, args.output, resolution=args.resolution, dem=dem, project_file=args.project)
    except OSError as error:
        raise PlanError("--output", str(args.output), f"cannot write: {error.strerror or error}") from None
    write_output(f"wrote {args.output}")
    return 0


def refuse_protected(outputs: Sequence[Path], project: Project, project_file: Path) -> None:
    """`project.outputs.refuse_protected`, imported when a command writes a file."""
    from .project.outputs import refuse_protected as refuse

    refuse(outputs, project, project_file)


def rebase_terrain(project: Project, origin: Path | None, output: Path) -> Project:
    """`project.terrain.rebase_terrain`, imported when a command writes a project."""
    from .project.terrain import rebase_terrain as rebase

    return rebase(project, origin, output)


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
    from .project.flight_lines import write_flight_lines

    index = pick_scenario(project, args.scenario)
    plan, written = write_flight_lines(project, index, args.output, args.project)
    write_output(f"wrote {plan.line_count} lines ({plan.line_km:,.1f} line-km) of scenario {index + 1} to "
                 + ", ".join(str(path) for path in written))
    return 0


def _set_block(project: Project, args: argparse.Namespace) -> int:
    from .geo.aoi import read_aoi
    from .geo.located import make_block

    from .project.terrain import check_dem_covers, dem_under_block, rebase_terrain, with_dem

    if args.aoi is None and args.dem is None:
        raise PlanError("--aoi", None, "give --aoi (the block), --dem (its terrain) or both")
    if args.aoi is not None:
        _refuse_overwriting_the_input(args.aoi, args.output)
        outer, holes = read_aoi(args.aoi, args.part, layer=args.layer, where=args.where, feature=args.feature,
                                polygon=args.polygon, hull=args.hull)
        try:
            block = make_block([list(p) for p in outer], args.heading, args.crs,
                               [[list(p) for p in h] for h in holes])
        except PlanError as error:
            raise PlanError(f"{args.aoi}: {error.field}", error.value, error.rule) from None
        commands.apply(project, commands.locate_block(project, block))
    if project.block is None:
        raise PlanError("--dem", str(args.dem), "a DEM needs a located block: give --aoi too")
    written = rebase_terrain(project, args.project, args.output)
    if args.dem is not None:
        _refuse_overwriting_the_input(args.dem, args.output)
        check_dem_covers(dem_under_block(args.dem, written.block), written.block)
        written = dataclasses.replace(written, block=with_dem(written, args.dem, args.output))
    block = written.block
    frame = block.frame
    try:
        fileformat.save(written, args.output)
    except OSError as error:
        raise PlanError("--output", str(args.output), f"cannot write: {error.strerror or error}") from None
    terrain = f"; terrain {block.extra['terrain']['path']}" if "terrain" in block.extra else ""
    write_output(f"wrote {args.output}: block of {frame.area_km2:,.1f} km², {frame.length_m / 1000:,.1f} km along "
                 f"the heading {block.heading_deg:.1f}° × {frame.width_m / 1000:,.1f} km across, in {block.crs}"
                 + terrain)
    return 0


def _optimise(args: argparse.Namespace) -> int:
    from .search.optimiser import SearchBounds, result_json, search

    if args.output is not None and args.output.suffix.lower() != ".json":
        raise PlanError("--output", str(args.output), "the project file's name must end in .json")
    project = searched = _load(args.project)
    _refuse_searching_images(project, args)
    bounds = SearchBounds(modes=args.modes, altitude_min_m=args.altitude_min, altitude_max_m=args.altitude_max,
                          altitude_step_m=args.altitude_step, max_coverage=args.max_coverage, within=args.within,
                          required_sigma_z_m=args.require_sigma_z, min_depression_deg=args.min_depression)
    if args.block is None and project.job is not None and project.job.blocks:
        return _optimise_job(project, bounds, args)
    if args.block is not None:  # one block of the job: located as the project's block, its scenario the base
        from .project.job import block_as_project
        from .search.job import check_ceiling

        searched, index = block_as_project(project, args.block)
        check_ceiling(project, bounds)
        args.scenario = index + 1
    if not project.scenarios:
        raise PlanError("", None, f"{args.project}: the project has no scenario to start the search from")
    index = pick_scenario(searched, args.scenario or "1")
    if args.output is not None:
        refuse_protected([args.output], project, args.project)
    try:
        result = search(searched.scenarios[index], searched.bid, bounds, block=searched.block)
    except PlanError as error:
        option = OPTION_OF_BOUND.get(error.field)
        if option is None:
            raise
        raise PlanError(option, error.value, error.rule) from None
    from .project.terrain import project_dem

    # The whole grid: the search tries plans whose swaths reach beyond the project's scenarios'.
    dem = project_dem(searched, args.project, whole=True)
    if dem is not None:  # SPEC §13: with terrain the plans are re-checked and re-ranked over the DEM
        from .search.terrain import over_terrain

        result = over_terrain(result, searched.block, dem, searched.bid.run_in_m)
    written = args.output is not None and _write_optimised(project, result, args.output, args.project)
    if args.json:
        write_output(json.dumps(result_json(result), indent=2, allow_nan=False))
    else:
        write_output(optimise_text(project, result))
    # -o asked for a file: none written (no plan meets the requirement) is a failure, exit 1.
    return EXIT_BAD_INPUT if args.output is not None and not written else 0


def _optimise_job(project: Project, bounds: Any, args: argparse.Namespace) -> int:
    """``optimise`` over a job (SPEC §17): every block searched, the plans that make the job's bid lowest."""
    from .search.job import job_search_json, job_search_text, search_job

    if args.scenario is not None:
        raise PlanError("--scenario", args.scenario, "a job's blocks each start from the scenario flown on it: "
                                                     "leave --scenario out, or search one block with --block NAME")
    if args.output is not None:
        refuse_protected([args.output], project, args.project)
    try:
        found = search_job(project, bounds, args.project)
    except PlanError as error:
        option = OPTION_OF_BOUND.get(error.field)
        if option is None:
            raise
        raise PlanError(option, error.value, error.rule) from None
    written = False
    if args.output is not None:
        if found.project is None:
            print(f"planner-gui: no job plan: {one_line(str(args.output))} not written", file=sys.stderr)
        else:
            try:
                fileformat.save(rebase_terrain(found.project, args.project, args.output), args.output)
            except OSError as error:
                raise PlanError("--output", str(args.output), f"cannot write: {error.strerror or error}") from None
            written = True
    if args.json:
        write_output(json.dumps(job_search_json(found), indent=2, allow_nan=False))
    else:
        write_output(job_search_text(project, found))
    return EXIT_BAD_INPUT if args.output is not None and not written else 0


def _write_optimised(project: Project, result: Any, output: Path, project_file: Path) -> bool:
    """The project with the best and the Pareto plans appended as scenarios, written atomically (its DEM's
    path made relative to ``output``); False, with one line on stderr, when no plan meets the requirement."""
    if result.best is None:
        print(f"planner-gui: no plan meets the requirement: {one_line(str(output))} not written", file=sys.stderr)
        return False
    added = [result.best.scenario.with_changes(name=f"Cheapest: {result.best.scenario.name}")]
    for number, plan in enumerate(result.pareto, start=1):
        if plan is result.best:
            continue
        added.append(plan.scenario.with_changes(name=f"Pareto {number}: {plan.scenario.name}"))
    out = dataclasses.replace(project, scenarios=list(project.scenarios) + added)
    try:
        fileformat.save(rebase_terrain(out, project_file, output), output)
    except OSError as error:
        raise PlanError("--output", str(output), f"cannot write: {error.strerror or error}") from None
    return True


def optimise_text(project: Project, result: Any) -> str:
    """The optimise command's report: the best plan, what binds it, and the Pareto front."""
    currency = project.bid.currency
    lines = [f"{project.name}",
             f"{result.candidates:,} candidate plans in {result.seconds:.1f} s; a plan must meet σz ≤ "
             f"{result.required_sigma_z_m:,.1f} m over {percent(result.within)} of the block", ""]
    if getattr(result, "checked", 0) or getattr(result, "screened", 0):  # over the DEM (SPEC §19)
        lines.insert(-1, (f"over the DEM: {result.screened:,} plans screened on its 1/{result.overview_factor} "
                          "overview, " if result.screened else "over the DEM: ")
                     + f"{result.checked:,} checked at full resolution")
    if result.best is None:
        lines.append(f"No plan: {result.reason}")
        return "\n".join(lines)
    best = result.best
    where = "the block" if best.terrain is None else "the DEM"
    lines += [f"Cheapest: {best.scenario.name}",
              f"  bid total {best.bid_total:,.0f} {currency}, {best.lines} lines, mean σz {best.mean_sigma_z_m:.1f} m "
              f"over {where}, {percent(best.block_share_within_requirement)} of the block within the requirement"
              + ("" if best.terrain is None else f", LE90 {best.terrain.le90_m:.1f} m"),
              f"  what stops it from being cheaper: {result.binding_words}", "",
              f"Pareto front (money against mean σz over {where}):"]
    rows = [(p.scenario.name, f"{p.bid_total:,.0f}", str(p.lines), f"{p.mean_sigma_z_m:.1f}") for p in result.pareto]
    lines += format_table(("Plan", f"Bid total ({currency})", "Lines", "Mean σz (m)"), rows)
    return "\n".join(lines)


def _write_terrain(project: Project, args: argparse.Namespace) -> int:
    from .project.sigma_grids import check_grid_outputs, write_sigma_grids
    from .project.terrain import terrain_path
    from .terrain.windows import default_scheduler

    for output in [args.output] + ([args.mask] if args.mask else []):
        _refuse_overwriting_the_input(args.project, output)
    check_grid_outputs(project, args.output, args.mask, args.project)
    if project.block is None:
        raise PlanError("", str(args.project), f"{args.project}: the project has no located block: set one with "
                                               "planner-gui block PROJECT --aoi FILE -o OUT.json")
    index = pick_scenario(project, args.scenario)
    if terrain_path(project, args.project) is None:
        raise PlanError("", str(args.project), f"{args.project}: the project has no terrain: add "
                                               '"terrain": {"path": "DEM.asc"} to project.block')
    written = write_sigma_grids(project, index, args.output, args.mask, args.project,
                                scheduler=args.scheduler or default_scheduler())
    result, targets = written.result, written.paths
    for note in result.notes:
        print(f"planner-gui: note: {note}", file=sys.stderr)
    f = result.figures
    write_output(f"wrote {', '.join(str(p) for p in targets)}: {f.cells:,} cells of the block, mean σz "
                 f"{_metres(f.mean_sigma_z_m)} m, RMSEz {_metres(f.rmse_z_m)} m, LE90 {_metres(f.le90_m)} m, "
                 f"{percent(f.share_within_requirement)} "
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


def pick_scenario(project: Project, key: str) -> int:
    """The index (0-based) of the scenario ``--scenario`` names: a number from 1, or a name (one that two
    scenarios share is refused, naming both rows)."""
    count = len(project.scenarios)
    key = str(key)
    if key.strip().isdigit():
        number = int(key)
        if 1 <= number <= count:
            return number - 1
        raise PlanError("--scenario", number, f"must be from 1 to {count} (the project's scenarios) or a scenario's "
                                           "name")
    rows = [i for i, scenario in enumerate(project.scenarios) if scenario.name == key]
    if len(rows) > 1:
        listed = ", ".join(str(i + 1) for i in rows)
        raise PlanError("--scenario", key, f"names {len(rows)} scenarios (rows {listed}): give the number of "
                                           "the one meant")
    if rows:
        return rows[0]
    raise PlanError("--scenario", key, f"names no scenario: give a number from 1 to {count} or a scenario's name")


def check_json(result: SimulationCheck) -> dict[str, Any]:
    """The ``check --json`` object (SPEC §15) and a few more keys."""
    return {
        "scenario": result.scenario,
        "trials": result.trials,
        "seed": result.seed,
        "differing_points": len(result.differing),
        "summary": result.summary_words(),
        "points": [
            {
                "ground_range_m": p.ground_range_m,
                **({} if p.cross_range_m is None else {"cross_range_m": p.cross_range_m}),
                "paper_sigma_z_m": _number(p.paper_sigma_z_m),
                "rigorous_sigma_z_m": _number(p.rigorous_sigma_z_m),
                "monte_carlo_sigma_z_m": _number(p.monte_carlo_sigma_z_m),
                "monte_carlo_standard_error_m": _number(p.monte_carlo_standard_error_m),
                "monte_carlo_bias_m": _number(p.monte_carlo_bias_m),
                "paper_relative_difference": _number(p.paper_relative_difference),
                "rigorous_relative_difference": _number(p.rigorous_relative_difference),
                "judged": p.combination,
                "failed_trials": p.failed_trials,
                "differs": p.differs,
            }
            for p in result.points
        ],
    }


def check_table(result: SimulationCheck) -> str:
    """The check command's table, one row a sample point."""
    judged = result.points[0].combination if result.points else "rigorous"
    headers = ("G (km)", "Paper σz", "Rigorous σz", "Simulated σz", "± s.e.", "Sim./pap.", "Sim./rig.", "Failed",
               f"Note ({judged})")
    rows = []
    for p in result.points:
        difference = p.rigorous_relative_difference
        paper = p.paper_relative_difference
        where = f"{p.ground_range_m / 1000:.2f}" + ("" if p.cross_range_m is None else f" × {p.cross_range_m / 1000:.2f}")
        rows.append((
            where, _metres(p.paper_sigma_z_m), _metres(p.rigorous_sigma_z_m), _metres(p.monte_carlo_sigma_z_m),
            _metres(p.monte_carlo_standard_error_m),
            "—" if not math.isfinite(paper) else f"{paper:+.1%}",
            "—" if not math.isfinite(difference) else f"{difference:+.1%}",
            str(p.failed_trials), "differs" if p.differs else "",
        ))
    lines = [f"{result.scenario}: Monte Carlo check, {result.trials:,} trials a point (seed {result.seed})",
             "σz in metres, 1σ; simulated: every image's errors drawn, the exact circles of all images solved", ""]
    lines += format_table(headers, rows)
    return "\n".join(lines + ["", result.summary_words()])


def _refuse_overwriting_the_input(project: Path, output: Path) -> None:
    from .project.outputs import same_file

    if same_file(project, output):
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
        "requirement_source": scenario.requirement_source,
        "relative_cost": evaluation.relative_cost.total,
        "relative_cost_collection": evaluation.relative_cost.collection,
        "relative_cost_reduction": evaluation.relative_cost.reduction,
        "contributions_m": {k: _number(v) for k, v in evaluation.mean_contributions_m.items()},
        "le90_m": _number(evaluation.le90_m),
        "le95_m": _number(evaluation.le95_m),
        "combination": str(evaluation.combination),
        "combination_label": combination_label(scenario),
        "rigorous": _rigorous_json(evaluation),
        "paper": _combination_json(evaluation, evaluation.paper),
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
            "items": [{"key": item.key, "label": item.label, "quantity": _number(item.quantity),
                       "unit": item.unit, "rate": _number(item.rate), "amount": _number(item.amount)}
                      for item in bid.items],
            "subtotal": _number(bid.subtotal),
            "contingency": _number(bid.contingency),
            "total": _number(bid.total),
            "margin_pct": project.bid.margin_pct,
            "price": _number(bid.price),
            "tax_pct": project.bid.tax_pct,
            "tax": _number(bid.tax),
            "grand_total": _number(bid.grand_total),
            "client": client_price(bid, project.bid).to_json(),  # SPEC §21: what the proposal prints
        },
    }
    if dem is not None:
        figures = _terrain_figures_or_warning(project, index, dem)
        result["terrain"] = None if figures is None else figures.to_json()
    return result


def _terrain_figures_or_warning(project: Project, index: int, dem: Any):
    """Scenario ``index``'s figures over ``dem``, or None with a warning on stderr naming the scenario and why
    (SPEC §18: one scenario whose swaths leave the DEM does not void the others)."""
    from .project.terrain import scenario_terrain

    try:
        return scenario_terrain(project, index, dem).figures
    except PlanError as error:
        name = project.scenarios[index].name
        print(f"planner-gui: warning: scenario {index + 1}{f' ({name})' if name else ''} has no terrain figures: "
              f"{error.message}", file=sys.stderr)
        return None


def _rigorous_json(evaluation: Evaluation) -> dict[str, Any] | None:
    """The rigorous combination's region figures (SPEC §15); right angle: Eq. 11's (it has no other)."""
    return _combination_json(evaluation, evaluation.rigorous)


def _combination_json(evaluation: Evaluation, figures) -> dict[str, Any]:
    """One combination's region figures, the same keys for ``rigorous`` and ``paper`` (SPEC §16); right
    angle has one (Eq. 11), given under both."""
    if figures is None:
        return {"mean_sigma_z_m": _number(evaluation.mean_sigma_z_m), "le90_m": _number(evaluation.le90_m),
                "share_within_requirement": evaluation.share_within_requirement,
                "contributions_m": {k: _number(v) for k, v in evaluation.mean_contributions_m.items()}}
    return {
        "mean_sigma_z_m": _number(figures.mean_sigma_z_m),
        "le90_m": _number(figures.le90_m),
        "share_within_requirement": figures.share_within_requirement,
        "contributions_m": {k: _number(v) for k, v in figures.mean_contributions_m.items()},
    }


def evaluation_json(project: Project, evaluations: Iterable[Evaluation], resolution: int,
                    dem: Any = None, project_file: Path | None = None) -> dict[str, Any]:
    """The ``evaluate --json`` object; ``evaluations`` is consumed one at a time (it may be a generator);
    each scenario gets ``terrain`` figures over ``dem`` (the project's DEM) when given; each block of the job
    its figures, over its own DEM when it names one (relative to ``project_file``)."""
    def job_json(project: Project, project_file: Path | None, resolution: int) -> dict[str, Any] | None:
        if project.job is None or not project.job.blocks:  # no job: its modules (the DEM's too) stay unloaded
            return None
        from .project.sortie_files import job_json as sorties_json

        return sorties_json(project, project_file, resolution)

    return {
        "project": project.name,
        "resolution": resolution,
        "scenarios": [scenario_json(project, i, e, dem) for i, e in enumerate(evaluations)],
        "job": job_json(project, project_file, resolution),
    }


def evaluation_table(project: Project, evaluations: Iterable[Evaluation], dem: Any = None) -> str:
    """The evaluate command's table, one row a scenario (``evaluations`` consumed one at a time); with
    ``dem`` (the project's DEM) a second table of the figures over the terrain."""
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
            relative_cost_text(e.relative_cost.total),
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
    if dem is not None and project.block is not None:
        lines += ["", *terrain_table(project, dem)]
    return "\n".join(lines + (["", "Warnings and notes:"] + notes if notes else []))


def terrain_table(project: Project, dem: Any) -> list[str]:
    """The figures of every scenario over the project's DEM (SPEC §12), as `evaluate --json`'s ``terrain``."""
    rows, cells = [], 0
    for index, scenario in enumerate(project.scenarios):
        f = _terrain_figures_or_warning(project, index, dem)
        if f is None:
            rows.append((scenario.name, "—", "—", "—", "—", "—", "—", "—"))
            continue
        cells = f.cells
        rows.append((scenario.name, _metres(f.mean_sigma_z_m), _metres(f.rmse_z_m), _metres(f.le90_m),
                     percent(f.share_within_requirement), percent(f.share_shadow), percent(f.share_layover),
                     percent(f.share_no_stereo)))
    name = Path(dem.path).name if dem.path else "the DEM"
    return [f"Over the terrain ({name}, {cells:,} cells in the block, each weighted by the ground it covers): "
            "σz from the lines' heights above each cell; RMSEz, the accuracy statement's; shadow, layover and "
            "no stereo fail the requirement",
            "", *format_table(("Scenario", "Mean σz", "RMSEz", "LE90", "≤ req.", "Shadow", "Layover", "No stereo"),
                              rows)]


def _metres(value: float) -> str:
    return "—" if not math.isfinite(value) else f"{value:.1f}"


# -- images scenarios (SPEC §20) and `validate`: kept together here, apart from the flown scenarios' code ------

def _load_with_images(path: Path) -> tuple[Project, list]:
    """As `_load`, the file's images scenarios taken out with their places (`project.images`)."""
    from .project.images import load_with_images

    try:
        return load_with_images(path)
    except PlanError as error:
        if error.field:
            raise PlanError(f"{path}: {error.field}", error.value, error.rule) from None
        raise PlanError("", None, f"{path}: {error.rule}") from None


def _refuse_searching_images(project: Project, args: argparse.Namespace) -> None:
    """`optimise` searches flown lines: an images scenario (SPEC §20) states its images, so there is nothing to
    search; one line says so when ``--scenario`` names one or the project has no other."""
    names = {entry.name for entry in project.images}
    if str(args.scenario) in names and not any(s.name == str(args.scenario) for s in project.scenarios):
        raise PlanError("--scenario", args.scenario, "is an images scenario: its images are given, there are no "
                                                     "flight lines to search (evaluate it with planner-gui evaluate)")
    if project.images and not project.scenarios:
        raise PlanError("", None, f"{args.project}: the project has only images scenarios: their images are given, "
                                  "there are no flight lines to search (evaluate them with planner-gui evaluate)")


def _with_images_json(entries: list[dict[str, Any]], images: list, project: Project) -> list[dict[str, Any]]:
    """The ``evaluate --json`` entries with each images scenario's: σz at the centre and over the block."""
    from .core.image_scenario import point_result
    from .core.images_block import block_figures
    from .project.images import block_area_km2, block_offsets, merge_in_place

    east, north = block_offsets(project)
    results = []
    for index, scenario in images:
        result = point_result(scenario, block_area_km2(project))
        result["block"] = {k: (_number(v) if isinstance(v, float) else v)
                           for k, v in block_figures(scenario, east, north).items()}
        results.append((index, result))
    return merge_in_place(entries, results)


def _images_table(images: list) -> str:
    """The images scenarios' σz at the block's centre, under the flown scenarios' table ('' for none)."""
    if not images:
        return ""
    from .core.image_scenario import point_result

    rows = []
    for index, scenario in images:
        result = point_result(scenario)
        sigma = result["point_sigma_z_m"]
        angles = ", ".join(f"{p['azimuth_difference_deg']:.0f}°/{p['intersection_angle_deg']:.1f}°"
                           for p in result["pairs"])
        rows.append((f"{index + 1}. {scenario.name}", _metres(math.nan if sigma is None else sigma),
                     _metres(scenario.required_sigma_z_m), "yes" if result["meets_requirement"] else "no",
                     str(len(scenario.images)), angles))
    return "\n".join(["", "Images scenarios: σz at the block's centre (least squares of all the images, matching "
                          "error included); pairs as look-azimuth difference / intersection angle", "",
                       *format_table(("Scenario", "σz", "Required", "Meets", "Images", "Pairs"), rows)])


def add_validate_parser(commands: Any) -> None:
    va = commands.add_parser("validate", help="print the planner's predictions beside published radargrammetric "
                                              "accuracies")
    va.add_argument("--json", action="store_true", help="print JSON instead of a table")


def _validate(args: argparse.Namespace) -> int:
    from .core.validation import validation_rows

    rows = validation_rows()
    if args.json:
        write_output(json.dumps({"rows": [dataclasses.asdict(row) for row in rows]}, indent=2, allow_nan=False))
        return 0
    table = [(row.case, row.published, _predicted_text(row), "yes" if row.within else "NO", row.kind)
             for row in rows]
    lines = ["Predictions beside published radargrammetric accuracies (σz, 1σ, unless the row says otherwise)", ""]
    lines += format_table(("Case", "Published", "Predicted", "Agrees", "Check"), table)
    lines += ["", "Geometry, source and what each row tests:"]
    for number, row in enumerate(rows, 1):
        lines += [f"  {number}. {row.case}: {row.geometry}.", f"     Source: {row.source}.",
                  f"     Agrees when {row.band}; {row.note}."]
    write_output("\n".join(lines))
    return 0


def _predicted_text(row: Any) -> str:
    if row.predicted_low_m == row.predicted_high_m:
        return f"{row.predicted_m:.1f} m"
    return f"{row.predicted_low_m:.1f}–{row.predicted_high_m:.1f} m (default {row.predicted_m:.1f} m)"


def add_sorties_parser(commands: Any) -> None:
    """``planner-gui sorties PROJECT [--json] [-o OUT]`` (SPEC §17)."""
    so = commands.add_parser("sorties", help="print the job's sorties and days, or write them (.csv, .geojson, "
                                             ".kml, .gpx)")
    so.add_argument("project", type=Path, help="project file (.json) with a job flown from a base (version 3)")
    so.add_argument("--json", action="store_true", help="print JSON instead of a table")
    so.add_argument("-o", "--output", type=Path, default=None,
                    help="file to write; the format follows its extension: .csv, .geojson, .kml, .gpx")


def _sorties(project: Project, args: argparse.Namespace) -> int:
    from .geo.sortie_formats import sorties_summary
    from .project.bidding import job_sorties
    from .project.sortie_files import sorties_table, write_sorties

    if args.output is not None:
        refuse_protected([args.output], project, args.project)
        plan = write_sorties(project, args.output)
        if not args.json:
            write_output(f"wrote {len(plan.sorties)} sorties ({len(plan.lines)} lines) to {args.output}")
    else:
        plan = job_sorties(project)
    if args.json:
        write_output(json.dumps(sorties_summary(plan), indent=2, allow_nan=False))
    elif args.output is None:
        write_output(sorties_table(plan))
    return 0
