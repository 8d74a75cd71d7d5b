"""Terrain at any size (SPEC §19): the DEM read and evaluated by windows, the outputs written window by window.

The block's cells are cut into windows of its coordinates (x across, y along the lines: along-track bands ×
across-track columns, at most ``side_nodes`` DEM spacings a side).  Each window is one `evaluate_terrain`
with ``window_m``: its cells only, over the DEM read under the window and the margins its lines' range
profiles need (`window_margins_m`: a line's shadow and layover take its whole range profile), on the
whole evaluation's grid nodes.  So the window's σz and masks are the whole grid's, cell for cell, and the
memory is a window's whatever the DEM's size.  The figures are summed over the windows (`FigureSums`).

The windows run one after another in this process, or on Dask (`run_windows`' ``scheduler``): ``"threads"``
(dask's local threaded scheduler) or the address of a dask.distributed scheduler (the DEM's path must then be
the same on every worker: a shared disk).  Dask is imported only when asked for: the desktop and the bundle
never need it (the optional extra ``planner-gui[cluster]``).

A project's DEM is read by windows through GDAL (`read_dem` with ``under``); an ESRI ASCII grid has no index
and is read once, then cut in memory.
"""

from __future__ import annotations

import dataclasses

import importlib.util
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Iterator

import numpy as np
import shapely

from ..core.plan_error import PlanError
from ..core.standards import linear_error_of_region, rmse_z_of_sums
from ..geo.layout import located_plan
from ..geo.located import LocatedBlock
from .dem import Bounds, Dem, read_dem, window_under
from .evaluate import (LAYOVER, NO_STEREO, OUTSIDE, SHADOW, SHADOW_AND_LAYOVER, VISIBLE, Cancelled, Progress,
                       TerrainCancelled, TerrainFigures, evaluate_terrain)
from .grid import Window, window_margins_m

MAP_CELLS = 4_000_000
"""The most cells of a map (σz, mask, heights: 36 MB) gathered from a windowed evaluation (`ArraySink`)."""
WINDOW_SIDE_NODES = 1024
"""A window's side in DEM spacings (its cells; the margins come on top): about a million cells, a few
hundred MB at most while it is evaluated."""
SCHEDULER_VARIABLE = "PLANNER_GUI_SCHEDULER"
"""The environment variable naming the Dask scheduler when ``--scheduler`` is not given."""
THREADS = "threads"
IN_PROCESS = "none"
"""The ``--scheduler`` value that runs the windows one after another here, without Dask."""
_RING_POINTS = 17
_READ_PAD_STEPS = 3.0


@dataclass(frozen=True)
class WindowJob:
    """One window to evaluate: picklable, for a Dask worker."""

    index: int
    scenario: object
    block: LocatedBlock
    run_in_m: float
    window_m: Window
    read: Bounds
    """The ground to read the DEM under (the window and its margins)."""
    path: str = ""
    """The DEM file, read by the worker (GDAL, windowed)."""
    dem: Dem | None = None
    """Or the DEM window itself, already cut (a DEM held in memory)."""
    sources: bool = False
    """Send back each source's σz² too (`WindowPart.variances`: the map's read-out under the mouse)."""


@dataclass(frozen=True)
class WindowPart:
    """A window's σz and mask codes on the DEM's grid, cut to its cells' rows and columns."""

    index: int
    x0: float
    y0: float
    """The part's north-west corner in the DEM's CRS (on the DEM's grid)."""
    sigma_z_m: np.ndarray
    """(rows, columns) float32, NaN outside the window's cells and where masked."""
    mask: np.ndarray
    """(rows, columns) uint8 mask codes, `OUTSIDE` beyond the window's cells."""
    notes: tuple[str, ...] = ()
    heights_m: np.ndarray | None = None
    """(rows, columns) float32: the DEM's heights there (the map's hillshade)."""
    error: str = ""
    """The `PlanError`'s message when the window could not be evaluated (said by the caller, in one line)."""
    variances: dict[str, np.ndarray] | None = None
    """(rows, columns) float32 σz² (m²) of each source (`evaluate.SOURCES`), NaN where σz is; only when the
    job asked (`WindowJob.sources`)."""


def evaluate_window(job: WindowJob, cancelled: Cancelled | None = None,
                    progress: Progress | None = None) -> WindowPart:
    """`evaluate_terrain` of one window (a module function: Dask sends it to its workers)."""
    try:
        dem = job.dem if job.dem is not None else read_dem(job.path, under=job.read)
        result = evaluate_terrain(job.scenario, job.block, dem, job.run_in_m, progress, cancelled,
                                  window_m=job.window_m)
    except PlanError as error:  # as words: an exception with arguments of its own is not sent back whole
        return WindowPart(job.index, math.nan, math.nan, np.zeros((0, 0), np.float32), np.zeros((0, 0), np.uint8),
                          error=error.message)
    inside = result.mask != OUTSIDE
    rows, cols = np.flatnonzero(inside.any(axis=1)), np.flatnonzero(inside.any(axis=0))
    if rows.size == 0:
        return WindowPart(job.index, dem.x0, dem.y0, np.zeros((0, 0), np.float32), np.zeros((0, 0), np.uint8),
                          dem.notes)
    part = (slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1))
    variances = None
    if job.sources:
        cells = np.flatnonzero(inside.ravel())  # the order of `TerrainResult.variances`
        variances = {}
        for source, values in result.variances.items():
            grid = np.full(inside.size, np.nan, dtype=np.float32)
            grid[cells] = values
            variances[source] = grid.reshape(inside.shape)[part].copy()
    return WindowPart(job.index, dem.x0 + part[1].start * dem.dx, dem.y0 - part[0].start * dem.dy,
                      result.sigma_z_m[part].copy(), result.mask[part].copy(), dem.notes,
                      dem.heights_m[part].copy(), variances=variances)


@dataclass(frozen=True)
class WindowPlan:
    """The windows of one scenario over one DEM, and the DEM's grid they are placed on."""

    jobs: tuple[WindowJob, ...]
    reference: Dem
    """A few cells of the DEM: its grid (corner, spacing, CRS) and notes."""
    canvas: tuple[int, int, int, int]
    """(first row, first column, rows, columns) of the DEM's grid, counted from ``reference``'s corner,
    that holds every cell of the block."""
    margins_m: tuple[float, float]

    def place(self, part: WindowPart) -> tuple[int, int]:
        """The (row, column) of ``part``'s corner on the canvas."""
        ref = self.reference
        return (round((ref.y0 - part.y0) / ref.dy) - self.canvas[0], round((part.x0 - ref.x0) / ref.dx)
                - self.canvas[1])

    def canvas_dem(self, rows: slice | None = None, cols: slice | None = None) -> Dem:
        """An empty `Dem` at the canvas's corner (or its ``rows``, ``cols``): for the outputs' georeferencing."""
        ref = self.reference
        r0 = self.canvas[0] + (rows.start if rows is not None else 0)
        c0 = self.canvas[1] + (cols.start if cols is not None else 0)
        return Dem(np.zeros((0, 0), np.float32), ref.x0 + c0 * ref.dx, ref.y0 - r0 * ref.dy, ref.dx, ref.dy,
                   ref.crs, ref.path, ref.notes)


def plan_windows(scenario, block: LocatedBlock, dem: Dem | str | os.PathLike[str], run_in_m: float = 0.0,
                 side_nodes: int = WINDOW_SIDE_NODES) -> WindowPlan:
    """Cut the block's cells into windows (see the module's docstring).

    Parameters
    ----------
    dem
        A `Dem` held in memory, or a DEM file (read by windows; an ASCII grid is read once).
    side_nodes : int
        A window's side in DEM spacings.

    Raises
    ------
    PlanError
        The DEM cannot be read, or does not reach the block.
    """
    frame = block.frame
    lines = located_plan(scenario, block, run_in_m).lines
    cx, cy = frame.polygon_en.centroid.coords[0]
    centre = (block.crs, np.array([cx]), np.array([cy]))
    path = ""
    if isinstance(dem, Dem):
        held = dem
    elif Path(dem).suffix.lower() == ".asc":  # no index to read a window by: once, whole
        held = read_dem(dem)
    else:
        held, path = None, str(dem)
    reference = window_under(held, centre) if held is not None else read_dem(path, under=centre)
    step = float(min(reference.cell_size_m()))
    margins = window_margins_m(lines, step)
    extent = _extent(frame, lines)
    width, length = frame.width_m, frame.length_m
    side = max(side_nodes, 1) * step
    x_edges = _edges(width, side)
    y_edges = _edges(length, side)
    polygon = frame.polygon_block
    shapely.prepare(polygon)
    jobs = []
    for i in range(len(y_edges) - 1):
        for j in range(len(x_edges) - 1):
            window = (x_edges[j], y_edges[i], x_edges[j + 1], y_edges[i + 1])
            finite = shapely.box(max(window[0], -step), max(window[1], -step), min(window[2], width + step),
                                 min(window[3], length + step))
            if not polygon.intersects(finite):
                continue
            pad = _READ_PAD_STEPS * step
            read = (max(extent[0], finite.bounds[0] - margins[0] - pad), max(extent[1], finite.bounds[1] - margins[1] - pad),
                    min(extent[2], finite.bounds[2] + margins[0] + pad), min(extent[3], finite.bounds[3] + margins[1] + pad))
            bounds = _ring(frame, block.crs, read)
            jobs.append(WindowJob(len(jobs), scenario, block, run_in_m, window, bounds, path,
                                  None if held is None else window_under(held, bounds)))
    return WindowPlan(tuple(jobs), reference, _canvas(frame, block.crs, reference), margins)


def _edges(length: float, side: float) -> list[float]:
    """Window edges over [0, length], the outer ones open (a cell on the polygon's edge is in a window)."""
    count = max(1, math.ceil(length / side))
    inner = [length * k / count for k in range(1, count)]
    return [-math.inf] + inner + [math.inf]


def _extent(frame, lines) -> tuple[float, float, float, float]:
    """The whole evaluation's extent in block metres: the polygon, every line, its swath and the ground
    between (as `evaluate_terrain`'s grid)."""
    min_x, min_y, max_x, max_y = frame.polygon_block.bounds
    for line in lines:
        s0, s1 = line.swath_across_m()
        lo, hi = sorted((line.start_m, line.end_m))
        s0, s1 = min(s0, line.across_m), max(s1, line.across_m)
        if line.set == "A":
            min_x, max_x, min_y, max_y = min(min_x, s0), max(max_x, s1), min(min_y, lo), max(max_y, hi)
        else:
            min_y, max_y, min_x, max_x = min(min_y, s0), max(max_y, s1), min(min_x, lo), max(max_x, hi)
    return min_x, min_y, max_x, max_y


def _ring(frame, crs: str, rectangle: tuple[float, float, float, float]) -> Bounds:
    """A rectangle of block metres as a ring of planning-CRS points (dense enough to bound it in any CRS)."""
    x0, y0, x1, y1 = rectangle
    t = np.linspace(0.0, 1.0, _RING_POINTS)
    x = np.concatenate([x0 + (x1 - x0) * t, np.full(t.size, x1), x1 - (x1 - x0) * t, np.full(t.size, x0)])
    y = np.concatenate([np.full(t.size, y0), y0 + (y1 - y0) * t, np.full(t.size, y1), y1 - (y1 - y0) * t])
    e, n = frame.to_en(x, y)
    return crs, np.asarray(e), np.asarray(n)


def _canvas(frame, crs: str, reference: Dem) -> tuple[int, int, int, int]:
    """The rows and columns of the DEM's grid (from ``reference``'s corner) under the polygon, padded."""
    length = max(frame.polygon_en.length / 256.0, 1.0)
    ring = np.asarray(shapely.segmentize(frame.polygon_en.exterior, length).coords)
    x, y = reference.from_crs(crs, ring[:, 0], ring[:, 1])
    x = np.asarray(x, dtype=float)
    if reference.is_geographic:  # from_crs puts longitudes east of the reference's corner: the nearest turn
        x = reference.x0 + np.mod(x - reference.x0 + 180.0, 360.0) - 180.0
    columns = (x - reference.x0) / reference.dx
    rows = (reference.y0 - np.asarray(y)) / reference.dy
    r0, c0 = int(math.floor(np.nanmin(rows))) - 2, int(math.floor(np.nanmin(columns))) - 2
    r1, c1 = int(math.ceil(np.nanmax(rows))) + 2, int(math.ceil(np.nanmax(columns))) + 2
    return r0, c0, r1 - r0, c1 - c0


# -- running the windows -------------------------------------------------------------------------------------
def default_scheduler() -> str:
    """``$PLANNER_GUI_SCHEDULER`` when set; else dask's threaded scheduler when dask is installed (found, not
    imported); else `IN_PROCESS`."""
    named = os.environ.get(SCHEDULER_VARIABLE, "").strip()
    if named:
        return named
    return THREADS if importlib.util.find_spec("dask") is not None else IN_PROCESS


def run_windows(jobs: Iterable[WindowJob], scheduler: str | None = None, cancelled: Cancelled | None = None,
                in_flight: int = 2, progress: Progress | None = None) -> Iterator[WindowPart]:
    """Every job's `WindowPart`, as they finish.

    Parameters
    ----------
    scheduler : str, optional
        None or `IN_PROCESS`: one after another here (``cancelled`` is asked inside each window too);
        `THREADS`: dask's local threaded scheduler, ``in_flight`` windows at a time; anything else: the
        address of a dask.distributed scheduler (``tcp://host:8786``), ``in_flight`` windows a worker.
    in_flight : int
        Windows computed at once (each takes a window's memory until its part is taken).
    progress : callable, optional
        In process only: the fraction done of all the jobs, within each window too (the others report as
        windows finish, through `evaluate_by_windows`).

    Raises
    ------
    PlanError
        Dask is asked for but not installed, or the scheduler cannot be reached.
    TerrainCancelled
        ``cancelled()`` returned True.
    """
    stop = cancelled or (lambda: False)
    jobs = list(jobs)
    if scheduler in (None, "", IN_PROCESS):
        for number, job in enumerate(jobs):
            if stop():
                raise TerrainCancelled()
            inner = None if progress is None else (
                lambda fraction, n=number: progress((n + fraction) / len(jobs)))
            yield evaluate_window(job, stop, inner)
        return
    if scheduler == THREADS:
        dask = _dask("dask")
        for start in range(0, len(jobs), max(in_flight, 1)):
            if stop():
                raise TerrainCancelled()
            batch = [dask.delayed(evaluate_window)(job) for job in jobs[start:start + max(in_flight, 1)]]
            yield from dask.compute(*batch, scheduler="threads")
        return
    yield from _distributed(jobs, scheduler, stop, in_flight)


def _dask(module: str):
    try:
        return importlib.import_module(module)
    except ImportError:
        raise PlanError("--scheduler", module, "needs Dask, which is not installed: pip install "
                                               "'planner-gui[cluster]'") from None


_ADDRESS = re.compile(r"^((tcp|tls|ws|wss|ucx)://)?[A-Za-z0-9_.\-]+:\d{1,5}$|^(tcp|tls)://\[[0-9A-Fa-f:]+\]:\d{1,5}$")


def _distributed(jobs: list[WindowJob], address: str, stop: Cancelled, in_flight: int) -> Iterator[WindowPart]:
    if not _ADDRESS.match(address):
        raise PlanError("--scheduler", address, f"must be '{THREADS}', '{IN_PROCESS}' or a Dask scheduler's address, "
                                                "e.g. tcp://HOST:8786")
    distributed = _dask("distributed")
    try:
        client = distributed.Client(address, timeout=30, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as error:
        raise PlanError("--scheduler", address, f"cannot reach the Dask scheduler ({error})") from None
    try:
        workers = max(len(client.scheduler_info().get("workers", {})), 1)
        limit = max(in_flight, 1) * workers
        waiting = iter(jobs)
        running = distributed.as_completed([client.submit(evaluate_window, job, pure=False)
                                            for job in _take(waiting, limit)], loop=client.loop)
        for future in running:
            if stop():
                client.cancel(list(running.futures) + [future])
                raise TerrainCancelled()
            part = future.result()
            future.release()
            for job in _take(waiting, 1):
                running.add(client.submit(evaluate_window, job, pure=False))
            yield part
    finally:
        client.close()


def _take(iterator: Iterator, count: int) -> list:
    taken = []
    for item in iterator:
        taken.append(item)
        if len(taken) >= count:
            break
    return taken


# -- the figures over every window ---------------------------------------------------------------------------
EXACT_VALUES = 4_000_000
"""Visible cells whose σz is kept for the LE90 exactly (its solution takes a few float64 copies of them);
past that a histogram of relative bins (`_BIN_RATIO`) stands for them."""
_BIN_RATIO = 1e-5
_BIN_LOW_M, _BIN_HIGH_M = 1e-4, 1e6


class FigureSums:
    """`TerrainFigures` summed over windows (SPEC §12): the same figures as over the whole grid (the LE90
    to within a relative 10⁻⁵ beyond `EXACT_VALUES` visible cells)."""

    def __init__(self, required_m: float, geographic: bool) -> None:
        self.required_m = required_m
        self.geographic = geographic
        self.cells = 0
        self.area = 0.0
        self.by_code = {code: 0.0 for code in (VISIBLE, SHADOW, LAYOVER, SHADOW_AND_LAYOVER, NO_STEREO)}
        self.within = 0.0
        self.weighted_sum = 0.0
        self.weighted_squares = 0.0
        self.visible_area = 0.0
        self._values: list[tuple[int, np.ndarray, np.ndarray | None]] = []
        self._kept = 0
        self._histogram: np.ndarray | None = None

    def add(self, part: WindowPart, dy: float) -> None:
        inside = part.mask != OUTSIDE
        codes, sigma = part.mask[inside], part.sigma_z_m[inside].astype(np.float64)
        if self.geographic:  # a cell's ground ∝ cos φ (as the whole grid's `_figures`)
            latitude = part.y0 - (np.nonzero(inside)[0] + 0.5) * dy
            weight = np.cos(np.radians(latitude))
        else:
            weight = np.ones(codes.size)
        self.cells += int(codes.size)
        self.area += float(np.sum(weight))
        for code in self.by_code:
            self.by_code[code] += float(np.sum(weight, where=codes == code))
        visible = codes == VISIBLE
        seen, seen_weight = sigma[visible], weight[visible]
        with np.errstate(invalid="ignore"):
            self.within += float(np.sum(seen_weight, where=seen <= self.required_m))
        self.weighted_sum += float(np.sum(seen * seen_weight))
        self.weighted_squares += float(np.sum(seen * seen * seen_weight))
        self.visible_area += float(np.sum(seen_weight))
        if self._histogram is None and self._kept + seen.size <= EXACT_VALUES:
            self._values.append((part.index, seen.astype(np.float32), seen_weight if self.geographic else None))
            self._kept += seen.size
            return
        if self._histogram is None:
            self._histogram = np.zeros(_bin_count())
            for _index, values, weights in self._values:
                self._bin(values, weights)
            self._values = []
        self._bin(seen, seen_weight)

    def _bin(self, values: np.ndarray, weights: np.ndarray | None) -> None:
        index = np.clip(np.floor(np.log(np.maximum(values, _BIN_LOW_M) / _BIN_LOW_M) / math.log1p(_BIN_RATIO)),
                        0, self._histogram.size - 1).astype(np.int64)
        self._histogram += np.bincount(index, weights=weights, minlength=self._histogram.size)

    def figures(self) -> TerrainFigures:
        def share(area: float) -> float:
            return area / self.area if self.area > 0 else 0.0

        if self.visible_area > 0:
            mean = self.weighted_sum / self.visible_area
            rmse = rmse_z_of_sums(self.weighted_squares, self.visible_area)
            if self._histogram is None:
                ordered = sorted(self._values, key=lambda item: item[0])
                values = np.concatenate([v for _i, v, _w in ordered])
                weights = None if not self.geographic else np.concatenate([w for _i, _v, w in ordered])
                le90 = float(linear_error_of_region(values, 0.90, weights))
            else:
                used = np.flatnonzero(self._histogram)
                centres = _BIN_LOW_M * (1.0 + _BIN_RATIO) ** (used + 0.5)
                le90 = float(linear_error_of_region(centres, 0.90, self._histogram[used]))
        else:
            mean = le90 = rmse = math.nan
        return TerrainFigures(mean, le90, share(self.within),
                              share(self.by_code[SHADOW] + self.by_code[SHADOW_AND_LAYOVER]),
                              share(self.by_code[LAYOVER] + self.by_code[SHADOW_AND_LAYOVER]),
                              share(self.by_code[NO_STEREO]), self.cells, rmse)


def _bin_count() -> int:
    return int(math.ceil(math.log(_BIN_HIGH_M / _BIN_LOW_M) / math.log1p(_BIN_RATIO))) + 1


# -- the whole evaluation ------------------------------------------------------------------------------------
Sink = Callable[[WindowPlan, WindowPart], None]
"""Takes each window's part as it comes (the grids' writer)."""


@dataclass(frozen=True)
class WindowedTerrain:
    """The figures over the block's cells, and where on the canvas those cells lie."""

    figures: TerrainFigures
    plan: WindowPlan
    cells_window: tuple[slice, slice]
    """The canvas's rows and columns that hold every cell of the block (the outputs' crop)."""
    notes: tuple[str, ...]
    windows: int


def evaluate_by_windows(scenario, block: LocatedBlock, dem: Dem | str | os.PathLike[str], run_in_m: float = 0.0,
                        sink: Sink | None = None, progress: Progress | None = None,
                        cancelled: Cancelled | None = None, scheduler: str | None = None,
                        side_nodes: int | None = None) -> WindowedTerrain:
    """σz and the masks of ``scenario`` over ``dem`` by windows: each window's part goes to ``sink``; the
    block's figures are returned.

    Raises
    ------
    PlanError
        As `evaluate_terrain` (the first window's message), or `run_windows`.
    TerrainCancelled
        ``cancelled()`` returned True.
    """
    report = progress or (lambda fraction: None)
    report(0.0)
    plan = plan_windows(scenario, block, dem, run_in_m, side_nodes or WINDOW_SIDE_NODES)
    if getattr(sink, "wants_sources", False):
        plan = dataclasses.replace(plan, jobs=tuple(dataclasses.replace(job, sources=True) for job in plan.jobs))
    sums = FigureSums(scenario.required_sigma_z_m, plan.reference.is_geographic)
    notes: list[str] = list(plan.reference.notes)
    low, high = [math.inf, math.inf], [-math.inf, -math.inf]
    for count, part in enumerate(run_windows(plan.jobs, scheduler, cancelled, progress=report), 1):
        if part.error:
            raise PlanError("", plan.reference.path, part.error)
        notes += [note for note in part.notes if note not in notes]
        if part.mask.size:
            sums.add(part, plan.reference.dy)
            row, col = plan.place(part)
            low = [min(low[0], row), min(low[1], col)]
            high = [max(high[0], row + part.mask.shape[0]), max(high[1], col + part.mask.shape[1])]
            if sink is not None:
                sink(plan, part)
        report(count / max(len(plan.jobs), 1))
    if sums.cells == 0:
        raise PlanError("", plan.reference.path, f"{plan.reference.path}: no cell of the DEM lies inside the block")
    cells = (slice(int(low[0]), int(high[0])), slice(int(low[1]), int(high[1])))
    return WindowedTerrain(sums.figures(), plan, cells, tuple(notes), len(plan.jobs))


class ArraySink:
    """The parts gathered on the canvas in memory, every ``factor``-th cell a side (1: all of them; None: the
    smallest factor that keeps the canvas within ``max_cells``): the app's map and the exports' pictures of a
    block of any size, the figures staying those of every cell (`FigureSums`)."""

    wants_sources = True
    """The windows send each source's σz² (`WindowJob.sources`), gathered as ``variances``."""

    def __init__(self, factor: int | None = 1, max_cells: int = MAP_CELLS) -> None:
        self.factor = factor
        self.max_cells = max_cells
        self.sigma_z_m: np.ndarray | None = None
        self.mask: np.ndarray | None = None
        self.heights_m: np.ndarray | None = None
        self.variances: dict[str, np.ndarray] = {}
        """Each source's σz² (m²) on the canvas, NaN where σz is."""

    def __call__(self, plan: WindowPlan, part: WindowPart) -> None:
        if self.mask is None:
            rows, cols = plan.canvas[2:]
            if self.factor is None:
                self.factor = max(1, math.ceil(math.sqrt(rows * cols / max(self.max_cells, 1))))
            k = self.factor
            shape = (-(-rows // k), -(-cols // k))
            self.sigma_z_m = np.full(shape, np.nan, dtype=np.float32)
            self.mask = np.full(shape, OUTSIDE, dtype=np.uint8)
            self.heights_m = np.full(shape, np.nan, dtype=np.float32)
        row, col = plan.place(part)
        k = int(self.factor or 1)
        offset = k // 2  # the cell in the middle of each k × k block stands for it
        rows = np.arange((offset - row) % k, part.mask.shape[0], k)
        cols = np.arange((offset - col) % k, part.mask.shape[1], k)
        if rows.size == 0 or cols.size == 0:
            return
        target = (slice((row + int(rows[0])) // k, (row + int(rows[0])) // k + rows.size),
                  slice((col + int(cols[0])) // k, (col + int(cols[0])) // k + cols.size))
        taken = np.ix_(rows, cols)
        mask = part.mask[taken]
        own = mask != OUTSIDE  # the windows' cells are disjoint: only the part's own cells are written
        self.sigma_z_m[target] = np.where(own, part.sigma_z_m[taken], self.sigma_z_m[target])
        self.mask[target] = np.where(own, mask, self.mask[target])
        for source, values in (part.variances or {}).items():
            held = self.variances.setdefault(source, np.full(self.mask.shape, np.nan, dtype=np.float32))
            held[target] = np.where(own, values[taken], held[target])
        if part.heights_m is not None:
            held = self.heights_m[target]
            self.heights_m[target] = np.where(np.isnan(held), part.heights_m[taken], held)

    def dem(self, plan: WindowPlan) -> Dem:
        """The gathered heights as a `Dem` on the sampled grid (its corner the canvas's)."""
        corner = plan.canvas_dem()
        k = int(self.factor or 1)
        heights = self.heights_m if self.heights_m is not None else np.zeros((0, 0), np.float32)
        return Dem(heights, corner.x0, corner.y0, corner.dx * k, corner.dy * k, corner.crs, corner.path,
                   corner.notes, plan.reference.whole_shape)


def _merge(sigma: np.ndarray, mask: np.ndarray, row: int, col: int, part: WindowPart) -> None:
    """``part`` into the canvas arrays at (row, col): the windows' cells are disjoint, so only the part's own
    cells are written."""
    rows, cols = part.mask.shape
    target = (slice(row, row + rows), slice(col, col + cols))
    own = part.mask != OUTSIDE
    sigma[target] = np.where(own, part.sigma_z_m, sigma[target])
    mask[target] = np.where(own, part.mask, mask[target])
