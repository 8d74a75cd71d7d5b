"""Cost of a scenario: the paper's relative cost (Table 1) and a bid in money.

Relative cost (Graham 1975, Table 1, generalised): normal stereo, two lines at
d = W/2, costs 1, half to collect and half to reduce.  Collection is
proportional to the flight lines flown per unit of block width, reduction to
the stereo models reduced per unit area.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .geometry import StereoGeometry
from .modes import viewing_mode
from .plan import CEIL_DECIMALS, Block, BlockPlan, lines_to_cover, plan_totals

__all__ = ["CEIL_DECIMALS", "lines_to_cover"]


@dataclass(frozen=True)
class RelativeCost:
    """Cost relative to normal stereo (n = 2, d = W/2), which is 1."""

    collection: float
    reduction: float

    @property
    def total(self) -> float:
        return self.collection + self.reduction


def images_reduced(geometry: StereoGeometry) -> int:
    """k of the reduction cost k/4: n images for "all", 2 for one pair (the mode decides)."""
    return viewing_mode(geometry).images_reduced(geometry)


def relative_cost(geometry: StereoGeometry) -> RelativeCost:
    """Relative collection and reduction cost (Graham 1975, Table 1 generalised).

    Collection = (W/4)·(lines per unit width), so W/(4d) for same-side lines
    every d, 0.5 for two lines stacked over one track, W/(2·w_region) for an
    opposite-side pair, W/(2d) for right angle.  Reduction = k/4 with k = n for
    "all" and 2 for "best-pair" and every two-line mode.  At d = W/n this is
    Table 1: n = 2, 3, 4 cost 1, 1.5, 2 (all data) and 1, 1.25, 1.5 (most
    accurate pair only).
    """
    mode = viewing_mode(geometry)
    collection = geometry.swath_m / 4.0 * mode.lines_per_block_width(geometry)
    return RelativeCost(collection=collection, reduction=mode.images_reduced(geometry) / 4.0)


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

    @property
    def block(self) -> Block:
        """The unlocated block the lines are laid over."""
        return Block(self.block_length_m, self.block_width_m, self.run_in_m)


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


def block_plan(geometry: StereoGeometry, bid: BidInputs) -> BlockPlan:
    """Every flight line of ``geometry`` over the project's block (the mode lays them out)."""
    return viewing_mode(geometry).layout(geometry, bid.block)


def bid_cost(geometry: StereoGeometry, bid: BidInputs, totals: tuple[int, float] | None = None,
             area_km2: float | None = None) -> BidCost:
    """Money cost of flying and reducing the block with one scenario.

    - lines and line-km: the mode's line sets, the rule its `block_plan` lays
      out (counted here without building every line), or ``totals`` (lines,
      line-km) of a plan laid over a located polygon;
    - line-km = Σ lines × (length + run-in) / 1000;
    - flight hours = line-km / ground speed + lines × turn time + transit time;
    - collection = hours × hourly rate + mobilisation;
    - reduction = rate per km² per model × block area (``area_km2``, or L × B)
      × k/2 models per km² (k images reduced, as in the relative cost);
    - contingency = contingency % of collection + reduction.
    """
    if totals is None:
        totals = plan_totals(viewing_mode(geometry).line_sets(geometry), bid.block)
    lines, line_km = totals
    hours = line_km / bid.ground_speed_kmh + lines * bid.turn_time_min / 60.0 + bid.transit_time_h
    collection = hours * bid.hourly_rate + bid.mobilisation
    if area_km2 is None:
        area_km2 = bid.block.area_km2
    models = images_reduced(geometry) / 2.0
    reduction = bid.reduction_rate_per_km2 * area_km2 * models
    contingency = bid.contingency_pct / 100.0 * (collection + reduction)
    return BidCost(lines, line_km, hours, collection, reduction, contingency, models, area_km2)
