"""The project's terrain: the DEM named in ``project.block.terrain.path`` and σz over it (SPEC §12)."""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import threading
import time
from collections import OrderedDict
from pathlib import Path
from typing import Any, Callable, Literal

import numpy as np
import shapely

from ..core.plan_error import PlanError
from ..geo import safe_paths
from ..geo.layout import located_lines
from ..geo.located import LocatedBlock
from ..terrain.dem import Dem, DemTooLarge, read_dem
from ..terrain.evaluate import Cancelled, Progress, TerrainCancelled, TerrainFigures, TerrainResult
from ..terrain.source import DemFile, DemSource, open_dem, terrain_result
from ..terrain.view import TerrainViewData, terrain_view_data
from .project import Project


def terrain_path(project: Project, project_file: str | os.PathLike[str] | None) -> Path | None:
    """The DEM file of the project (its ``terrain.path`` taken relative to the project file), or None."""
    if project.block is None:
        return None
    terrain = project.block.extra.get("terrain")
    if not isinstance(terrain, dict) or not isinstance(terrain.get("path"), str):
        return None
    path = Path(terrain["path"])
    if not path.is_absolute() and project_file is not None:
        path = _folder_of(os.fspath(project_file)) / path
    return path


@functools.lru_cache(maxsize=32)
def _folder_of(project_file: str) -> Path:
    """The resolved folder of a project file: asked on every paint of the table's Terrain column, and
    resolving a path reads the file system once a part."""
    return Path(project_file).resolve().parent


def stored_dem_path(dem: str | os.PathLike[str], project_file: str | os.PathLike[str] | None) -> str:
    """How a project file at ``project_file`` names the DEM: relative to its folder, absolute when the two
    share no folder but the root (the bundled example and Documents) or the project is not saved yet."""
    dem = Path(dem).resolve()
    if project_file is None:
        return str(dem)
    folder = Path(project_file).resolve().parent
    try:
        shared = Path(os.path.commonpath([dem, folder]))
    except ValueError:  # another drive (Windows)
        return str(dem)
    return Path(os.path.relpath(dem, folder)).as_posix() if shared != Path(shared.anchor) else str(dem)


def with_dem(project: Project, dem: str | os.PathLike[str], project_file: str | os.PathLike[str] | None
             ) -> LocatedBlock:
    """The project's located block naming ``dem`` as its terrain (as stored in ``project_file``)."""
    if project.block is None:
        raise PlanError("project.block", None, "a DEM needs a located block: import an area of interest first")
    terrain = {**project.block.extra.get("terrain", {}), "path": stored_dem_path(dem, project_file)}
    return dataclasses.replace(project.block, extra={**project.block.extra, "terrain": terrain})


COVERAGE_SAMPLES = 64
"""Points a side of the grid over the block's polygon at which `check_dem_covers` samples the DEM."""


def check_dem_covers(dem: DemSource, block: LocatedBlock) -> None:
    """Refuse (`PlanError` naming the file) a DEM that leaves part of the block's polygon uncovered.

    Sampled at a ``COVERAGE_SAMPLES`` × ``COVERAGE_SAMPLES`` grid over the polygon (its vertices too): a
    DEM of another place (Tennessee under a block in Nevada) is refused when it is chosen, not when a
    scenario is later evaluated, exported or checked from the command line.  A `DemFile` is sampled on its
    window under the polygon (an overview of it when that is too large to hold).
    """
    if isinstance(dem, DemFile):
        dem = dem.held if dem.held is not None else dem_under_block(dem.path, block)
    polygon = block.frame.polygon_en
    x0, y0, x1, y1 = polygon.bounds
    gx, gy = np.meshgrid(np.linspace(x0, x1, COVERAGE_SAMPLES), np.linspace(y0, y1, COVERAGE_SAMPLES))
    inside = shapely.contains_xy(polygon, gx, gy)
    vertices = np.asarray(polygon.exterior.coords)
    east = np.concatenate([gx[inside], vertices[:, 0]])
    north = np.concatenate([gy[inside], vertices[:, 1]])
    _heights, outside = dem.sample_in(block.crs, east, north)
    if outside.any():
        share = float(np.count_nonzero(outside)) / outside.size
        raise PlanError("", dem.path, f"{dem.path}: the DEM does not cover the block: about {share:.0%} of "
                                      f"the block's {block.frame.area_km2:,.1f} km² lies outside it; choose a DEM "
                                      "of the block's area (and of its lines' swaths beyond it)")


def dem_under_block(path: str | os.PathLike[str], block: LocatedBlock) -> Dem:
    """The DEM's window under the block's polygon (the rest of the grid is never read: a 7201 × 7201 tile
    under a 6 km block reads a few hundred cells a side), for `check_dem_covers`; an overview of it (2, 4, 8 …
    cells averaged a side) when the window is more than one read takes."""
    polygon = block.frame.polygon_en
    ring = np.asarray(shapely.segmentize(polygon.exterior, max(polygon.length / 256.0, 1.0)).coords)
    factor = 1
    try:
        while True:
            try:
                return read_dem(path, under=(block.crs, ring[:, 0], ring[:, 1]), factor=factor)
            except DemTooLarge:
                if Path(path).suffix.lower() == ".asc":
                    raise
                factor *= 2
    except PlanError as error:
        if "lies wholly outside" not in error.rule:
            raise
        raise PlanError("", error.value, f"{error.value}: the DEM does not cover the block: all of the block's "
                                         f"{block.frame.area_km2:,.1f} km² lies outside it; choose a DEM of the "
                                         "block's area (and of its lines' swaths beyond it)") from None


def rebase_terrain(project: Project, origin: str | os.PathLike[str] | None,
                   destination: str | os.PathLike[str] | None) -> Project:
    """``project`` as written at ``destination``: its DEM's relative path, taken from ``origin`` (the file it
    was read from), made relative to ``destination`` instead (absolute when the two share no folder but the
    root, as the bundled example and Documents; absolute when ``destination`` is None, a project not saved
    yet).  Save As to another folder, an autosave, its recovery or ``-o`` would otherwise point at no DEM.
    The job's blocks (file version 3) have their DEMs rebased alike."""
    if origin is None:
        return project
    block = _rebased(project.block, origin, destination)
    if block is not project.block:
        project = dataclasses.replace(project, block=block)
    if project.job is not None:
        blocks = tuple(dataclasses.replace(b, located=_rebased(b.located, origin, destination))
                       for b in project.job.blocks)
        if any(new.located is not old.located for new, old in zip(blocks, project.job.blocks)):
            project = dataclasses.replace(project, job=dataclasses.replace(project.job, blocks=blocks))
    return project


def _rebased(block: LocatedBlock | None, origin: str | os.PathLike[str],
             destination: str | os.PathLike[str] | None) -> LocatedBlock | None:
    """``block`` with its relative DEM path moved from ``origin``'s folder to ``destination``'s."""
    terrain = block.extra.get("terrain") if block is not None else None
    if block is None or not isinstance(terrain, dict) or not isinstance(terrain.get("path"), str):
        return block
    if Path(terrain["path"]).is_absolute():
        return block
    text = stored_dem_path(Path(origin).resolve().parent / terrain["path"], destination)
    if text == terrain["path"]:
        return block
    return dataclasses.replace(block, extra={**block.extra, "terrain": {**terrain, "path": text}})


_SHARED_LOCK = threading.Lock()
_shared: tuple[tuple, Dem] | None = None


def shared_dem(path: str | os.PathLike[str]) -> DemSource:
    """The DEM read whole through one cache the app's readers share (the Terrain tab, the table's figures,
    File ▸ Set Terrain, the what-if map): a project opened reads its DEM once, not once a view.  Keyed by the
    file's path, size and modification time; a second reader waits for the first rather than reading it
    again.  A DEM too large to hold is a `DemFile` (evaluated by windows, SPEC §19).

    Raises
    ------
    PlanError
        As `read_dem`.
    """
    global _shared
    info = safe_paths.file_status(path)
    key = None if info is None else (os.path.realpath(path), info.st_size, info.st_mtime_ns)
    with _SHARED_LOCK:
        if key is not None and _shared is not None and _shared[0] == key:
            return _shared[1]
        dem = open_dem(path)
        if key is not None:
            _shared = (key, dem)
        return dem


def shared_scenario_dem(path: str | os.PathLike[str], project: Project) -> DemSource:
    """`shared_dem`; for a DEM too large to hold, its window under ``project``'s scenarios when that fits
    one read (a 6 km block on a 7201 × 7201 tile), else the `DemFile`."""
    dem = shared_dem(path)
    if isinstance(dem, Dem) or project.block is None:
        return dem
    return open_dem(path, under=terrain_extent(project))


def project_dem(project: Project, project_file: str | os.PathLike[str] | None,
                whole: bool = False) -> DemSource | None:
    """The project's DEM read (`PlanError` naming the file when it cannot be), or None without terrain.

    Only the window under the block and every scenario's lines and swaths is read (SPEC §18), unless
    ``whole``: the figures over it are those over the whole grid.  When that is more than one read takes, a
    `DemFile`: the evaluations read it by windows (SPEC §19).
    """
    path = terrain_path(project, project_file)
    if path is None:
        return None
    return open_dem(path) if whole else open_dem(path, under=terrain_extent(project))


EXTENT_MARGIN = 0.01
"""The share of the extent's diagonal added around it: the visibility grid's last node lies up to one of
its steps (≤ 1/6000 of the extent) beyond the swaths."""


def terrain_extent(project: Project, edge_points: int = 33) -> tuple[str, np.ndarray, np.ndarray]:
    """The ground the terrain evaluation of every scenario reads (the polygon, each line's swath and the
    ground between the line and its swath), as a ring of planning-CRS points (``edge_points`` on each side
    of its rectangle in block coordinates, so that the ring holds it in any CRS the DEM has)."""
    if project.block is None:
        raise PlanError("project.block", None, "terrain needs a located block")
    block = project.block
    frame = block.frame
    min_x, min_y, max_x, max_y = frame.polygon_block.bounds
    for scenario in project.scenarios:
        try:
            lines, _swaths = located_lines(scenario, block, project.bid.run_in_m)
        except PlanError:
            continue
        for line in lines:
            s0, s1 = line.swath_across_m()
            lo, hi = sorted((line.start_m, line.end_m))
            across = (min(s0, line.across_m), max(s1, line.across_m))
            if line.set == "A":
                min_x, max_x, min_y, max_y = min(min_x, across[0]), max(max_x, across[1]), min(min_y, lo), max(max_y, hi)
            else:
                min_y, max_y, min_x, max_x = min(min_y, across[0]), max(max_y, across[1]), min(min_x, lo), max(max_x, hi)
    pad = EXTENT_MARGIN * math.hypot(max_x - min_x, max_y - min_y)
    min_x, min_y, max_x, max_y = min_x - pad, min_y - pad, max_x + pad, max_y + pad
    t = np.linspace(0.0, 1.0, edge_points)
    x = np.concatenate([min_x + (max_x - min_x) * t, np.full(edge_points, max_x), max_x - (max_x - min_x) * t,
                        np.full(edge_points, min_x)])
    y = np.concatenate([np.full(edge_points, min_y), min_y + (max_y - min_y) * t, np.full(edge_points, max_y),
                        max_y - (max_y - min_y) * t])
    e, n = frame.to_en(x, y)
    return block.crs, np.asarray(e), np.asarray(n)


def scenario_terrain(project: Project, index: int, dem: DemSource, progress: Progress | None = None,
                     cancelled: Cancelled | None = None) -> TerrainResult:
    """σz and the masks of scenario ``index`` (0-based) over ``dem`` at the project's located block
    (`terrain.source.terrain_result`: by windows for a `DemFile`)."""
    if project.block is None:
        raise PlanError("project.block", None, "terrain needs a located block")
    if not 0 <= index < len(project.scenarios):
        raise PlanError("--scenario", index + 1, f"the project has {len(project.scenarios)} scenarios")
    return terrain_result(project.scenarios[index], project.block, dem, project.bid.run_in_m, progress, cancelled)


def result_key(path: Path, scenario: Any, block: Any, run_in_m: float) -> tuple:
    """What a scenario's result over the DEM at ``path`` depends on: the file (its path and modification
    time), the scenario, the located block and the run-in.  The window's cache and its child process key
    their results by it."""
    return (str(path), modified(path), scenario, block, run_in_m)


def evaluate_alone(path: Path, project: Project, progress: Progress | None = None,
                   cancelled: Cancelled | None = None) -> TerrainResult:
    """`terrain.source.terrain_result` of ``project``'s one scenario over the DEM at ``path`` (read once and
    shared: `shared_scenario_dem`), in the calling thread."""
    return scenario_terrain(project, 0, shared_scenario_dem(path, project), progress, cancelled)


Answer = Literal["result", "figures", "view"]
"""What an evaluation gives its caller: the whole `TerrainResult`; its `TerrainFigures` (the table's: in a
child process, the figures only; evaluated in the calling thread, the whole result, which costs nothing to
keep); or the terrain map's `TerrainViewData` (the result with its picture)."""


def terrain_answer(result: TerrainResult, project: Project, answer: Answer) -> Any:
    """``answer`` of ``result``, the evaluation of ``project``'s one scenario: made where the evaluation ran
    (the picture in the child process too: its CRS parse and transformer held the window's interpreter
    10–15 ms a map)."""
    if answer == "figures":
        return result.figures
    if answer == "view":
        assert project.block is not None
        return terrain_view_data(result, project.scenarios[0].required_sigma_z_m, project.block.frame)
    return result


def figures_of(answered: TerrainResult | TerrainFigures | TerrainViewData) -> TerrainFigures:
    """The figures in any `Answer`."""
    if isinstance(answered, TerrainFigures):
        return answered
    if isinstance(answered, TerrainViewData):
        return answered.result.figures
    return answered.figures


HOLD_LIMIT_S = 1.0
"""The longest the figures' worker waits for the views (`TerrainFigureCache.hold`)."""
HOLD_POLL_S = 0.005

PENDING = "…"
"""What `TerrainFigureCache.figures` returns while a scenario's figures are being computed."""

TerrainState = TerrainFigures | str | None
"""The terrain figures; None without terrain; `PENDING`; or why they cannot be computed (a message)."""


class TerrainFigureCache:
    """Each scenario's terrain figures (SPEC §12), computed one at a time in a background thread, cached by
    value (the DEM's path and modification time, the scenario, the block and the run-in).

    A DEM evaluation takes about half a second, too long for a table cell: `figures` answers at once
    (`PENDING` until the worker is done) and every callback in ``ready`` is then called from the worker
    thread.  The worker is a plain Python thread (pyproj crashed in reused Qt pool threads).
    """

    def __init__(self, size: int = 256) -> None:
        self._size = size
        self._results: OrderedDict[tuple, TerrainFigures | str] = OrderedDict()
        self._queue: list[tuple[tuple, Any, Any, Any, Path]] = []
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._dem: tuple[tuple[str, float], Dem] | None = None
        self._in_flight: set[tuple] = set()
        """Keys a caller of `compute` is computing (the Terrain map): not queued for the worker too."""
        self._working: tuple[tuple, threading.Event] | None = None
        """The key the worker is evaluating now, and an event set when it is done."""
        self._working_fraction = 0.0
        """How far the worker's evaluation is (0 … 1): shown by a `compute` waiting for it."""
        self._worked: tuple[tuple, TerrainResult] | None = None
        """The worker's last whole result, evaluated in this process: `compute` takes it rather than evaluate
        the same key again (with `processes` the worker asks the child for the figures only: a whole result
        of a DEM held whole can be 100 MB)."""
        self.ready: list[Callable[[], None]] = []
        """Called (from the worker thread, no arguments) each time a scenario's figures are ready."""
        self.processes = False
        """Evaluate in a child process (`terrain_process.lane`, shared by the worker and `compute`) rather
        than in the calling thread: the window's, whose UI thread must not share the interpreter with them."""
        self.hold: Callable[[], bool] = lambda: False
        """While this says True (the window's views are being drawn), the worker waits before its next
        scenario, at most `HOLD_LIMIT_S`: it shares the interpreter with the UI thread, and an edit's views
        come first."""

    def figures(self, project: Project, project_file: str | os.PathLike[str] | None, index: int) -> TerrainState:
        """Scenario ``index``'s terrain figures, or None (no terrain), `PENDING` or a message; never blocks."""
        path = terrain_path(project, project_file)
        if path is None or not 0 <= index < len(project.scenarios):
            return None
        scenario = project.scenarios[index]
        key = self._key(path, scenario, project)
        with self._lock:
            found = self._results.get(key)
            if found is not None:
                self._results.move_to_end(key)
                return found
            if key in self._in_flight:
                return PENDING
            if all(item[0] != key for item in self._queue):
                self._queue.append((key, scenario, project.block, project.bid, path))
            if self._thread is None:
                self._thread = threading.Thread(target=self._work, name="terrain-figures", daemon=True)
                self._thread.start()
        return PENDING

    def compute(self, project: Project, project_file: str | os.PathLike[str] | None, index: int,
                progress: Progress | None = None, cancelled: Cancelled | None = None) -> TerrainResult:
        """Scenario ``index``'s whole terrain result, for a caller that needs all of it (the window's map
        asks for `compute_view`), its figures kept for `figures`.  Raises what `evaluate_terrain` raises."""
        return self._compute(project, project_file, index, "result", progress, cancelled)

    def compute_view(self, project: Project, project_file: str | os.PathLike[str] | None, index: int,
                     progress: Progress | None = None, cancelled: Cancelled | None = None) -> TerrainViewData:
        """Scenario ``index``'s terrain map (`TerrainViewData`), for the Terrain map's worker, its figures kept
        for `figures`: one evaluation of the selected row over the DEM, not one for the map and another for
        the figures.  With `processes` the picture is made in the child as well."""
        return self._compute(project, project_file, index, "view", progress, cancelled)

    def _compute(self, project: Project, project_file: str | os.PathLike[str] | None, index: int, answer: Answer,
                 progress: Progress | None, cancelled: Cancelled | None) -> Any:
        path = terrain_path(project, project_file)
        if path is None or project.block is None:
            raise PlanError("project.block.terrain", None, "the project has no DEM")
        scenario = project.scenarios[index]
        key = self._key(path, scenario, project)
        alone = Project(name="", bid=project.bid, scenarios=[scenario], block=project.block)
        with self._lock:
            self._in_flight.add(key)
            self._queue = [item for item in self._queue if item[0] != key]
            working = self._working
        if working is not None and working[0] == key:  # the worker took this row first: wait for its result
            while not working[1].wait(0.05) and not (cancelled is not None and cancelled()):
                if progress is not None:  # the worker's progress, as the caller's own would be
                    progress(self._working_fraction)
            if cancelled is not None and cancelled():
                with self._lock:
                    self._in_flight.discard(key)
                raise TerrainCancelled()
            with self._lock:
                worked = self._worked
                if worked is not None and worked[0] == key:
                    self._in_flight.discard(key)
            if worked is not None and worked[0] == key:
                return terrain_answer(worked[1], alone, answer)
            # With `processes` the worker got the figures only: the child answers from the result it keeps.
            # The key stays in flight meanwhile, or the worker would send the child its next row first.
        stored = False
        try:
            answered = self._evaluate(path, alone, progress, cancelled, answer)
        except PlanError as error:
            self._store(key, error.message)
            stored = True
            raise
        else:
            self._store(key, figures_of(answered))
            stored = True
            return answered
        finally:
            with self._lock:
                self._in_flight.discard(key)
            if not stored:  # cancelled or failed: whoever was told PENDING asks again (and queues it)
                for callback in list(self.ready):
                    callback()

    def _note_progress(self, fraction: float) -> None:
        self._working_fraction = fraction  # a float's store is atomic: read by `compute`'s wait without the lock

    def _key(self, path: Path, scenario: Any, project: Project) -> tuple:
        return result_key(path, scenario, project.block, project.bid.run_in_m)

    def _store(self, key: tuple, outcome: TerrainFigures | str) -> None:
        with self._lock:
            self._results[key] = outcome
            if len(self._results) > self._size:
                self._results.popitem(last=False)
        for callback in list(self.ready):
            callback()

    def wait(self, timeout_s: float | None = None) -> bool:
        """Block until the worker is idle (tests, shutdown); False if it is still running after ``timeout_s``."""
        with self._lock:
            thread = self._thread
        if thread is not None:
            thread.join(timeout_s)
            return not thread.is_alive()
        return True

    def clear_queue(self) -> None:
        """Drop the scenarios waiting to be computed (the window is closing)."""
        with self._lock:
            self._queue.clear()

    def _work(self) -> None:
        while True:
            waited = 0.0
            # The views first; then a `compute` waiting (the map's row): with `processes` they share a lane.
            while waited < HOLD_LIMIT_S and (self.hold() or self._in_flight):
                time.sleep(HOLD_POLL_S)
                waited += HOLD_POLL_S
            with self._lock:
                if not self._queue:
                    self._thread = None
                    return
                key, scenario, block, bid, path = self._queue.pop(0)
                done = threading.Event()
                self._working = (key, done)
                self._working_fraction = 0.0
            outcome: TerrainFigures | str | None = None
            try:
                alone = Project(name="", bid=bid, scenarios=[scenario], block=block)
                answered = self._evaluate(path, alone, self._note_progress, lambda: self._map_waits(key),
                                          "figures" if self.processes else "result")
                outcome = figures_of(answered)
                if isinstance(answered, TerrainResult):
                    with self._lock:
                        self._worked = (key, answered)
            except TerrainCancelled:
                if self._map_waits(key):  # the map's row first (they share the lane), then this one again
                    with self._lock:
                        if all(item[0] != key for item in self._queue):
                            self._queue.insert(0, (key, scenario, block, bid, path))
                # else the lane was closed: the app is quitting
            except PlanError as error:
                outcome = error.message
            except Exception as error:  # noqa: BLE001 - a cell shows it; never lost in the thread
                outcome = f"{type(error).__name__}: {error}"
            finally:
                with self._lock:
                    self._working = None
                done.set()
            if outcome is not None:
                self._store(key, outcome)

    def _map_waits(self, key: tuple) -> bool:
        """A `compute` of another row is waiting (read from the worker without the lock: a set's size)."""
        return bool(self._in_flight) and key not in self._in_flight

    def _evaluate(self, path: Path, project: Project, progress: Progress | None = None,
                  cancelled: Cancelled | None = None, answer: Answer = "result") -> Any:
        """``answer`` of ``project``'s one scenario over the DEM at ``path``: in the child process when
        `processes`, else here."""
        if self.processes:
            from .terrain_process import TerrainProcessUnavailable, lane
            try:
                return lane().evaluate(path, project, progress, cancelled, answer)
            except TerrainProcessUnavailable:
                pass  # here, then: the same figures, the window's pauses longer (a child that died is reported)
        result = evaluate_alone(path, project, progress, cancelled)
        # Evaluated here, the whole result costs nothing to keep: the worker keeps it for a map waiting on it.
        return result if answer == "figures" else terrain_answer(result, project, answer)


def modified(path: Path) -> float:
    """The file's modification time (0 if it cannot be read): part of what a result is cached by."""
    try:
        return path.stat().st_mtime
    except OSError:
        return 0.0
