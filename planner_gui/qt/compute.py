"""Evaluate scenarios off the UI thread and prepare what the live views draw.

`prepare_view_data` runs in a worker thread: it calls the core (`evaluate`) and
turns the result into display-ready arrays (float32 image, contour polyline,
profile curves, plan layout).  It touches no Qt object, so it is safe there.
`AsyncEvaluator` runs at most one job at a time and keeps one pending request,
the latest: requests made while a job runs replace each other, and a finished
job whose generation is no longer the newest is dropped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from PySide6.QtCore import QObject, QThreadPool, Signal

from ..core.contour import contour_segments
from ..core.elevation_error import SOURCES, total_variance
from ..core.evaluation import DEFAULT_RESOLUTION, Evaluation, evaluate
from ..core.geometry import (
    BEST_PAIR,
    OPPOSITE_SIDE,
    RIGHT_ANGLE,
    evaluation_region,
    height_above_terrain,
    is_two_altitude,
    lines_per_measurement,
)
from ..project.scenario import Scenario

DEFAULT_GRID = 256
"""Samples per axis of a right-angle region."""
PARALLEL_SAMPLES_PER_GRID = 2
"""Parallel modes are 1-D: they get this many times the grid's samples across track."""
CONTOUR_GRID = 257
"""Samples per axis (edges included) the requirement contour is traced on; σz is smooth."""

_NICE_STEPS = (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)


def nice_ceiling(value: float) -> float:
    """The smallest of 1, 1.5, 2, 2.5, 3, 4, 5, 6, 8 × 10^k that is ≥ ``value`` (> 0)."""
    if not math.isfinite(value) or value <= 0:
        return 1.0
    decade = 10.0 ** math.floor(math.log10(value))
    for step in _NICE_STEPS:
        if step * decade >= value * (1 - 1e-12):
            return step * decade
    return 10.0 * decade


@dataclass(frozen=True)
class FlightLine:
    """One flight line as drawn in the plan view (ground coordinates in km).

    ``axis`` is ``"y"`` for a line flown along y at across-track position
    ``position_km`` (all parallel lines, and the first right-angle set) and
    ``"x"`` for a line flown along x at ``y = position_km``.  ``look`` is +1 or
    −1: the direction of increasing or decreasing across-track coordinate.
    """

    label: str
    axis: str
    position_km: float
    look: int
    altitude_km: float
    swath_km: tuple[float, float]
    reduced: bool = True
    """False for a line flown but left out of the reduction ("best-pair" keeps lines 1 and n)."""


@dataclass(frozen=True)
class PlanLayout:
    """Flight lines, swaths and the evaluation region, to scale (km)."""

    lines: tuple[FlightLine, ...]
    region_x_km: tuple[float, float]
    region_y_km: tuple[float, float]
    terrain_km: float
    right_angle: bool


@dataclass(frozen=True)
class ProfileData:
    """σz along one line across the region: per source and the total (m)."""

    distance_km: np.ndarray
    total_m: np.ndarray
    sources_m: dict[str, np.ndarray]
    axis_label: str


@dataclass(frozen=True)
class ViewData:
    """Everything the live views draw for one scenario, ready to hand to Qt.

    Attributes
    ----------
    image : ndarray, shape (rows, N), float32, C-contiguous
        σz (m) as shown: rows follow y (right angle) or along-track (parallel:
        one row, stretched), columns follow the across-track ground range.
        Cells with no stereo geometry (NaN in the core) hold ``levels[1]``, the
        colour of the worst error; ``no_geometry`` marks them and the hover says so.
    rect_km : (x0, y0, width, height)
        Where the image lies in plan coordinates, km.
    contour_km : (x, y) arrays
        The σz = requirement line, NaN-separated pieces, km.
    statistics : Evaluation
        The region's statistics (mean, extremes, LE90, shares, budget) at the
        core's ``DEFAULT_RESOLUTION``, as the table, ``evaluate`` and the bid
        workbook give them; the view resolution changes only the pictures.
    """

    generation: int
    scenario: Scenario
    resolution: int
    evaluation: Evaluation
    image: np.ndarray
    no_geometry: np.ndarray
    rect_km: tuple[float, float, float, float]
    levels: tuple[float, float]
    contour_km: tuple[np.ndarray, np.ndarray]
    profile: ProfileData
    plan: PlanLayout
    statistics: Evaluation


def resolution_for(scenario: Scenario, grid: int) -> int:
    """The ``evaluate`` resolution the views use for ``scenario`` at ``grid``."""
    return grid if scenario.mode == RIGHT_ANGLE else PARALLEL_SAMPLES_PER_GRID * grid


StatisticsSource = Callable[[Scenario], Evaluation]
"""Gives ``evaluate(scenario, DEFAULT_RESOLUTION)``, e.g. from the table's cache (thread-safe)."""


def prepare_view_data(scenario: Scenario, grid: int = DEFAULT_GRID, generation: int = 0,
                      statistics_source: StatisticsSource | None = None) -> ViewData:
    """Evaluate ``scenario`` and build the arrays every view draws.

    Thread-safe (no Qt objects); all numbers come from `planner_gui.core`.  The
    summary statistics come from ``statistics_source`` when given (the table has
    usually computed them already), else from the view's own evaluation when its
    resolution is the standard one, else from a separate standard evaluation.
    """
    resolution = resolution_for(scenario, grid)
    if statistics_source is not None:
        statistics = statistics_source(scenario)
        evaluation = statistics if resolution == DEFAULT_RESOLUTION else evaluate(scenario, resolution)
    else:
        evaluation = evaluate(scenario, resolution)
        statistics = evaluation if resolution == DEFAULT_RESOLUTION else evaluate(scenario, DEFAULT_RESOLUTION)
    region = evaluation_region(scenario)
    x0, width = region.start_m / 1000.0, region.width_m / 1000.0
    sigma = evaluation.sigma_z_m
    finite_max = evaluation.max_sigma_z_m
    top = finite_max if math.isfinite(finite_max) else scenario.required_sigma_z_m
    levels = (0.0, nice_ceiling(max(top, scenario.required_sigma_z_m)))
    shown = sigma if evaluation.is_2d else sigma[np.newaxis, :]
    no_geometry = ~np.isfinite(shown)
    image = np.ascontiguousarray(shown, dtype=np.float32)
    if no_geometry.any():
        image[no_geometry] = levels[1]
    # Parallel: the strip is as long along track as the region is wide (a square, to scale).
    rect = (x0, x0 if evaluation.is_2d else 0.0, width, width)
    if evaluation.is_2d:
        contour = _contour_2d(evaluation, scenario, region)
    else:
        contour = _contour_strip(evaluation, scenario.required_sigma_z_m, width)
    return ViewData(
        generation=generation,
        scenario=scenario,
        resolution=resolution,
        evaluation=evaluation,
        image=image,
        no_geometry=no_geometry,
        rect_km=rect,
        levels=levels,
        contour_km=contour,
        profile=_profile(evaluation),
        plan=plan_layout(scenario),
        statistics=statistics,
    )


def _contour_2d(evaluation: Evaluation, scenario: Scenario, region) -> tuple[np.ndarray, np.ndarray]:
    # Traced on its own grid that includes the region's edges, so the line reaches them.
    axis_m = np.linspace(region.start_m, region.stop_m, CONTOUR_GRID)
    field_m = np.sqrt(total_variance(evaluation.variances_at(axis_m, axis_m[:, None])))
    field_m = np.broadcast_to(field_m, (len(axis_m), len(axis_m)))
    axis_km = axis_m / 1000.0
    return contour_segments(field_m, scenario.required_sigma_z_m, axis_km, axis_km)


def _contour_strip(evaluation: Evaluation, level: float, length_km: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertical lines across the strip where the 1-D σz crosses ``level``."""
    x_km = evaluation.x_m / 1000.0
    above = evaluation.sigma_z_m - level
    xs: list[float] = []
    ys: list[float] = []
    for i in np.flatnonzero(np.sign(above[:-1]) * np.sign(above[1:]) < 0):
        t = above[i] / (above[i] - above[i + 1])
        crossing = x_km[i] + t * (x_km[i + 1] - x_km[i])
        xs += [crossing, crossing, math.nan]
        ys += [0.0, length_km, math.nan]
    return np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)


def _profile(evaluation: Evaluation) -> ProfileData:
    x = evaluation.x_m
    if evaluation.is_2d:
        mid = len(evaluation.y_m) // 2
        y_mid = evaluation.y_m[mid]
        variances = evaluation.variances_at(x, np.array([[y_mid]]))
        total = evaluation.sigma_z_m[mid]
        label = f"x, from nearest set-A line (km), at y = {y_mid / 1000:.1f} km"
    else:
        variances = evaluation.variances_at(x, None)
        total = evaluation.sigma_z_m
        label = "G, ground range from line 1 (km)"  # as the heatmap: line 1 is where x = 0
    sources = {}
    for source in SOURCES:
        variance = np.asarray(variances[source], dtype=float)
        shape = np.broadcast_shapes(variance.shape, x.shape)
        sources[source] = np.sqrt(np.broadcast_to(variance, shape)).ravel()
    return ProfileData(x / 1000.0, np.asarray(total, dtype=float), sources, label)


def plan_layout(scenario: Scenario) -> PlanLayout:
    """Flight lines, swaths and region of a scenario in plan view, km.

    Parallel: line 1 (nearest the region) flies along y at x = 0 and looks
    toward +x; same-side line k + 1 is k·d farther on the far side (x = −k·d);
    an opposite-side line 2 is at x = d looking toward −x.  Right angle: two
    lines of each set, d apart, crossing at the origin, looking toward +x / +y.
    """
    s = scenario
    km = 1 / 1000.0
    near, swath, d = s.near_range_m * km, s.swath_m * km, s.spacing_m * km
    h1, h2 = (h * km for h in height_above_terrain(s))
    terrain = s.terrain_m * km
    region = evaluation_region(s)
    rx = (region.start_m * km, region.stop_m * km)
    lines: list[FlightLine] = []
    if s.mode == RIGHT_ANGLE:
        altitude = h1 + terrain
        for set_name, axis in (("A", "y"), ("B", "x")):
            for i in range(2):
                swath_km = (i * d + near, i * d + near + swath)
                lines.append(FlightLine(f"{set_name}{i + 1}", axis, i * d, +1, altitude, swath_km))
        return PlanLayout(tuple(lines), rx, rx, terrain, True)
    if s.look == OPPOSITE_SIDE:
        lines.append(FlightLine("line 1", "y", 0.0, +1, h1 + terrain, (near, near + swath)))
        lines.append(FlightLine("line 2", "y", d, -1, h2 + terrain, (d - near - swath, d - near)))
    else:
        n = lines_per_measurement(s)
        for k in range(n):
            altitude = h2 + terrain if (k == 1 and is_two_altitude(s)) else h1 + terrain
            reduced = s.reduction != BEST_PAIR or k in (0, n - 1)
            lines.append(FlightLine(f"line {k + 1}", "y", -k * d, +1, altitude,
                                    (-k * d + near, -k * d + near + swath), reduced))
    lo = min(min(*line.swath_km, line.position_km) for line in lines)
    hi = max(max(line.swath_km) for line in lines)
    # The along-track length shown is arbitrary: short, so the plan fits a wide, low plot.
    return PlanLayout(tuple(lines), rx, (0.0, 0.22 * (hi - lo)), terrain, False)


class _Relay(QObject):
    """Carries a worker's result to the UI thread (a queued signal)."""

    finished = Signal(int, object)


class AsyncEvaluator(QObject):
    """Prepare `ViewData` in a worker thread; the latest request wins.

    Signals
    -------
    ready(ViewData)
        The newest request's data (stale generations are never emitted).
    failed(int, str)
        The newest request raised; generation and message.
    """

    ready = Signal(object)
    failed = Signal(int, str)

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        # The pool is created before the relay, so Qt destroys it first and waits for its job.
        self._pool = QThreadPool(self)
        self._pool.setMaxThreadCount(1)
        self._relay = _Relay(self)
        self._relay.finished.connect(self._on_finished)
        self._generation = 0
        self._pending: tuple[int, Scenario, int] | None = None
        self._busy = False
        self.statistics_source: StatisticsSource | None = None
        """Where the summary statistics come from (see `prepare_view_data`)."""
        self.dropped = 0
        """How many finished results were dropped as stale (for tests and the benchmark)."""

    @property
    def generation(self) -> int:
        """The newest request's generation number."""
        return self._generation

    def request(self, scenario: Scenario, grid: int = DEFAULT_GRID) -> int:
        """Ask for ``scenario``'s view data; returns the request's generation."""
        self._generation += 1
        self._pending = (self._generation, scenario, grid)
        if not self._busy:
            self._start_pending()
        return self._generation

    def cancel(self) -> None:
        """Forget the pending request and drop whatever is running."""
        self._generation += 1
        self._pending = None

    def wait(self, msecs: int = -1) -> bool:
        """Block until the worker is idle (shutdown, tests)."""
        return self._pool.waitForDone(msecs)

    def _start_pending(self) -> None:
        assert self._pending is not None
        generation, scenario, grid = self._pending
        self._pending = None
        self._busy = True
        relay = self._relay

        def job() -> None:
            try:
                result: object = prepare_view_data(scenario, grid, generation, self.statistics_source)
            except Exception as exc:  # noqa: BLE001 - reported to the UI, never lost in the thread
                result = exc
            relay.finished.emit(generation, result)

        self._pool.start(job)

    def _on_finished(self, generation: int, result: object) -> None:
        self._busy = False
        if self._pending is not None:
            self._start_pending()
        if generation != self._generation:
            self.dropped += 1
            return
        if isinstance(result, BaseException):
            self.failed.emit(generation, f"{type(result).__name__}: {result}")
        else:
            self.ready.emit(result)
