"""A scenario's bid and block figures within its project: over the located polygon when there is one.

Without a located block the core's unlocated L × B figures hold (`core.cost.bid_cost`, the block figures of
`core.evaluation`).  With one, the lines are those laid over the polygon (`geo.layout.located_plan`): their
count and line-km feed the bid, the data reduction is for the polygon's area, and the stereo share and the
share within the requirement are areas of the polygon.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable

from ..core.cost import BidCost, BidInputs, FlightHours, bid_cost, images_reduced, priced_bid
from ..core.evaluation import Evaluation
from ..core.plan_error import PlanError
from ..geo.layout import located_lines, located_plan
from ..geo.located import LocatedBlock
from ..geo.sortie_plan import JobBlock, SortiePlan, plan_job
from .project import Project
from .job import first_by_name, validate_job
from .scenario import Scenario


@dataclass(frozen=True)
class BlockResult:
    """What `evaluate --json` calls ``block``: lines, line-km, stereo share, share within the requirement."""

    lines: int
    line_km: float
    stereo_share: float
    share_within_requirement: float
    located: bool
    warnings: tuple[str, ...]
    gap_words: str = ""
    """Ground without stereo in words ("" when none)."""


def scenario_bid(scenario: Scenario, bid: BidInputs, block: LocatedBlock | None) -> BidCost:
    """The scenario's bid in money over the project's block (located or not)."""
    if block is None:
        return bid_cost(scenario, bid)
    lines, _swaths = located_lines(scenario, block, bid.run_in_m)
    line_km = sum(line.flown_m for line in lines) / 1000.0
    return bid_cost(scenario, bid, totals=(len(lines), line_km), area_km2=block.frame.area_km2)


def block_result(scenario: Scenario, evaluation: Evaluation, bid: BidInputs,
                 block: LocatedBlock | None) -> BlockResult:
    """The block figures of SPEC §10 (unlocated) or §11 (over the polygon)."""
    cost = scenario_bid(scenario, bid, block)
    if block is None:
        figures = evaluation.block_over(bid.block)
        return BlockResult(cost.lines, cost.line_km, figures.stereo_share, figures.share_within_requirement, False,
                           tuple(evaluation.warnings(block=bid.block)), figures.gap_words())
    plan = located_plan(scenario, block, bid.run_in_m)
    warnings = evaluation.warnings(plan.stereo_share, "the area of interest", plan.figures_block)
    return BlockResult(cost.lines, cost.line_km, plan.stereo_share, plan.share_within_requirement, True,
                       tuple(warnings), plan.figures.gap_words(plan.stereo_share, "the area of interest"))


@dataclass(frozen=True)
class JobBid:
    """The job's bid (SPEC §17): its sorties and days when it has a base (None without), and the money."""

    sorties: SortiePlan | None
    bid: BidCost
    blocks: tuple[tuple[str, str, int, float, float], ...]
    """Per block: name, scenario, lines, line-km, area (km²)."""


def job_blocks(project: Project) -> list[JobBlock]:
    """The job's blocks with their scenarios (the job's names checked on load)."""
    assert project.job is not None
    by_name = first_by_name(project.scenarios)
    return [JobBlock(b.name, b.located, by_name[b.scenario]) for b in project.job.blocks]


def job_sorties(project: Project, progress: Callable[[float], None] | None = None,
                cancelled: Callable[[], bool] | None = None) -> SortiePlan:
    """The sorties and days of a job with a base (`geo.sortie_plan.plan_job`, with its ``progress`` and
    ``cancelled``).

    Raises
    ------
    PlanError
        The project has no job with a base, or a line no sortie can fly.
    SortiesCancelled
        ``cancelled()`` returned True.
    """
    job = project.job
    if job is None:
        raise PlanError("project.job", None, "is missing: the project has no job, and sorties are a job's blocks "
                                             "flown from its base (file version 3; the app's Job tab makes one)")
    if job.base is None:
        raise PlanError("project.job.base", None, "is missing: sorties are flown from a base (file version 3)")
    if not job.blocks:
        raise PlanError("project.job.blocks", [], "is empty: the job needs at least one block")
    return plan_job(job_blocks(project), job.base, job.aircraft, job.days, job.wind, project.bid.run_in_m,
                    project.bid.crew_people, progress=progress, cancelled=cancelled)


def job_bid(project: Project, progress: Callable[[float], None] | None = None,
            cancelled: Callable[[], bool] | None = None) -> JobBid:
    """The job's bid: transit (the ferry), on-line hours, turns, standby and crew from the sorties when there
    is a base, the typed transit, turn time, standby and crew days without; mobilisation once; data
    reduction per block, each over its polygon with its scenario's models (``progress`` and ``cancelled``:
    those of the sorties' planning, `job_sorties`)."""
    job = project.job
    if job is None or not job.blocks:
        raise PlanError("project.job.blocks", None, "is empty: the job needs at least one block")
    bid = project.bid
    figures = []
    models_km2 = 0.0
    for block in job_blocks(project):
        lines, _swaths = located_lines(block.scenario, block.located, bid.run_in_m)
        area = block.located.frame.area_km2
        figures.append((block.name, block.scenario.name, len(lines), sum(l.flown_m for l in lines) / 1000.0, area))
        models_km2 += area * images_reduced(block.scenario) / 2.0
    lines = sum(f[2] for f in figures)
    line_km = sum(f[3] for f in figures)
    area = sum(f[4] for f in figures)
    plan = None
    if job.base is None:
        hours = FlightHours(bid.transit_time_h, line_km / bid.ground_speed_kmh, lines * bid.turn_time_min / 60.0,
                            bid.crew_people * bid.crew_days, bid.standby_days, job.aircraft.hourly_rate)
    else:
        plan = job_sorties(project, progress, cancelled)
        hours = FlightHours(plan.ferry_hours, plan.on_line_hours, plan.turn_hours, plan.days.crew_days,
                            plan.days.standby_days, job.aircraft.hourly_rate)
    return JobBid(plan, priced_bid(bid, lines, line_km, hours, models_km2, area), tuple(figures))


def flying_everywhere(project: Project, scenario: Scenario) -> Project:
    """``project`` with every block of its job flying ``scenario`` (checked as the job's rules check a
    block's scenario: above the aircraft's ceiling it is refused, `PlanError`)."""
    job = project.job
    assert job is not None
    scenarios = [scenario] + [s for s in project.scenarios if s is not scenario]  # the first of its name
    flown = dataclasses.replace(job, blocks=tuple(dataclasses.replace(b, scenario=scenario.name) for b in job.blocks))
    validate_job(flown, scenarios)
    return dataclasses.replace(project, scenarios=scenarios, job=flown)


def scenario_job_total(project: Project, scenario: Scenario) -> tuple[float, str]:
    """The table's Bid total of ``scenario`` in a job with a base (SPEC §17: the typed transit and turn time
    apply only without a base): the job's total with ``scenario`` flown on every block, from its sorties;
    NaN and why when it cannot be flown (above the ceiling, a line no sortie can fly)."""
    try:
        return job_bid(flying_everywhere(project, scenario)).bid.total, ""
    except PlanError as error:
        return math.nan, f"Not flyable on the job: {error.message}"
