"""Cost of a scenario: the paper's relative cost (Table 1) and a bid in money.

Relative cost (Graham 1975, Table 1, generalised): normal stereo, two lines at
d = W/2, costs 1, half to collect and half to reduce.  Collection is
proportional to the flight lines flown per unit of block width, reduction to
the stereo models reduced per unit area.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .geometry import (
    ALL_PAIRS,
    OPPOSITE_SIDE,
    PARALLEL,
    RIGHT_ANGLE,
    SAME_SIDE,
    StereoGeometry,
    evaluation_region,
    lines_per_measurement,
)


@dataclass(frozen=True)
class RelativeCost:
    """Cost relative to normal stereo (n = 2, d = W/2), which is 1."""

    collection: float
    reduction: float

    @property
    def total(self) -> float:
        return self.collection + self.reduction


def images_reduced(geometry: StereoGeometry) -> int:
    """k of the reduction cost k/4: n images for "all", 2 for one pair."""
    if geometry.mode == PARALLEL and geometry.look == SAME_SIDE and geometry.reduction == ALL_PAIRS:
        return geometry.coverage
    return 2


def is_stacked(geometry: StereoGeometry) -> bool:
    """Two lines over one track at two altitudes (spacing 0)."""
    return geometry.mode == PARALLEL and geometry.look == SAME_SIDE and geometry.spacing_m == 0


def lines_per_block_width(geometry: StereoGeometry) -> float:
    """Flight lines needed per metre of block width, in steady state, 1/m.

    Same side, lines every d: 1/d.  Two lines stacked over one track, or an
    opposite-side facing pair, cover one region width w with two lines: 2/w.
    Right angle: 1/d in each of the two directions, 2/d.
    """
    if geometry.mode == RIGHT_ANGLE:
        return 2.0 / geometry.spacing_m
    if geometry.look == OPPOSITE_SIDE or is_stacked(geometry):
        return 2.0 / evaluation_region(geometry).width_m
    return 1.0 / geometry.spacing_m


def relative_cost(geometry: StereoGeometry) -> RelativeCost:
    """Relative collection and reduction cost (Graham 1975, Table 1 generalised).

    Collection = (W/4)·(lines per unit width), so W/(4d) for same-side lines
    every d, 0.5 for two lines stacked over one track, W/(2·w_region) for an
    opposite-side pair, W/(2d) for right angle.  Reduction = k/4 with k = n for
    "all" and 2 for "best-pair" and every two-line mode.  At d = W/n this is
    Table 1: n = 2, 3, 4 cost 1, 1.5, 2 (all data) and 1, 1.25, 1.5 (most
    accurate pair only).
    """
    collection = geometry.swath_m / 4.0 * lines_per_block_width(geometry)
    return RelativeCost(collection=collection, reduction=images_reduced(geometry) / 4.0)


@dataclass(frozen=True)
class BidInputs:
    """The project's bid inputs (all editable; defaults are placeholders to change)."""

    block_length_m: float = 100_000.0
    block_width_m: float = 60_000.0
    run_in_m: float = 10_000.0
    ground_speed_kmh: float = 650.0
    turn_time_min: float = 6.0
    transit_time_h: float = 4.0
    hourly_rate: float = 6_000.0
    mobilisation: float = 40_000.0
    reduction_rate_per_km2: float = 10.0
    contingency_pct: float = 10.0
    currency: str = "USD"


@dataclass(frozen=True)
class LineGroup:
    """``count`` flight lines of ``length_m`` each (before run-in)."""

    count: int
    length_m: float


@dataclass(frozen=True)
class BidCost:
    """A scenario's bid in money, with the quantities it is built from."""

    lines: int
    line_km: float
    flight_hours: float
    collection: float
    reduction: float
    contingency: float
    models_per_km2: float
    area_km2: float

    @property
    def total(self) -> float:
        return self.collection + self.reduction + self.contingency


CEIL_DECIMALS = 9


def lines_to_cover(extent_m: float, step_m: float) -> int:
    """⌈extent / step⌉ of the quotient rounded to `CEIL_DECIMALS` places.

    The rounding forgives float noise (4304.3 / 614.9 is 7.000000000000001,
    not a reason to fly an eighth line) and is what the workbook's
    ``ROUNDUP(ROUND(x, 9), 0)`` does, so the core and a spreadsheet agree.
    """
    return math.ceil(round(extent_m / step_m, CEIL_DECIMALS))


def flight_lines(geometry: StereoGeometry, bid: BidInputs) -> list[LineGroup]:
    """Flight lines that cover a block of ``L × B`` (lines run along L).

    Same side, n lines every d: ``⌈B/d⌉ + (n − 1)`` lines of length L.
    Two-line modes that cover one region width w per pair (stacked at two
    altitudes, opposite side): ``2·⌈B/w⌉``.  Right angle: ``⌈B/d⌉ + 1`` lines of
    length L and ``⌈L/d⌉ + 1`` of length B.
    """
    length, width = bid.block_length_m, bid.block_width_m
    if geometry.mode == RIGHT_ANGLE:
        d = geometry.spacing_m
        return [
            LineGroup(lines_to_cover(width, d) + 1, length),
            LineGroup(lines_to_cover(length, d) + 1, width),
        ]
    if geometry.look == OPPOSITE_SIDE or is_stacked(geometry):
        strip = evaluation_region(geometry).width_m
        return [LineGroup(2 * lines_to_cover(width, strip), length)]
    n = lines_per_measurement(geometry)
    return [LineGroup(lines_to_cover(width, geometry.spacing_m) + (n - 1), length)]


def bid_cost(geometry: StereoGeometry, bid: BidInputs) -> BidCost:
    """Money cost of flying and reducing the block with one scenario.

    - line-km = Σ lines × (length + run-in) / 1000;
    - flight hours = line-km / ground speed + lines × turn time + transit time;
    - collection = hours × hourly rate + mobilisation;
    - reduction = rate per km² per model × block area × k/2 models per km²
      (k images reduced, as in the relative cost);
    - contingency = contingency % of collection + reduction.
    """
    groups = flight_lines(geometry, bid)
    lines = sum(g.count for g in groups)
    line_km = sum(g.count * (g.length_m + bid.run_in_m) for g in groups) / 1000.0
    hours = line_km / bid.ground_speed_kmh + lines * bid.turn_time_min / 60.0 + bid.transit_time_h
    collection = hours * bid.hourly_rate + bid.mobilisation
    area_km2 = bid.block_length_m * bid.block_width_m / 1e6
    models = images_reduced(geometry) / 2.0
    reduction = bid.reduction_rate_per_km2 * area_km2 * models
    contingency = bid.contingency_pct / 100.0 * (collection + reduction)
    return BidCost(lines, line_km, hours, collection, reduction, contingency, models, area_km2)
