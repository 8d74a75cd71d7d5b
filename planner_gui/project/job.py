"""The job of file version 3 (``project.job``, SPEC §17): a base, an aircraft, days, wind and the blocks.

Each field is read and checked by its `schema` entry; the rules between fields and against the project
(an endurance longer than the reserve, a wind slower than the aircraft, every block's scenario existing
and flown below the ceiling, every block within reach of the base) are checked here, each refused with
one `PlanError` naming the field.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Sequence

from ..core.plan_error import PlanError
from ..core.sorties import Aircraft, DayRule, Wind
from ..geo.crs import to_planning, to_wgs84
from ..geo.located import LocatedBlock, make_block
from ..geo.sortie_plan import Base, great_circle_m
from . import fields as check
from .schema import JOB_AIRCRAFT_FIELDS, JOB_BASE_FIELDS, JOB_DAY_FIELDS, JOB_WIND_FIELDS, FieldSpec

WHERE = "project.job"


@dataclass(frozen=True)
class JobBlock:
    """One block of the job: its name, the name of the scenario flown on it, and where it is."""

    name: str
    scenario: str
    located: LocatedBlock

    def to_json(self) -> dict[str, Any]:
        data = {"name": self.name, "scenario": self.scenario}
        data.update(self.located.to_json())
        return data


@dataclass(frozen=True)
class Job:
    """``project.job``; ``base`` None: no base, the bid's typed transit and turn time apply."""

    blocks: tuple[JobBlock, ...] = ()
    base: Base | None = None
    aircraft: Aircraft = Aircraft()
    days: DayRule = DayRule()
    wind: Wind = Wind()
    extra: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)

    def to_json(self) -> dict[str, Any]:
        data: dict[str, Any] = {}
        if self.base is not None:
            data["base"] = dataclasses.asdict(self.base)
        data["aircraft"] = dataclasses.asdict(self.aircraft)
        data["days"] = dataclasses.asdict(self.days)
        data["wind"] = dataclasses.asdict(self.wind)
        data["blocks"] = [b.to_json() for b in self.blocks]
        for key, value in self.extra.items():
            data.setdefault(key, value)
        return data


def _value(spec: FieldSpec, value: Any, where: str) -> Any:
    name = f"{where}.{spec.name}"
    if spec.kind == "text":
        return check.text(name, value)
    if spec.kind == "choice":
        if value not in spec.choices:
            raise PlanError(name, value, "must be one of " + ", ".join(f'"{c}"' for c in spec.choices))
        return value
    number = check.finite_number(name, value)
    low, high = spec.minimum, spec.maximum
    unit = f" {spec.unit}" if spec.unit else ""
    if low is not None and (number <= low if spec.above_minimum else number < low):
        raise PlanError(name, value, f"must be {'more than' if spec.above_minimum else 'at least'} {low:g}{unit}")
    if high is not None and number > high:
        raise PlanError(name, value, f"must be at most {high:g}{unit}")
    if spec.kind == "count":
        return check.whole_number(name, number)
    return number


def _object(cls: type, specs: tuple[FieldSpec, ...], data: Any, where: str) -> tuple[Any, dict[str, Any]]:
    """A dataclass from a JSON object, each field by its spec (missing: the default); unknown keys apart."""
    if not isinstance(data, dict):
        raise PlanError(where, type(data).__name__, "must be a JSON object")
    values = {s.name: _value(s, data[s.name], where) for s in specs if s.name in data}
    try:
        made = cls(**values)
    except TypeError:
        missing = [s.name for s in specs if s.name not in data][0]
        raise PlanError(f"{where}.{missing}", None, "is missing") from None
    return made, {k: v for k, v in data.items() if k not in {s.name for s in specs}}


def job_from_json(data: Any, scenarios: Sequence[Any]) -> Job:
    """A validated `Job` from ``project.job`` of the file (see the module's docstring)."""
    if not isinstance(data, dict):
        raise PlanError(WHERE, type(data).__name__, "must be a JSON object with the job's blocks")
    known = ("base", "aircraft", "days", "wind", "blocks")
    base = None
    if data.get("base") is not None:
        base, _ = _object(Base, JOB_BASE_FIELDS, data["base"], f"{WHERE}.base")
    aircraft, _ = _object(Aircraft, JOB_AIRCRAFT_FIELDS, data.get("aircraft", {}), f"{WHERE}.aircraft")
    days, _ = _object(DayRule, JOB_DAY_FIELDS, data.get("days", {}), f"{WHERE}.days")
    wind, _ = _object(Wind, JOB_WIND_FIELDS, data.get("wind", {}), f"{WHERE}.wind")
    blocks_data = data.get("blocks", [])
    if not isinstance(blocks_data, list):
        raise PlanError(f"{WHERE}.blocks", type(blocks_data).__name__, "must be a list of blocks")
    blocks = tuple(_block(item, f"{WHERE}.blocks[{index}]") for index, item in enumerate(blocks_data))
    job = Job(blocks, base, aircraft, days, wind, {k: v for k, v in data.items() if k not in known})
    validate_job(job, scenarios)
    return job


def _block(data: Any, where: str) -> JobBlock:
    if not isinstance(data, dict):
        raise PlanError(where, type(data).__name__, "must be a JSON object with a name, a scenario and a polygon")
    name = check.text(f"{where}.name", data.get("name", ""))
    scenario = check.text(f"{where}.scenario", data.get("scenario", ""))
    if "polygon" not in data:
        raise PlanError(f"{where}.polygon", None, "is missing: a block needs its polygon")
    extra = {k: v for k, v in data.items() if k not in ("name", "scenario", "polygon", "heading_deg", "crs", "holes")}
    terrain = extra.get("terrain")
    if terrain is not None and (not isinstance(terrain, dict) or not isinstance(terrain.get("path"), str)
                                or not terrain["path"].strip()):
        raise PlanError(f"{where}.terrain", terrain, 'must be {"path": DEM file, relative to the project file}')
    located = make_block(data["polygon"], data.get("heading_deg"), data.get("crs"), data.get("holes", ()),
                         extra=extra, where=where)
    return JobBlock(name, scenario, located)


def first_by_name(scenarios: Sequence[Any]) -> dict[str, Any]:
    """Scenario by name, the first of any that share a name (a block flies the first, as the table shows it)."""
    by_name: dict[str, Any] = {}
    for scenario in scenarios:
        by_name.setdefault(scenario.name, scenario)
    return by_name


def validate_job(job: Job, scenarios: Sequence[Any]) -> None:
    """The rules between the job's fields and against the project's scenarios (`PlanError` for the first)."""
    aircraft = job.aircraft
    if aircraft.reserve_h >= aircraft.endurance_h:
        raise PlanError(f"{WHERE}.aircraft.reserve_h", aircraft.reserve_h,
                        f"must be less than the endurance ({aircraft.endurance_h:g} h): no time would be left to fly")
    if job.wind.speed_kmh >= aircraft.true_airspeed_kmh:
        raise PlanError(f"{WHERE}.wind.speed_kmh", job.wind.speed_kmh,
                        f"must be less than the true airspeed ({aircraft.true_airspeed_kmh:g} km/h): the aircraft "
                        "could not hold its track")
    by_name = first_by_name(scenarios)
    names: set[str] = set()
    for index, block in enumerate(job.blocks):
        where = f"{WHERE}.blocks[{index}]"
        if block.name in names:
            raise PlanError(f"{where}.name", block.name, "is the name of another block: each block needs its own")
        names.add(block.name)
        scenario = by_name.get(block.scenario)
        if scenario is None:
            raise PlanError(f"{where}.scenario", block.scenario,
                            "is not the name of a scenario of the project: choose one of the table's scenarios")
        highest = max(a for a in (scenario.altitude_m, scenario.altitude2_m) if a is not None)
        if highest > aircraft.ceiling_m:
            raise PlanError(f"{where}.scenario", block.scenario,
                            f"flies at {highest:,.0f} m, above the aircraft's ceiling of {aircraft.ceiling_m:,.0f} m")
        if job.base is not None:
            _check_reach(job, block, where)


def _check_reach(job: Job, block: JobBlock, where: str) -> None:
    """Refuse a block the aircraft cannot reach and leave again from the base within its endurance."""
    base, aircraft = job.base, job.aircraft
    assert base is not None
    crs = block.located.crs
    east, north = to_planning(crs, base.lon, base.lat)
    if not (math.isfinite(float(east)) and math.isfinite(float(north))):
        nearest_lonlat = block.located.polygon[0]
    else:
        from shapely.geometry import Point
        from shapely.ops import nearest_points

        _, nearest = nearest_points(Point(float(east), float(north)), block.located.frame.polygon_en.exterior)
        lon, lat = to_wgs84(crs, nearest.x, nearest.y)
        nearest_lonlat = (float(lon), float(lat))
    distance_km = great_circle_m((base.lon, base.lat), nearest_lonlat) / 1000.0
    ferry_h = 2.0 * distance_km / aircraft.ferry_speed_kmh
    if ferry_h + aircraft.reserve_h > aircraft.endurance_h:
        raise PlanError(f"{where}", block.name,
                        f"is {distance_km:,.0f} km from the base {base.name}: the ferry there and back "
                        f"({ferry_h:.2f} h) and the reserve ({aircraft.reserve_h:g} h) exceed the endurance "
                        f"({aircraft.endurance_h:g} h) before any line is flown")


SECTIONS: dict[str, tuple[FieldSpec, ...]] = {"base": JOB_BASE_FIELDS, "aircraft": JOB_AIRCRAFT_FIELDS,
                                              "days": JOB_DAY_FIELDS, "wind": JOB_WIND_FIELDS}


def job_with_field(job: Job, section: str, name: str, value: Any) -> Job:
    """``job`` with one field of ``section`` (``base``, ``aircraft``, ``days``, ``wind``) changed, the value
    checked by its schema entry (`PlanError` naming ``project.job.<section>.<name>``).  A job without a base
    gets one named "Base" at its first block's first vertex (0°, 0° without a block) when a base field is set
    (the rules between fields: `validate_job`)."""
    spec = next((s for s in SECTIONS.get(section, ()) if s.name == name), None)
    if spec is None:
        raise PlanError(f"{WHERE}.{section}.{name}", value, "is not a field of the job")
    checked = _value(spec, value, f"{WHERE}.{section}")
    if section == "base":
        start = job.blocks[0].located.polygon[0] if job.blocks else (0.0, 0.0)
        current = job.base if job.base is not None else Base("Base", *start)
        return dataclasses.replace(job, base=dataclasses.replace(current, **{name: checked}))
    return dataclasses.replace(job, **{section: dataclasses.replace(getattr(job, section), **{name: checked})})


def job_with_blocks(job: Job, blocks: Sequence[JobBlock]) -> Job:
    """``job`` with its blocks replaced (added, removed, reordered, another scenario chosen)."""
    return dataclasses.replace(job, blocks=tuple(blocks))


def new_block_name(job: Job) -> str:
    """"Block N" with the first N no block has."""
    taken = {b.name for b in job.blocks}
    return next(f"Block {n}" for n in range(1, len(taken) + 2) if f"Block {n}" not in taken)


def block_as_project(project: Any, name: str) -> tuple[Any, int]:
    """The project seen from one block of its job: that block located (``project.block``), no job, and the
    index of the scenario flown on it (for the search of one block, SPEC §17).

    Raises
    ------
    PlanError
        The project has no job, or no block of that name.
    """
    job = project.job
    names = [b.name for b in job.blocks] if job is not None else []
    if name not in names:
        rule = ("is not a block of the job: " + ", ".join(f"“{n}”" for n in names)) if names else \
            "the project has no job with blocks (file version 3)"
        raise PlanError("--block", name, rule)
    block = job.blocks[names.index(name)]
    index = next(i for i, s in enumerate(project.scenarios) if s.name == block.scenario)
    return dataclasses.replace(project, block=block.located, job=None), index
