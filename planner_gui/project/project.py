"""A project: its name, the bid inputs and the scenarios, in table order."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from ..core.cost import BidInputs
from ..core.plan_error import PlanError
from . import fields as check
from .scenario import Scenario

BID_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(BidInputs))

# Label, unit and the least value for each number of the bid (the UI and the workbook use these).
BID_FIELD_INFO: dict[str, tuple[str, str, float]] = {
    "block_length_m": ("Block length (along the lines)", "m", 1.0),
    "block_width_m": ("Block width (across the lines)", "m", 1.0),
    "run_in_m": ("Run-in + run-out per line", "m", 0.0),
    "ground_speed_kmh": ("Ground speed", "km/h", 1.0),
    "turn_time_min": ("Turn time per line", "min", 0.0),
    "transit_time_h": ("Transit (ferry) time", "h", 0.0),
    "hourly_rate": ("Aircraft hourly rate", "money/h", 0.0),
    "mobilisation": ("Mobilisation", "money", 0.0),
    "reduction_rate_per_km2": ("Data reduction rate per km² per stereo model", "money/km²", 0.0),
    "contingency_pct": ("Contingency", "%", 0.0),
}
MAX_CONTINGENCY_PCT = 100.0
# Far beyond any real bid, and small enough that every total stays finite.
BID_FIELD_MAX: dict[str, float] = {
    "block_length_m": 10_000_000.0,
    "block_width_m": 10_000_000.0,
    "run_in_m": 1_000_000.0,
    "ground_speed_kmh": 5_000.0,
    "turn_time_min": 10_000.0,
    "transit_time_h": 10_000.0,
    "hourly_rate": 1e9,
    "mobilisation": 1e12,
    "reduction_rate_per_km2": 1e9,
    "contingency_pct": MAX_CONTINGENCY_PCT,
}


def validate_bid(bid: BidInputs) -> BidInputs:
    """The bid inputs normalised to floats; `PlanError` for the first bad one."""
    values: dict[str, Any] = {}
    for name, (_label, unit, least) in BID_FIELD_INFO.items():
        number = check.finite_number(name, getattr(bid, name))
        if number < least:
            raise PlanError(name, getattr(bid, name), f"must be at least {least:g} {unit}")
        if number > BID_FIELD_MAX[name]:
            raise PlanError(name, getattr(bid, name), f"must be at most {BID_FIELD_MAX[name]:,.0f} {unit}")
        values[name] = number
    values["currency"] = check.text("currency", bid.currency, max_length=12)
    return BidInputs(**values)


@dataclass
class Project:
    """What a project file holds.  ``extra`` and ``project_extra`` keep keys this
    version does not know (top level and inside ``project``), so that a file
    written by a newer version survives a round trip."""

    name: str = "Untitled project"
    bid: BidInputs = field(default_factory=BidInputs)
    scenarios: list[Scenario] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)
    project_extra: dict[str, Any] = field(default_factory=dict)

    def with_bid_changes(self, **changes: Any) -> BidInputs:
        """Validated bid inputs with some changed (the project is not touched)."""
        unknown = set(changes) - set(BID_FIELDS)
        if unknown:
            name = sorted(unknown)[0]
            raise PlanError(name, changes[name], "is not a bid input")
        return validate_bid(dataclasses.replace(self.bid, **changes))
