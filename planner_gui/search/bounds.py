"""What the cheapest-plan search may try and what a plan must reach (SPEC §13).

`SearchBounds` holds the modes, altitudes, coverage, smallest depression angle,
requirement and share of the block; the functions here read them against the
base scenario: the requirement as a 1σ σz (an LE90 converted), the standard it
came from, the altitudes the search flies and the modes it may try.  A bound
out of range raises `PlanError` naming its `SearchBounds` field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.evaluation import DEFAULT_RESOLUTION
from ..core.modes import REGISTRY, ViewingMode
from ..core.plan_error import PlanError
from ..core.standards import sigma_from_le90
from ..project.scenario import MIN_HEIGHT_M, Scenario

DEFAULT_ALTITUDE_ABOVE_TERRAIN_M = 3_000.0
DEFAULT_ALTITUDE_STEP_M = 500.0
DEFAULT_MAX_COVERAGE = 6
REQUIREMENT_KINDS = ("sigma", "le90")


@dataclass(frozen=True)
class SearchBounds:
    """What the search may try, and what a plan must reach.

    ``None`` means the default: every registered mode; altitudes from 3 km
    above the terrain up to the base scenario's altitude; the base scenario's
    requirement.
    """

    modes: tuple[str, ...] | None = None
    altitude_min_m: float | None = None
    altitude_max_m: float | None = None
    altitude_step_m: float = DEFAULT_ALTITUDE_STEP_M
    max_coverage: int = DEFAULT_MAX_COVERAGE
    min_depression_deg: float = 0.0
    """Smallest depression angle at the far edge of the swath, atan(h / (near + W)), degrees."""
    within: float = 1.0
    """Share of the block (0–1) that must meet the requirement."""
    required_sigma_z_m: float | None = None
    requirement_as: str = "sigma"
    """``"sigma"``: the requirement is a 1σ σz; ``"le90"``: a 90 % linear error (σz = LE90 / 1.6449)."""
    resolution: int = DEFAULT_RESOLUTION
    combination: str = "rigorous"
    """How the plans' images are combined (SPEC §16: least squares; ``paper`` is optimistic for n ≥ 3)."""



def _requirement(base: Scenario, bounds: SearchBounds) -> float:
    if bounds.requirement_as not in REQUIREMENT_KINDS:
        raise PlanError("requirement_as", bounds.requirement_as, "must be " + " or ".join(REQUIREMENT_KINDS))
    value = base.required_sigma_z_m if bounds.required_sigma_z_m is None else bounds.required_sigma_z_m
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise PlanError("required_sigma_z_m", value, "must be a number greater than 0 (metres)")
    if not (math.isfinite(bounds.within) and 0 < bounds.within <= 1):
        raise PlanError("within", bounds.within, "must be a share of the block greater than 0 and at most 1 "
                                                 "(0.95 for 95 %)")
    if not 1 <= bounds.resolution <= 4096:
        raise PlanError("resolution", bounds.resolution, "must be from 1 to 4096")
    return float(sigma_from_le90(value) if bounds.requirement_as == "le90" else value)


def requirement_source_of(base: Scenario, bounds: SearchBounds) -> str:
    """The standard the plans' requirement came from: the base scenario's, unless the bounds give another."""
    if bounds.requirement_as == "le90":
        value = base.required_sigma_z_m if bounds.required_sigma_z_m is None else bounds.required_sigma_z_m
        return f"LE90 {value:g} m"
    if bounds.required_sigma_z_m is None or bounds.required_sigma_z_m == base.required_sigma_z_m:
        return base.requirement_source
    return ""


def altitude_levels(base: Scenario, bounds: SearchBounds) -> np.ndarray:
    """The altitudes the search flies, metres: the bounds' range in steps, the top included.

    Default: from 3 km above the terrain to the base scenario's altitude in
    500 m steps.  Altitudes below the smallest depression angle at far range
    are left out.

    Raises
    ------
    PlanError
        The range is empty or a bound is not a number.
    """
    terrain = base.terrain_m
    low = terrain + DEFAULT_ALTITUDE_ABOVE_TERRAIN_M if bounds.altitude_min_m is None else bounds.altitude_min_m
    high = base.altitude_m if bounds.altitude_max_m is None else bounds.altitude_max_m
    step = bounds.altitude_step_m
    for name, value in (("altitude_min_m", low), ("altitude_max_m", high), ("altitude_step_m", step)):
        if not (isinstance(value, (int, float)) and math.isfinite(value)):
            raise PlanError(name, value, "must be a number (metres)")
    if not step > 0:
        raise PlanError("altitude_step_m", step, "must be greater than 0")
    if not low >= terrain + MIN_HEIGHT_M:
        raise PlanError("altitude_min_m", low, f"must be at least {MIN_HEIGHT_M:g} m above the terrain "
                                               f"({terrain:g} m)")
    if not high >= low:
        raise PlanError("altitude_max_m", high, f"must be at least the lowest altitude ({low:,.0f} m)")
    count = int(math.floor((high - low) / step + 1e-9)) + 1
    if count > 400:
        raise PlanError("altitude_step_m", step, f"gives {count} altitudes: at most 400 (use a larger step)")
    levels = low + step * np.arange(count)
    if high - levels[-1] > 1e-6:
        levels = np.append(levels, high)
    if not (math.isfinite(bounds.min_depression_deg) and 0 <= bounds.min_depression_deg < 90):
        raise PlanError("min_depression_deg", bounds.min_depression_deg, "must be from 0 to less than 90°")
    far = base.near_range_m + base.swath_m
    lowest = terrain + far * math.tan(math.radians(bounds.min_depression_deg))
    return levels[levels >= lowest - 1e-9]


def _allowed_modes(bounds: SearchBounds) -> list[ViewingMode]:
    if bounds.modes is None:
        return list(REGISTRY)
    keys = [m.key for m in REGISTRY]
    for key in bounds.modes:
        if key not in keys:
            raise PlanError("modes", key, "is not a viewing mode: use " + ", ".join(keys))
    if not bounds.modes:
        raise PlanError("modes", "", "name at least one viewing mode: " + ", ".join(keys))
    return [m for m in REGISTRY if m.key in bounds.modes]

