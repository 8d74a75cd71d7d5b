"""Writing a scenario's σz over the project's DEM as a grid, with its mask (SPEC §12, §18): the command line's
``planner-gui terrain -o`` and the app's File ▸ Export σz Grid, one writer."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ..core.plan_error import PlanError
from ..terrain.dem import GRID_FORMATS
from ..terrain.evaluate import Cancelled, Progress
from ..terrain.window_grids import GridCanvas, prj_of
from ..terrain.windows import WindowedTerrain, evaluate_by_windows
from .atomic import write_files_atomically
from .outputs import refuse_protected
from .project import Project
from .terrain import terrain_path


@dataclass(frozen=True)
class WrittenGrids:
    """What `write_sigma_grids` wrote: the evaluation (its figures and DEM's reading notes) and the files."""

    result: WindowedTerrain
    notes: tuple[str, ...]
    paths: tuple[Path, ...]
    """The σz grid, then the mask when asked (an ASCII grid with its ``.prj`` beside it)."""


def check_grid_outputs(project: Project, output: Path, mask: Path | None, project_file: Path | None) -> None:
    """Refuse, before any work, names that are no grid format, a mask on the σz grid's own file, and any
    name that is the project, its DEM or a sidecar of either (`refuse_protected`)."""
    for target, field in [(output, "--output")] + ([(mask, "--mask")] if mask is not None else []):
        if target.suffix.lower() not in GRID_FORMATS:
            raise PlanError(field, str(target), "the grid's name must end in .asc (ESRI ASCII grid) or .tif "
                                                "(GeoTIFF)")
    if mask is not None and os.path.abspath(mask) == os.path.abspath(output):
        raise PlanError("--mask", str(mask), "is the σz grid's file: give the mask another name")
    for target, field in [(output, "--output")] + ([(mask, "--mask")] if mask is not None else []):
        refuse_protected((target, target.with_suffix(".prj")), project, project_file, field)


def write_sigma_grids(project: Project, index: int, output: Path, mask: Path | None = None,
                      project_file: Path | None = None, progress: Progress | None = None,
                      cancelled: Cancelled | None = None, scheduler: str | None = None) -> WrittenGrids:
    """Scenario ``index``'s (0-based) σz over the project's DEM to ``output`` (.asc or .tif), and its mask
    codes to ``mask`` when given, cropped to the block's cells (cells outside the block NODATA), an ASCII
    grid with its ``.prj``; all the files replaced, or none.

    By windows (SPEC §19): a window of the DEM in memory at a time, the grids written window by window
    (`terrain.window_grids.GridCanvas`), whatever the DEM's size; ``scheduler`` as `windows.run_windows`.

    Raises
    ------
    PlanError
        No located block, no terrain, a bad name (`check_grid_outputs`), a DEM that cannot be read, a file
        that cannot be written.
    TerrainCancelled
        ``cancelled`` returned True: nothing is written.
    """
    check_grid_outputs(project, output, mask, project_file)
    if project.block is None:
        raise PlanError("project.block", None, "the project has no located block: import an area of interest "
                                               "first")
    if not 0 <= index < len(project.scenarios):
        raise PlanError("--scenario", index + 1, f"the project has {len(project.scenarios)} scenarios")
    path = terrain_path(project, project_file)
    if path is None:
        raise PlanError("project.block", None, "the project has no terrain: set a DEM first")
    targets = [output] + ([mask] if mask is not None else [])
    sidecars = [t.with_suffix(".prj") for t in targets if t.suffix.lower() == ".asc"]
    with GridCanvas(Path(os.path.realpath(output)).parent) as canvas:
        result = evaluate_by_windows(project.scenarios[index], project.block, path, project.bid.run_in_m,
                                     sink=canvas, progress=progress, cancelled=cancelled, scheduler=scheduler)

        def write(temporaries: list[Path]) -> None:
            canvas.write(result, temporaries[0], temporaries[1] if mask is not None else None, output, mask)
            for temporary in temporaries[len(targets):]:
                temporary.write_text(prj_of(result), encoding="utf-8")

        try:  # the grids and their .prj as one set: all replaced, or none
            write_files_atomically(targets + sidecars, write)
        except OSError as error:
            raise PlanError("--output", str(output), f"cannot write: {error.strerror or error}") from None
    return WrittenGrids(result, result.notes, tuple(targets))
