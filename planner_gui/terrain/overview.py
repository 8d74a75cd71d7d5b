"""A coarse overview of a DEM: the heights averaged over k × k cells (the what-if map over the terrain).

One evaluation over the DEM (`terrain.evaluate.evaluate_terrain`) takes a few tenths of a second; a what-if
map evaluates hundreds of plans.  Over an overview with ``k`` times the DEM's cell size, each takes a
fraction of that, at the price of detail: averaging smooths the slopes, so shadow and layover are found a
little less often than over the DEM itself (the map is a guide; the table's Terrain column is the DEM's).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .dem import Dem

OVERVIEW_CELLS = 5_000
"""The most overview cells the block holds in the what-if map (`overview_factor`)."""


def overview_factor(dem: Dem, block_area_m2: float, max_cells: int = OVERVIEW_CELLS) -> int:
    """The overview's cell, in DEM cells a side: the smallest whole k such that the block's area holds at most
    ``max_cells`` cells of k × k DEM cells (their size `Dem.cell_size_m`, at ``dem``'s middle latitude on a grid in degrees).

    The one rule of every overview (the what-if map's, the search's screen). It guarantees, for c the block's
    area in DEM cells:

    - at most ``max_cells`` overview cells in the block (c / k² ≤ ``max_cells``);
    - when k > 1, more than ``max_cells`` / 4 (k − 1 would give more than ``max_cells``, and
      (k − 1)² ≥ k² / 4): so a caller that needs at least N cells asks for at most 4 N;
    - k = 1 (the DEM itself) when c ≤ ``max_cells``, or the cell size or area is not a finite number.
    """
    east, north = dem.cell_size_m()
    cells = block_area_m2 / max(abs(east * north), 1e-9)
    limit = max(int(max_cells), 1)
    if not math.isfinite(cells) or cells <= limit:
        return 1
    k = max(1, math.ceil(math.sqrt(cells / limit)))
    while cells > limit * k * k:  # the square root's rounding: the bound holds exactly
        k += 1
    while k > 1 and cells <= limit * (k - 1) ** 2:
        k -= 1
    return k


def overview(dem: Dem, factor: int) -> Dem:
    """``dem`` with each k × k block of cells (``k = factor``) one cell: the mean of its heights that are
    not NODATA (NaN where all are).  The grid keeps its corner (``x0``, ``y0``); the last row and column of
    blocks may hold fewer cells (their mean is of the cells there), so the overview covers the DEM."""
    if factor <= 1:
        return dem
    k = int(factor)
    return dataclasses.replace(dem, heights_m=block_means(dem.heights_m, k), dx=dem.dx * k, dy=dem.dy * k,
                               whole_shape=None, notes=dem.notes + (f"overview: {k} × {k} cells averaged",))


def block_means(heights: np.ndarray, k: int) -> np.ndarray:
    """The mean of the finite heights of each k × k block of ``heights`` from its corner (float32, NaN where a
    block has none); the last blocks may hold fewer cells."""
    rows, cols = heights.shape
    out_rows, out_cols = -(-rows // k), -(-cols // k)
    padded = np.full((out_rows * k, out_cols * k), np.nan, dtype=np.float64)
    padded[:rows, :cols] = heights
    blocks = padded.reshape(out_rows, k, out_cols, k)
    valid = np.isfinite(blocks)
    counts = valid.sum(axis=(1, 3))
    sums = np.where(valid, blocks, 0.0).sum(axis=(1, 3))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan).astype(np.float32)
