"""The DEM as the evaluations take it, whatever its size (SPEC §19): held in memory when the window of it a
project needs is small enough to evaluate whole (`HELD_CELLS`), else a `DemFile` evaluated by windows
(`windows`).

Every consumer — the table's terrain figures, the Terrain tab's map, the workbook, the proposal, the lines'
low-confidence areas, ``evaluate``, the search — asks here, so a DEM too large to hold is evaluated the same
way everywhere: the figures over every cell of the block (`windows.FigureSums`), the map sampled to at most
`MAP_CELLS` cells (every k-th cell a side; the figures are not).
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass

import numpy as np

from ..core.plan_error import PlanError
from ..geo.layout import located_plan
from ..geo.located import LocatedBlock
from ..textformat import ordinal
from .dem import Bounds, Dem, DemTooLarge, read_dem
from .evaluate import OUTSIDE, Cancelled, Progress, TerrainFigures, TerrainResult, evaluate_terrain
from .overview import overview
from .windows import MAP_CELLS, ArraySink, evaluate_by_windows

HELD_CELLS = 4_000_000
"""The most cells of a DEM (or of its window under the block) held and evaluated whole; beyond, a `DemFile`
evaluated by windows.  A whole evaluation takes about 140 bytes a cell at its peak (10.9 M cells: 1.56 GB,
`benchmarks/terrain_size.py --commands evaluate`), a window of 1,024² about 300 MB: so SPEC §19's 1 GB holds."""


@dataclass(frozen=True)
class DemFile:
    """A DEM whose window under the block holds more cells than one read takes: read and evaluated by
    windows, never whole."""

    path: str
    notes: tuple[str, ...] = ()
    held: Dem | None = None
    """An ESRI ASCII grid (no index to read a window by) read once, whole: its windows are cut from it."""

    @property
    def windows_source(self) -> Dem | str:
        """What `windows.evaluate_by_windows` reads: the held grid, or the file."""
        return self.held if self.held is not None else self.path


DemSource = Dem | DemFile


def open_dem(path: str | os.PathLike[str], under: Bounds | None = None, max_cells: int | None = None) -> DemSource:
    """The DEM in ``path`` (its window holding ``under``) read, or a `DemFile` when that holds more than
    ``max_cells`` (`HELD_CELLS`).

    Raises
    ------
    PlanError
        As `read_dem` (missing, damaged, an ASCII grid too large to read whole …).
    """
    limit = HELD_CELLS if max_cells is None else max_cells
    if os.fspath(path).lower().endswith(".asc"):  # read whole whatever the window (`dem.MAX_DEM_CELLS` at most)
        dem = read_dem(path, under=under)
        return dem if dem.shape[0] * dem.shape[1] <= limit else DemFile(str(path), dem.notes, dem)
    try:
        return read_dem(path, limit, under)
    except DemTooLarge:
        return DemFile(str(path))


def terrain_result(scenario, block: LocatedBlock, dem: DemSource, run_in_m: float = 0.0,
                   progress: Progress | None = None, cancelled: Cancelled | None = None,
                   map_cells: int = MAP_CELLS, scheduler: str | None = None) -> TerrainResult:
    """σz and the masks of ``scenario`` over ``dem``: `evaluate_terrain` of a held DEM; of a `DemFile`, the
    windowed evaluation, its figures over every cell and its grids sampled to ``map_cells`` (``dem`` the
    sampled heights, ``variances`` those of the sampled cells; the pairs' lines are not kept).

    Raises
    ------
    PlanError, TerrainCancelled
        As `evaluate_terrain` / `windows.evaluate_by_windows`.
    """
    if isinstance(dem, Dem):
        return evaluate_terrain(scenario, block, dem, run_in_m, progress, cancelled)
    sink = ArraySink(factor=None, max_cells=map_cells)
    windowed = evaluate_by_windows(scenario, block, dem.windows_source, run_in_m, sink, progress, cancelled,
                                   scheduler)
    sampled = sink.dem(windowed.plan)
    note = () if (sink.factor or 1) <= 1 else (f"evaluated by windows; {sampled_words(sink.factor)}",)
    sampled = dataclasses.replace(sampled, notes=windowed.notes + note)
    cells = np.flatnonzero(sink.mask.ravel() != OUTSIDE)  # the order of `TerrainResult.variances`
    variances = {source: values.ravel()[cells] for source, values in sink.variances.items()}
    return TerrainResult(sampled, sink.sigma_z_m, sink.mask, variances, located_plan(scenario, block, run_in_m).lines,
                         windowed.figures, sampled=int(sink.factor or 1))


def sampled_words(factor: int) -> str:
    """What a map of every ``factor``-th cell is, in words (its notes, the Terrain tab's status)."""
    return f"the map shows every {ordinal(factor)} cell a side (the figures are over every cell)"


def terrain_figures(scenario, block: LocatedBlock, dem: DemSource, run_in_m: float = 0.0,
                    progress: Progress | None = None, cancelled: Cancelled | None = None,
                    scheduler: str | None = None) -> TerrainFigures:
    """The figures of ``scenario`` over ``dem`` (SPEC §12), by windows for a `DemFile` (no map kept)."""
    if isinstance(dem, Dem):
        return evaluate_terrain(scenario, block, dem, run_in_m, progress, cancelled).figures
    return evaluate_by_windows(scenario, block, dem.windows_source, run_in_m, None, progress, cancelled,
                               scheduler).figures


def dem_overview(dem: DemSource, factor: int, under: Bounds | None = None) -> Dem:
    """``dem`` averaged over ``factor`` × ``factor`` cells (`overview.overview`); of a `DemFile`, read so by
    GDAL under ``under`` (its own overviews where it has them), never whole at full resolution.

    Raises
    ------
    PlanError
        As `read_dem` (the overview too is more than one read takes: a larger ``factor`` is needed).
    """
    if isinstance(dem, Dem) or dem.held is not None:
        return overview(dem if isinstance(dem, Dem) else dem.held, factor)
    return read_dem(dem.path, under=under, factor=factor)


def cell_probe(dem: DemSource, block: LocatedBlock) -> Dem:
    """``dem`` itself, or of a `DemFile` a few cells of it at the block's centre: its grid and cell size."""
    if isinstance(dem, Dem) or dem.held is not None:
        return dem if isinstance(dem, Dem) else dem.held
    cx, cy = block.frame.polygon_en.centroid.coords[0]
    return read_dem(dem.path, under=(block.crs, np.array([cx]), np.array([cy])))


def reach(block: LocatedBlock, scenarios, run_in_m: float = 0.0, grow: float = 0.02) -> Bounds:
    """The ground the evaluations of ``scenarios`` at ``block`` read (the polygon, each line's swath and the
    ground between), grown by ``grow`` × its diagonal on every side, as a ring of planning-CRS points: the
    window of a `DemFile` an overview is read under."""
    from .windows import _extent, _ring

    frame = block.frame
    x0, y0, x1, y1 = frame.polygon_block.bounds
    for scenario in scenarios:
        try:
            lines = located_plan(scenario, block, run_in_m).lines
        except PlanError:
            continue
        e = _extent(frame, lines)
        x0, y0, x1, y1 = min(x0, e[0]), min(y0, e[1]), max(x1, e[2]), max(y1, e[3])
    pad = grow * math.hypot(x1 - x0, y1 - y0)
    return _ring(frame, block.crs, (x0 - pad, y0 - pad, x1 + pad, y1 + pad))
