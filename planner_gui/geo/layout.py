"""The scenario's lines over a located block's polygon (shapely), and its stereo coverage as an area.

The mode lays its lines over the polygon's extent (L × B in block coordinates, `planner_gui.core.plan`);
each line is then clipped to the polygon's extent along the heading within its swath, lines whose swath
misses the polygon are dropped, and the rest are numbered again in flying order.  The stereo coverage is
the polygon's ground that the mode's combination reaches, as an area.  The block figures are the core's
(`core.block.block_figures`) over the extent's samples, each weighted by the polygon's area in its cell, so
that a rectangle located gives the unlocated block's figures (SPEC §16).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from ..core.block import BlockFigures, block_figures, block_grid, stereo_intervals
from ..core.evaluation import DEFAULT_RESOLUTION, error_budget
from ..core.modes import viewing_mode
from ..core.plan import Block, FlightLine, LineTotals, look_side
from .located import BlockFrame, LocatedBlock

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry
# shapely is imported where the lines meet the polygon: an unlocated block never needs it (issue 24, item 14).

# Evaluations for the stereo pattern only (the block figures do not depend on the grid).
PATTERN_RESOLUTION = 64


@dataclass(frozen=True)
class LocatedPlan(LineTotals):
    """A scenario's lines over the polygon, in block coordinates, with the coverage in the planning CRS."""

    frame: BlockFrame
    lines: tuple[FlightLine, ...]
    swaths_en: tuple[BaseGeometry, ...]
    stereo_en: BaseGeometry
    stereo_share: float
    """Area of the polygon with the stereo combination / area of the polygon."""
    share_within_requirement: float
    """Area of the polygon with σz ≤ the requirement / area of the polygon (no stereo fails)."""
    figures: BlockFigures | None = None
    """The core's block figures over the polygon (its shares are the two above)."""
    figures_block: Block | None = None
    """The extent's L × B block the lines are laid over."""

    @property
    def gaps_en(self) -> BaseGeometry:
        """The polygon's ground without stereo."""
        return self.frame.polygon_en.difference(self.stereo_en)


def _clip(line: FlightLine, frame: BlockFrame) -> tuple[float, float] | None:
    """The along-track extent of the polygon within the line's swath, or None when the swath misses it."""
    from shapely.geometry import box

    s0, s1 = line.swath_across_m()
    big = 1e9
    strip = box(s0, -big, s1, big) if line.set == "A" else box(-big, s0, big, s1)
    part = frame.polygon_block.intersection(strip)
    if part.is_empty or part.area <= 0:
        return None
    min_x, min_y, max_x, max_y = part.bounds
    return (min_y, max_y) if line.set == "A" else (min_x, max_x)


def located_plan(scenario, block: LocatedBlock, run_in_m: float) -> LocatedPlan:
    """Every line of ``scenario`` over the polygon of ``block`` (see the module's docstring)."""
    return _located_plan(scenario, block, float(run_in_m))


def located_lines(scenario, block: LocatedBlock, run_in_m: float
                  ) -> tuple[tuple[FlightLine, ...], tuple[BaseGeometry, ...]]:
    """The lines of ``scenario`` kept over the polygon, clipped and numbered again, with their swaths (planning
    CRS): what the bid counts, without the stereo coverage `located_plan` adds."""
    return _located_lines(scenario, block, float(run_in_m))


@lru_cache(maxsize=256)
def _located_lines(scenario, block: LocatedBlock, run_in_m: float
                   ) -> tuple[tuple[FlightLine, ...], tuple[BaseGeometry, ...]]:
    from shapely.geometry import box

    frame = block.frame
    mode = viewing_mode(scenario)
    plan = mode.layout(scenario, Block(frame.length_m, frame.width_m, run_in_m))
    kept: list[FlightLine] = []
    swaths: list[BaseGeometry] = []
    for line in plan.lines:
        extent = _clip(line, frame)
        if extent is None:
            continue
        direction = 1 if len(kept) % 2 == 0 else -1
        start, end = extent if direction > 0 else extent[::-1]
        kept.append(replace(line, number=len(kept) + 1, start_m=start, end_m=end,
                            look=look_side(line.set, direction, line.ground_look)))
        s0, s1 = line.swath_across_m()
        lo, hi = extent
        footprint = box(s0, lo, s1, hi) if line.set == "A" else box(lo, s0, hi, s1)
        swaths.append(frame.block_to_en_geometry(footprint))
    return tuple(kept), tuple(swaths)


@lru_cache(maxsize=64)
def _located_plan(scenario, block: LocatedBlock, run_in_m: float) -> LocatedPlan:
    frame = block.frame
    mode = viewing_mode(scenario)
    kept, swaths = located_lines(scenario, block, run_in_m)
    extent = Block(frame.length_m, frame.width_m, run_in_m)
    weights = polygon_weights(block, mode.is_2d, DEFAULT_RESOLUTION)
    figures = block_figures(scenario, mode, error_budget(scenario), extent, DEFAULT_RESOLUTION, weights)
    stereo_across, _gaps = stereo_intervals(figures, frame.width_m)
    stereo_block = frame.polygon_block.intersection(_bands(stereo_across))
    stereo_en = frame.block_to_en_geometry(stereo_block)
    return LocatedPlan(frame, kept, swaths, stereo_en, figures.stereo_share, figures.share_within_requirement,
                       figures, extent)


@lru_cache(maxsize=16)
def polygon_weights(block: LocatedBlock, two_d: bool, resolution: int) -> np.ndarray:
    """The polygon's area in each sample cell of the core's block grid (`core.block.block_grid`), m².

    Parallel modes: the area of the polygon in each band across the extent (exact); right angle: each
    cell's area where its centre is inside the polygon."""
    import shapely
    from shapely.geometry import box

    frame = block.frame
    probe = Block(frame.length_m, frame.width_m)
    from ..core.modes import RIGHT_ANGLE, SAME_SIDE

    x, y = block_grid(RIGHT_ANGLE if two_d else SAME_SIDE, probe, resolution)
    polygon = frame.polygon_block
    if y is None:
        step = frame.width_m / len(x)
        big = 1e9
        cells = [box(c - step / 2, -big, c + step / 2, big) for c in x]
        return np.asarray(shapely.area(shapely.intersection(polygon, cells)), dtype=float)
    cell = (frame.width_m / len(x)) * (frame.length_m / len(y))
    inside = shapely.contains_xy(polygon, x[None, :], y[:, None])
    return inside * cell


def _bands(intervals: list[tuple[float, float]]) -> BaseGeometry:
    """Bands across the block (x from a to b, every y) as one geometry."""
    import shapely
    from shapely.geometry import box

    big = 1e9
    return shapely.union_all([box(a, -big, b, big) for a, b in intervals]) if intervals else box(0, 0, 0, 0)
