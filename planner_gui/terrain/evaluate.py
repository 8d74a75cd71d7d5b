"""σz at every DEM cell of the block from the plan's real lines, with shadow and layover masked (SPEC §12, §16).

The public entry points (`evaluate_terrain`, `TerrainResult`, `TerrainFigures`, the mask codes) live here;
the work is done by three modules:

- `terrain.grid`: the block's DEM cells and their block coordinates (x across, y along); the block-aligned
  grid the visibility is found on (the DEM resampled bilinearly in the planning CRS at its own spacing);
- `terrain.visibility`: each line's shadow and two-pass layover along its range profiles (ISCE3's rule),
  looked up at each cell's nearest grid node;
- `terrain.images`: each cell's visible images handed to the one σz model (`core.images`): every visible
  image of set A combined by the scenario's combination; right angle: the nearest visible line of each
  set, Eq. 11 with the cell's h.  A flat DEM at ``terrain_m`` gives the flat block model at every cell.

Mask codes: 0 visible stereo, 1 shadow, 2 layover, 3 both, 4 no usable stereo pair for another reason
(outside the swaths, convergence < 1°, no height in the DEM, a line less than 10 m above the cell).  A cell
is masked 1–3 only where the images it has would give stereo but the visible ones do not; the code is
the shadow/layover bits of its hidden images.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..core.elevation_error import total_variance
from ..core.evaluation import error_budget
from ..core.modes import ParallelMode, viewing_mode
from ..core.plan import FlightLine
from ..core.plan_error import PlanError
from ..core.standards import linear_error_of_region, rmse_z
from ..geo.layout import located_plan
from ..geo.located import LocatedBlock
from .dem import Dem
from .grid import (MAX_GRID_NODES, BlockGrid, Window, block_cells, block_grid, cell_areas, inside_polygon,
                   line_reaches)
from .images import IMAGE_CHUNK, MIN_HEIGHT_ABOVE_M, crossing_images, parallel_images
from .threads import WORKERS, Cancelled, Progress, in_parallel
from .visibility import LineCodes

__all__ = ["VISIBLE", "SHADOW", "LAYOVER", "SHADOW_AND_LAYOVER", "NO_STEREO", "OUTSIDE", "MASK_WORDS",
           "MAX_GRID_NODES", "MIN_HEIGHT_ABOVE_M", "CHUNK_CELLS", "IMAGE_CHUNK", "SOURCES", "WORKERS",
           "Progress", "Cancelled", "TerrainCancelled", "TerrainFigures", "TerrainResult", "evaluate_terrain"]

VISIBLE, SHADOW, LAYOVER, SHADOW_AND_LAYOVER, NO_STEREO = 0, 1, 2, 3, 4
OUTSIDE = 255
"""Mask value of DEM cells outside the block."""
MASK_WORDS = {VISIBLE: "visible stereo", SHADOW: "shadow", LAYOVER: "layover", SHADOW_AND_LAYOVER:
              "shadow and layover", NO_STEREO: "no usable stereo pair (outside the swaths, convergence < 1°, "
              "no height, or a line under 10 m above the ground)"}
CHUNK_CELLS = 131_072
"""Cells of one job of the pool (the images' temporaries stay a few tens of MB whatever the DEM)."""
SOURCES = ("range", "across", "vertical", "orthogonality")

# Kept for callers of the names before the split into grid, visibility and images.
_VisibilityGrid = BlockGrid
_cell_areas = cell_areas
_inside = inside_polygon
_block_cells = block_cells
_visibility_grid = block_grid
_LineCodes = LineCodes


class TerrainCancelled(Exception):
    """The caller's cancel flag was raised."""


@dataclass(frozen=True)
class TerrainFigures:
    """Block statistics over the block's DEM cells (SPEC §12); masked cells fail the requirement and are
    left out of the mean, the LE90 and the RMSEz."""

    mean_sigma_z_m: float
    le90_m: float
    share_within_requirement: float
    share_shadow: float
    share_layover: float
    share_no_stereo: float
    cells: int
    rmse_z_m: float = math.nan
    """√(mean σz²) over the visible cells, each weighted by its ground (SPEC §21, `core.standards.rmse_z`):
    the accuracy statement's RMSEz over the DEM, over every cell whichever route evaluated it; NaN where no
    cell has stereo."""

    def to_json(self) -> dict:
        def number(value: float):
            return float(value) if math.isfinite(value) else None

        return {"mean_sigma_z_m": number(self.mean_sigma_z_m), "le90_m": number(self.le90_m),
                "share_within_requirement": self.share_within_requirement, "share_shadow": self.share_shadow,
                "share_layover": self.share_layover, "share_no_stereo": self.share_no_stereo, "cells": self.cells,
                "rmse_z_m": number(self.rmse_z_m)}


@dataclass(frozen=True)
class TerrainResult:
    """σz and mask codes on the DEM's own grid, with the block's cells."""

    dem: Dem
    sigma_z_m: np.ndarray
    """(rows, cols) float32: σz, NaN outside the block and where masked."""
    mask: np.ndarray
    """(rows, cols) uint8: mask codes 0–4, `OUTSIDE` (255) outside the block."""
    variances: dict[str, np.ndarray]
    """Per-source σz² (m²) at the block's cells (in the order of ``np.flatnonzero(mask != OUTSIDE)``)."""
    lines: tuple[FlightLine, ...]
    figures: TerrainFigures
    pair_lines: np.ndarray | None = None
    """(block cells, k) int16: indices into ``lines`` of the images the cell's pairs use (the near line,
    then each partner; right angle: the nearest line of each set), −1 where there is none."""
    grid: BlockGrid | None = None
    """The block-aligned grid the visibility was found on, for `incidence_deg`."""
    grid_node: np.ndarray | None = None
    """(block cells,) int32: each block cell's nearest node of ``grid`` (flat index)."""
    sampled: int = 1
    """The grids hold every ``sampled``-th DEM cell a side (a block too large to map whole, evaluated by
    windows: `terrain.source.terrain_result`); ``dem`` is then that sampled grid, the figures every cell's."""

    @cached_property
    def _block_cells(self) -> np.ndarray:
        return np.flatnonzero(self.mask.ravel() != OUTSIDE)

    def cell_of(self, row: int, column: int) -> int | None:
        """The index among the block cells (as in ``variances``) of DEM cell (row, column); None outside."""
        flat = row * self.dem.shape[1] + column
        k = int(np.searchsorted(self._block_cells, flat))
        return k if k < self._block_cells.size and self._block_cells[k] == flat else None

    def incidence_deg(self, cell: int) -> list[tuple[int, float]]:
        """(line number, local incidence angle in degrees) of every image of block cell ``cell``'s pairs
        (0° facing the line's sensor, 90° grazing, over 90° facing away)."""
        if self.pair_lines is None or self.grid is None or self.grid_node is None:
            return []
        found = []
        for index in self.pair_lines[cell]:
            if index >= 0:
                line = self.lines[int(index)]
                found.append((line.number, self.grid.incidence_deg(int(self.grid_node[cell]), line)))
        return found


def evaluate_terrain(scenario, block: LocatedBlock, dem: Dem, run_in_m: float = 0.0,
                     progress: Progress | None = None, cancelled: Cancelled | None = None,
                     window_m: Window | None = None) -> TerrainResult:
    """σz and the masks of ``scenario``'s lines over ``dem`` at every DEM cell of ``block``.

    Parameters
    ----------
    scenario
        A validated scenario (`planner_gui.project.scenario.Scenario`).
    block : LocatedBlock
        The polygon, heading and planning CRS.
    dem : Dem
        Heights in any CRS.
    run_in_m : float
        Run-in plus run-out (does not change σz; passed on to the located plan).
    progress : callable, optional
        Called with the fraction done, 0 … 1.
    cancelled : callable, optional
        Returns True to stop: `TerrainCancelled` is raised.
    window_m : (x low, y low, x high, y high), optional
        One window of a windowed evaluation (SPEC §19, `planner_gui.terrain.windows`): only the block's
        cells with ``low ≤ x, y < high`` (block metres), the grid cut to the whole grid's nodes they and the
        range profiles of the lines that reach them need (`grid.window_margins_m`; ``dem`` need only cover
        those), and ``lines`` those lines.

    Raises
    ------
    PlanError
        The DEM does not cover the block and the lines' swaths (how much is missing), or no cell of the DEM
        lies inside the block.
    TerrainCancelled
        ``cancelled()`` returned True.
    """
    report = progress or (lambda fraction: None)
    stop = cancelled or (lambda: False)

    def step(fraction: float) -> None:
        if stop():
            raise TerrainCancelled()
        report(fraction)

    step(0.0)
    mode = viewing_mode(scenario)
    if not (mode.is_2d or isinstance(mode, ParallelMode)):
        raise PlanError("mode", mode.label, "has no terrain evaluation")
    budget = error_budget(scenario)
    lines = located_plan(scenario, block, run_in_m).lines
    cells, x, y = block_cells(dem, block)
    if window_m is not None:
        inside = (x >= window_m[0]) & (y >= window_m[1]) & (x < window_m[2]) & (y < window_m[3])
        cells, x, y = cells[inside], x[inside], y[inside]
        if cells.size == 0:  # a window with no cell of the block (beyond a notch of the polygon)
            step(1.0)
            return TerrainResult(dem, np.full(dem.shape, np.nan, dtype=np.float32),
                                 np.full(dem.shape, OUTSIDE, dtype=np.uint8),
                                 {s: np.zeros(0, np.float32) for s in SOURCES}, (),
                                 TerrainFigures(math.nan, math.nan, 0.0, 0.0, 0.0, 0.0, 0))
    if cells.size == 0:
        raise PlanError("", dem.path, f"{dem.path}: no cell of the DEM lies inside the block")
    z = dem.heights_m.ravel()[cells].astype(np.float64)
    step(0.1)
    # numpy lets go of the GIL in its loops: the grid's bands, the lines, then the chunks of cells share
    # the cores.
    pool = ThreadPoolExecutor(max_workers=WORKERS)
    try:
        grid = block_grid(dem, block, lines, pool, lambda done: step(0.1 + 0.2 * done),
                          f'"{scenario.name}"' if scenario.name else "", window_m)
        if window_m is not None:  # a line whose swath cannot reach the window sees none of its cells
            lines = tuple(line for line in lines if line_reaches(line, window_m))
        seen_codes = LineCodes(grid, len(lines), x, y)
        variances = {s: np.empty(x.size, dtype=np.float32) for s in SOURCES}
        geometric = np.empty(x.size, dtype=bool)
        bits = np.empty(x.size, dtype=np.uint8)
        width = 2 if mode.is_2d else 1 + len(mode.lines_apart(scenario))
        used = np.empty((x.size, width), dtype=np.int16)

        def images_of(part: slice) -> None:
            if mode.is_2d:
                found = crossing_images(lines, seen_codes, x[part], y[part], z[part], budget, part.start)
            else:
                found = parallel_images(scenario, lines, seen_codes, x[part], y[part], z[part], budget, width,
                                        part.start)
            for source in SOURCES:
                variances[source][part] = found[0][source]
            geometric[part], bits[part], used[part] = found[1], found[2], found[3]

        chunks = [slice(start, min(start + CHUNK_CELLS, x.size)) for start in range(0, x.size, CHUNK_CELLS)]
        in_parallel(pool, seen_codes.add, list(enumerate(lines)), lambda done: step(0.3 + 0.4 * done))
        in_parallel(pool, images_of, [(part,) for part in chunks], lambda done: step(0.7 + 0.2 * done))
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    node = seen_codes.node.astype(np.int32)  # the grid holds at most MAX_GRID_NODES < 2³¹
    seen_codes = None  # every line's bits on the grid: the largest array, not needed past the images
    sigma = np.sqrt(total_variance(variances), dtype=np.float64)
    has_stereo = geometric & np.isfinite(z) & np.isfinite(sigma)
    codes = np.where(has_stereo, VISIBLE, NO_STEREO).astype(np.uint8)
    blocked = geometric & np.isfinite(z) & ~np.isfinite(sigma)
    codes[blocked] = np.where(bits[blocked] == 0, NO_STEREO, bits[blocked])
    masked = codes != VISIBLE
    sigma[masked] = np.nan
    figures = _figures(sigma, codes, scenario.required_sigma_z_m, cell_areas(dem, cells))
    grid_sigma = np.full(dem.heights_m.size, np.nan, dtype=np.float32)
    grid_sigma[cells] = sigma
    grid_mask = np.full(dem.heights_m.size, OUTSIDE, dtype=np.uint8)
    grid_mask[cells] = codes
    for values in variances.values():
        values[masked] = np.nan
    step(1.0)
    return TerrainResult(dem, grid_sigma.reshape(dem.shape), grid_mask.reshape(dem.shape), variances, lines,
                         figures, used, grid, node)


def _figures(sigma: np.ndarray, codes: np.ndarray, required_m: float, areas: np.ndarray | None
             ) -> TerrainFigures:
    """The block's figures over its cells, each weighted by its ground area (``areas``; equal if None)."""
    visible = codes == VISIBLE

    def share(where: np.ndarray) -> float:
        if areas is None:
            return np.count_nonzero(where) / codes.size
        return float(np.sum(areas, where=where) / np.sum(areas))

    if visible.any():
        seen, weight = sigma[visible], None if areas is None else areas[visible]
        mean = float(np.average(seen, weights=weight))
        le90 = float(linear_error_of_region(seen, 0.90, weight))
        rmse = rmse_z(seen, weight)
    else:
        mean = le90 = rmse = math.nan
    with np.errstate(invalid="ignore"):
        within = share(visible & (sigma <= required_m))
    return TerrainFigures(mean, le90, within, share((codes == SHADOW) | (codes == SHADOW_AND_LAYOVER)),
                          share((codes == LAYOVER) | (codes == SHADOW_AND_LAYOVER)), share(codes == NO_STEREO),
                          int(codes.size), rmse)

