"""The job's lines placed on the Earth and flown in sorties from the base (SPEC §17).

Each block's lines come from `geo.layout.located_lines` in the block's flying order; a one-sided antenna
flies a line that would look the other way in the other direction.  Turns between lines of one block are
Dubins paths in the block's planning CRS (`core.turns`), flown at the true airspeed; ferries (base to a
line, between blocks, back to the base) follow the great circle on the WGS 84 ellipsoid at the ferry
speed through the air; lines, turns and ferries are flown at the ground speed of the wind triangle along
their track (`core.wind`).  The greedy
rule and the days are `core.sorties`; a shorter order of the lines and of the blocks than the file's is
looked for (`core.flying_order`) and flown when it saves flight hours.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from ..core.flying_order import EXACT_LINES, shorter_order
from ..core.plan import FlightLine
from ..core.plan_error import PlanError
from ..core.sorties import (Aircraft, DayRule, JobDays, Link, Sortie, TimedLine, Wind, assign_days,
                            ground_speed_kmh, job_days, plan_sorties)
from ..core.turns import dubins_path, turn_radius_m
from ..core.wind import along_bearings_h, dubins_h
from .layout import located_lines
from .located import LocatedBlock

if TYPE_CHECKING:
    from pyproj import Geod


@functools.lru_cache(maxsize=1)
def geod() -> "Geod":
    """The WGS 84 ellipsoid's geodesics, made on first use: a project without a job never imports pyproj
    (issue 24, item 14)."""
    from pyproj import Geod

    return Geod(ellps="WGS84")


def __getattr__(name: str) -> Any:
    if name == "GEOD":  # the name other modules import
        return geod()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


ORDER_GAIN_H = 1e-6
"""Flight hours (3.6 ms) an order must save to be flown instead of the file's (float noise is not a gain)."""


@dataclass(frozen=True)
class Base:
    """The base airport: a name and WGS 84 longitude/latitude (°)."""

    name: str
    lon: float
    lat: float


@dataclass(frozen=True)
class JobBlock:
    """One block of the job: its name, where it is and the scenario flown on it."""

    name: str
    located: LocatedBlock
    scenario: Any


@dataclass(frozen=True)
class FlownLine:
    """A line as flown: its block, its number in the block's flying order, the line itself (turned round
    where the antenna needs it), and its points as WGS 84 (lon, lat): run-in start, imaging start, imaging
    end, run-out end; with its grid bearings (° in the planning CRS) on entry and its true track (°)."""

    block: str
    line: int
    flight_line: FlightLine
    entry_lonlat: tuple[float, float]
    start_lonlat: tuple[float, float]
    end_lonlat: tuple[float, float]
    exit_lonlat: tuple[float, float]
    entry_en: tuple[float, float, float]
    exit_en: tuple[float, float, float]
    track_deg: float
    ground_speed_kmh: float


@dataclass(frozen=True)
class SortiePlan:
    """The job flown: every line in flying order, the links between them, the dated sorties, the days."""

    base: Base
    lines: tuple[FlownLine, ...]
    links: tuple[Link, ...]
    sorties: tuple[Sortie, ...]
    days: JobDays
    turn_radius_m: float
    order: str = "file"
    """``"file"``: the blocks in the file's order, each block's lines in the plan's; ``"shorter"``: an order
    with fewer flight hours was found (`plan_job`)."""
    file_order_hours: float = math.nan
    """The flight hours of the file's order (the saving is these less ``flight_hours``)."""
    wind: Wind = Wind()
    """The wind the ferries, turns and lines were timed in."""

    @property
    def flight_hours(self) -> float:
        return sum(s.flight_h for s in self.sorties)

    @property
    def ferry_hours(self) -> float:
        return sum(s.ferry_h for s in self.sorties)

    @property
    def turn_hours(self) -> float:
        return sum(s.turns_h for s in self.sorties)

    @property
    def on_line_hours(self) -> float:
        return sum(s.on_line_h for s in self.sorties)


def great_circle_m(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Geodesic distance on WGS 84 between two (lon, lat) points (m)."""
    return float(geod().inv(a[0], a[1], b[0], b[1])[2])


FERRY_PIECE_M = 200_000.0
"""The longest piece of a ferry integrated at once (the great circle's azimuth turns along it)."""


def ferry_hours(a: tuple[float, float], b: tuple[float, float], speed_kmh: float, wind: Wind) -> float:
    """Hours of the great circle from ``a`` to ``b`` (lon, lat) at ``speed_kmh`` through the air, each point
    at the ground speed of the wind triangle along the great circle's azimuth there (`core.wind`)."""
    azimuth, _back, distance = geod().inv(a[0], a[1], b[0], b[1])
    if wind.speed_kmh == 0 or distance == 0:
        return float(distance) / 1000.0 / speed_kmh

    def bearings(along):
        count = len(along)
        _lon, _lat, back = geod().fwd([a[0]] * count, [a[1]] * count, [azimuth] * count, list(along))
        return np.radians(np.asarray(back) + 180.0)

    return along_bearings_h(float(distance), bearings, speed_kmh, wind, max(1, math.ceil(distance / FERRY_PIECE_M)))


def as_flown(line: FlightLine, look_sides: str) -> FlightLine:
    """``line``, turned round when the antenna looks only to one side and this line would look the other."""
    if look_sides == "both" or line.look == look_sides:
        return line
    return replace(line, start_m=line.end_m, end_m=line.start_m, look=look_sides,
                   run_in_m=line.run_out_m, run_out_m=line.run_in_m)


def _grid_bearing_deg(line: FlightLine, heading_deg: float) -> float:
    """The grid bearing the line is flown on (block y is the heading, block x 90° to its right)."""
    if line.set == "A":
        return (heading_deg + (0.0 if line.direction > 0 else 180.0)) % 360.0
    return (heading_deg + (90.0 if line.direction > 0 else 270.0)) % 360.0


def _along_points(line: FlightLine) -> list[tuple[float, float]]:
    """Block (x, y) of run-in start, imaging start, imaging end, run-out end."""
    d = line.direction
    along = [line.start_m - d * line.run_in_m, line.start_m, line.end_m, line.end_m + d * line.run_out_m]
    if line.set == "A":
        return [(line.across_m, a) for a in along]
    return [(a, line.across_m) for a in along]


def flown_lines(block: JobBlock, aircraft: Aircraft, wind: Wind, run_in_m: float) -> list[FlownLine]:
    """The block's lines as flown, in its flying order (numbers from 1)."""
    frame = block.located.frame
    lines, _swaths = located_lines(block.scenario, block.located, run_in_m)
    result = []
    for line in lines:
        line = as_flown(line, aircraft.look_sides)
        xs, ys = zip(*_along_points(line))
        east, north = frame.to_en(list(xs), list(ys))
        lon, lat = frame.to_lonlat(list(xs), list(ys))
        points = [(float(lon[k]), float(lat[k])) for k in range(4)]
        bearing = math.radians(_grid_bearing_deg(line, block.located.heading_deg))
        track = float(geod().inv(*points[1], *points[2])[0]) % 360.0 if line.length_m > 0 else math.degrees(bearing)
        result.append(FlownLine(
            block.name, line.number, line, points[0], points[1], points[2], points[3],
            (float(east[0]), float(north[0]), bearing), (float(east[3]), float(north[3]), bearing),
            track, ground_speed_kmh(aircraft.true_airspeed_kmh, track, wind)))
    return result


def turned_round(flown: FlownLine, wind: Wind, true_airspeed_kmh: float) -> FlownLine:
    """``flown`` flown the other way: entered at its old exit, looking to the other side of the track (the
    same ground: an antenna that looks both ways)."""
    line = flown.flight_line
    other = "left" if line.look == "right" else "right"
    line = replace(line, start_m=line.end_m, end_m=line.start_m, look=other, run_in_m=line.run_out_m,
                   run_out_m=line.run_in_m)
    entry = (flown.exit_en[0], flown.exit_en[1], (flown.exit_en[2] + math.pi) % (2 * math.pi))
    leave = (flown.entry_en[0], flown.entry_en[1], (flown.entry_en[2] + math.pi) % (2 * math.pi))
    track = (flown.track_deg + 180.0) % 360.0 if line.length_m <= 0 else \
        float(geod().inv(*flown.end_lonlat, *flown.start_lonlat)[0]) % 360.0
    return FlownLine(flown.block, flown.line, line, flown.exit_lonlat, flown.end_lonlat, flown.start_lonlat,
                     flown.entry_lonlat, entry, leave, track, ground_speed_kmh(true_airspeed_kmh, track, wind))


MAX_ORDERED_LINES = 150
"""A block of more lines keeps its planned order (the search's cost matrix grows as the square)."""
MAX_PERMUTED_BLOCKS = 6
"""Up to this many blocks every block order is tried; beyond, the file's and the nearest-neighbour order."""


class _Timing:
    """Hours of the job's legs, each computed once: ferries from and to the base, lines, turns, transfers."""

    def __init__(self, base: Base, aircraft: Aircraft, radius_m: float, wind: Wind):
        self.home = (base.lon, base.lat)
        self.aircraft = aircraft
        self.radius_m = radius_m
        self.wind = wind
        # By the lines' identities: every block order tried reuses its blocks' lines and turns.
        self._timed: dict[int, tuple[FlownLine, TimedLine]] = {}
        self._links: dict[tuple[int, int], tuple[FlownLine, FlownLine, Link]] = {}

    def ferry_h(self, a: tuple[float, float], b: tuple[float, float]) -> float:
        return ferry_hours(a, b, self.aircraft.ferry_speed_kmh, self.wind)

    def timed(self, f: FlownLine) -> TimedLine:
        found = self._timed.get(id(f))
        if found is None:
            found = self._timed[id(f)] = (f, TimedLine(
                f.block, f.line, self.ferry_h(self.home, f.entry_lonlat),
                f.flight_line.flown_m / 1000.0 / f.ground_speed_kmh, self.ferry_h(f.exit_lonlat, self.home)))
        return found[1]

    def link(self, before: FlownLine, after: FlownLine) -> Link:
        found = self._links.get((id(before), id(after)))
        if found is None:  # the lines are kept with it: their identities stay theirs
            found = self._links[(id(before), id(after))] = (before, after, self._link(before, after))
        return found[2]

    def _link(self, before: FlownLine, after: FlownLine) -> Link:
        if before.block == after.block:
            path = dubins_path(before.exit_en, after.entry_en, self.radius_m)
            # The path is in the planning CRS: its bearings are grid bearings, the line's track the true one.
            true_bearing = math.radians(before.track_deg)
            return Link("turn", dubins_h(true_bearing, path, self.aircraft.true_airspeed_kmh, self.wind))
        return Link("ferry", self.ferry_h(before.exit_lonlat, after.entry_lonlat))

    def still_air_turn(self, before: FlownLine, after: FlownLine) -> Link:
        """A turn within a block as `link` times it without wind."""
        path = dubins_path(before.exit_en, after.entry_en, self.radius_m)
        return Link("turn", path.length_m / 1000.0 / self.aircraft.true_airspeed_kmh)


@functools.lru_cache(maxsize=64)
def _flown_block(block: JobBlock, base: Base, aircraft: Aircraft, wind: Wind, run_in_m: float, ordered: bool
                 ) -> tuple[tuple[FlownLine, ...], tuple[FlownLine, ...]]:
    """A block's lines as planned and, when ``ordered``, in the shortest order found (else the planned
    again); kept for the next plan of the same block (the job search and the table price one block's
    plans in many jobs)."""
    lines = flown_lines(block, aircraft, wind, run_in_m)
    if not ordered:
        return tuple(lines), tuple(lines)
    radius = turn_radius_m(aircraft.true_airspeed_kmh, aircraft.bank_deg)
    path = _block_path(lines, _Timing(base, aircraft, radius, wind), wind, aircraft.look_sides == "both")
    return tuple(lines), tuple(path)


def _block_path(lines: list[FlownLine], timing: _Timing, wind: Wind, reversible: bool) -> list[FlownLine]:
    """The block's lines in the shortest order found from the base and back (`core.flying_order`)."""
    if len(lines) > MAX_ORDERED_LINES:
        return lines
    nodes: list[FlownLine] = []
    for flown in lines:
        nodes += [flown, turned_round(flown, wind, timing.aircraft.true_airspeed_kmh) if reversible else flown]
    timed = [timing.timed(f) for f in nodes]
    # Each leg carries the line it leads to (a line's hours differ by direction in a wind).  Beyond the exact
    # search's size the turns are ranked in still air (the wind's quadrature on every pair would dominate);
    # the order is then timed in the wind like any other.
    start = [t.ferry_in_h + t.on_line_h for t in timed]
    end = [t.ferry_back_h for t in timed]
    turn_h = timing.link if len(lines) <= EXACT_LINES else timing.still_air_turn
    cost = [[turn_h(a, b).hours + timed[k].on_line_h if a.line != b.line else math.inf
             for k, b in enumerate(nodes)] for a in nodes]
    order = shorter_order([2 * k for k in range(len(lines))], cost, start, end, reversible)
    return [nodes[node] for node in order]


def _block_orders(paths: list[list[FlownLine]], timing: _Timing) -> list[tuple[int, ...]]:
    """The block orders tried: every one up to ``MAX_PERMUTED_BLOCKS`` blocks, else the file's and the
    nearest neighbour's from the base."""
    count = len(paths)
    if count <= MAX_PERMUTED_BLOCKS:
        return list(itertools.permutations(range(count)))
    order, here, left = [], timing.home, set(range(count))
    while left:
        following = min(left, key=lambda b: (great_circle_m(here, paths[b][0].entry_lonlat), b))
        order.append(following)
        left.discard(following)
        here = paths[following][-1].exit_lonlat
    return [tuple(range(count)), tuple(order)]


def _flown_in_sorties(lines: list[FlownLine], timing: _Timing) -> tuple[list[Link], list[Sortie]]:
    links = [timing.link(a, b) for a, b in zip(lines, lines[1:])]
    return links, plan_sorties([timing.timed(f) for f in lines], links, timing.aircraft)


class SortiesCancelled(Exception):
    """`plan_job`'s ``cancelled()`` returned True."""


def plan_job(blocks: list[JobBlock], base: Base, aircraft: Aircraft, days: DayRule, wind: Wind,
             run_in_m: float, crew_people: float, order: str = "shortest",
             progress: Callable[[float], None] | None = None,
             cancelled: Callable[[], bool] | None = None) -> SortiePlan:
    """The job's sorties and days (see the module's docstring).

    ``order``: ``"file"`` flies the blocks in the file's order, each block's lines in the plan's flying
    order; ``"shortest"`` (the default) also tries each block's lines in the shortest order found
    (`core.flying_order`, lines turned round where the antenna looks both ways) and the blocks in every
    order (up to ``MAX_PERMUTED_BLOCKS``), and flies the one with the fewest flight hours once cut into
    sorties — the file's order when none is shorter (``SortiePlan.order`` says which).

    ``progress`` is called with the share done (0–1) after each block and each block order tried;
    ``cancelled`` is asked as often, and True stops with `SortiesCancelled`.

    Raises
    ------
    PlanError
        A line that no sortie can fly (`core.sorties.plan_sorties`).
    SortiesCancelled
        ``cancelled()`` returned True.
    """
    report = progress or (lambda share: None)
    stop = cancelled or (lambda: False)

    def step(share: float) -> None:
        if stop():
            raise SortiesCancelled()
        report(share)

    radius = turn_radius_m(aircraft.true_airspeed_kmh, aircraft.bank_deg)
    timing = _Timing(base, aircraft, radius, wind)
    per_block, paths = [], []
    for number, block in enumerate(blocks):
        lines, path = _flown_block(block, base, aircraft, wind, run_in_m, order == "shortest")
        per_block.append(list(lines))
        paths.append(list(path))
        step(0.8 * (number + 1) / len(blocks))
    planned = [f for lines in per_block for f in lines]
    links, sorties = _flown_in_sorties(planned, timing)  # the file's order: its refusal is the one raised
    chosen, chosen_hours = (planned, links, sorties), sum(s.flight_h for s in sorties)
    planned_hours = chosen_hours
    if order == "shortest":
        orders = _block_orders(paths, timing)
        for number, block_order in enumerate(orders):
            if number % 24 == 0:
                step(0.8 + 0.2 * number / len(orders))
            lines = [f for b in block_order for f in paths[b]]
            try:
                links, sorties = _flown_in_sorties(lines, timing)
            except PlanError:
                continue
            hours = sum(s.flight_h for s in sorties)
            if hours < chosen_hours - ORDER_GAIN_H:
                chosen, chosen_hours = (lines, links, sorties), hours
    lines, links, sorties = chosen
    report(1.0)
    sorties = assign_days(sorties, days)
    which = "file" if lines is planned else "shorter"
    return SortiePlan(base, tuple(lines), tuple(links), tuple(sorties), job_days(sorties, days, crew_people),
                      radius, which, planned_hours, wind)
