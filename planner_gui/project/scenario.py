"""A scenario: one candidate way of flying the block, validated as a whole."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from ..core.geometry import (
    ALL_PAIRS,
    LOOKS,
    MODES,
    OPPOSITE_SIDE,
    PARALLEL,
    REDUCTIONS,
    RIGHT_ANGLE,
    SAME_SIDE,
    evaluation_region,
    is_two_altitude,
)
from ..core.plan_error import PlanError
from . import fields as check

MAX_LENGTH_M = 10_000_000.0  # 10 000 km: larger is a typing slip, and overflows nothing
MIN_SWATH_M = 100.0
MIN_HEIGHT_M = 10.0  # above the terrain: lower is no flight (and 1e-170 m underflows h²)
MIN_SPACING_M = 10.0  # a line spacing other than 0 (stacked lines)
MAX_COVERAGE = 20
MAX_SIGMA_ORTHO_DEG = 45.0

NUMBER_FIELDS = (
    "altitude_m",
    "terrain_m",
    "near_range_m",
    "swath_m",
    "spacing_m",
    "sigma_range_m",
    "sigma_across_m",
    "sigma_vertical_m",
    "sigma_ortho_deg",
    "required_sigma_z_m",
)
CHOICE_FIELDS: dict[str, tuple[str, ...]] = {"mode": MODES, "look": LOOKS, "reduction": REDUCTIONS}


@dataclass(frozen=True)
class Scenario:
    """One row of the scenario table (SPEC names; metres and degrees).

    Build with `Scenario.create` or change with `with_changes`: both validate
    the whole scenario and raise `PlanError` naming the field and the rule.
    Keys a newer program wrote, unknown here, ride along in ``extra``.
    """

    name: str = "GEMS normal, realistic"
    mode: str = PARALLEL
    look: str = SAME_SIDE
    altitude_m: float = 12_000.0
    altitude2_m: float | None = None
    terrain_m: float = 0.0
    near_range_m: float = 9_000.0
    swath_m: float = 37_000.0
    spacing_m: float = 15_000.0
    coverage: int = 2
    reduction: str = ALL_PAIRS
    sigma_range_m: float = 15.0
    sigma_across_m: float = 30.0
    sigma_vertical_m: float = 30.0
    sigma_ortho_deg: float = 0.1
    required_sigma_z_m: float = 100.0
    extra: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def create(cls, **values: Any) -> "Scenario":
        """A validated scenario; missing fields take their defaults."""
        unknown = set(values) - set(FIELD_NAMES) - {"extra"}
        if unknown:
            raise PlanError(sorted(unknown)[0], values[sorted(unknown)[0]], "is not a scenario field")
        return validate(cls(**values))

    def with_changes(self, **changes: Any) -> "Scenario":
        """A validated copy with some fields changed; ``self`` is left as it was."""
        unknown = set(changes) - set(FIELD_NAMES)
        if unknown:
            name = sorted(unknown)[0]
            raise PlanError(name, changes[name], "is not a scenario field")
        return validate(dataclasses.replace(self, **changes))

    def to_dict(self) -> dict[str, Any]:
        """The file's form: SPEC field names, then unknown keys as they came."""
        data = {name: getattr(self, name) for name in FIELD_NAMES}
        for key, value in self.extra.items():
            data.setdefault(key, value)
        return data


FIELD_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Scenario) if f.name != "extra")


def scenario_from_dict(data: Any) -> Scenario:
    """A validated scenario from a file's JSON object; unknown keys kept."""
    if not isinstance(data, dict):
        raise PlanError("", data, "a scenario must be a JSON object")
    known = {k: v for k, v in data.items() if k in FIELD_NAMES}
    extra = {k: v for k, v in data.items() if k not in FIELD_NAMES}
    return validate(Scenario(**known, extra=extra))


def validate(s: Scenario) -> Scenario:
    """The scenario with values normalised (ints for counts, floats for lengths).

    Raises
    ------
    PlanError
        For the first field that breaks a rule, naming the field, value and rule.
    """
    values: dict[str, Any] = {"name": check.text("name", s.name)}
    for name, options in CHOICE_FIELDS.items():
        values[name] = check.choice(name, getattr(s, name), options)
    for name in NUMBER_FIELDS:
        number = check.finite_number(name, getattr(s, name))
        if abs(number) > MAX_LENGTH_M:
            raise PlanError(name, getattr(s, name), f"must be within ±{MAX_LENGTH_M:,.0f}")
        values[name] = number
    values["altitude2_m"] = None
    if s.altitude2_m is not None:
        values["altitude2_m"] = check.finite_number("altitude2_m", s.altitude2_m)
        if abs(values["altitude2_m"]) > MAX_LENGTH_M:
            raise PlanError("altitude2_m", s.altitude2_m, f"must be within ±{MAX_LENGTH_M:,.0f}")
    values["coverage"] = check.whole_number("coverage", s.coverage)
    normal = dataclasses.replace(s, **values)
    _check_rules(normal)
    return normal


def _check_rules(s: Scenario) -> None:
    if not s.altitude_m >= s.terrain_m + MIN_HEIGHT_M:
        raise PlanError("altitude_m", s.altitude_m, _above_terrain_rule(s))
    if s.altitude2_m is not None and not s.altitude2_m >= s.terrain_m + MIN_HEIGHT_M:
        raise PlanError("altitude2_m", s.altitude2_m, _above_terrain_rule(s))
    check.at_least("near_range_m", s.near_range_m, 0.0, " m")
    check.at_least("swath_m", s.swath_m, MIN_SWATH_M, " m")
    check.at_least("spacing_m", s.spacing_m, 0.0, " m")
    if 0 < s.spacing_m < MIN_SPACING_M:
        raise PlanError("spacing_m", s.spacing_m,
                        f"must be 0 (two lines stacked at two altitudes) or at least {MIN_SPACING_M:g} m")
    for name in ("sigma_range_m", "sigma_across_m", "sigma_vertical_m", "sigma_ortho_deg"):
        check.at_least(name, getattr(s, name), 0.0)
    if s.sigma_ortho_deg > MAX_SIGMA_ORTHO_DEG:
        raise PlanError("sigma_ortho_deg", s.sigma_ortho_deg, f"must be at most {MAX_SIGMA_ORTHO_DEG:g}°")
    check.positive("required_sigma_z_m", s.required_sigma_z_m)
    if not 2 <= s.coverage <= MAX_COVERAGE:
        raise PlanError("coverage", s.coverage, f"must be from 2 to {MAX_COVERAGE} lines")
    if s.mode == RIGHT_ANGLE:
        _check_right_angle(s)
    elif s.look == OPPOSITE_SIDE:
        _check_opposite_side(s)
    else:
        _check_same_side(s)


def _above_terrain_rule(s: Scenario) -> str:
    return f"must be above terrain_m ({s.terrain_m:g} m) by at least {MIN_HEIGHT_M:g} m"


def _check_same_side(s: Scenario) -> None:
    two_altitudes = is_two_altitude(s)
    if two_altitudes and s.coverage != 2:
        raise PlanError("coverage", s.coverage, "must be 2 when the lines fly at two altitudes")
    if s.spacing_m == 0 and not two_altitudes:
        raise PlanError(
            "spacing_m", s.spacing_m,
            "must be greater than 0 unless the two lines fly at different altitudes (altitude2_m)",
        )
    if not (s.coverage - 1) * s.spacing_m < s.swath_m:
        limit = s.swath_m / (s.coverage - 1)
        raise PlanError(
            "spacing_m", s.spacing_m,
            f"(coverage − 1) × spacing must be less than the swath: below {limit:,.0f} m "
            f"for {s.coverage} lines",
        )


def _check_opposite_side(s: Scenario) -> None:
    if s.coverage != 2:
        raise PlanError("coverage", s.coverage, "must be 2 for opposite-side stereo")
    region = evaluation_region(s)
    if region.is_empty or region.width_m < MIN_SPACING_M:
        lo, hi = 2 * s.near_range_m, 2 * (s.near_range_m + s.swath_m)
        raise PlanError(
            "spacing_m", s.spacing_m,
            f"facing swaths do not overlap: opposite-side spacing must be between "
            f"{lo:,.0f} and {hi:,.0f} m",
        )


def _check_right_angle(s: Scenario) -> None:
    if not 0 < s.spacing_m <= s.swath_m:
        raise PlanError(
            "spacing_m", s.spacing_m,
            f"right-angle spacing must be greater than 0 and at most the swath ({s.swath_m:,.0f} m)",
        )
