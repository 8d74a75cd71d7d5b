"""The search over a whole job (SPEC §17: "the search works per block and for the job").

Each block is searched as `optimise --block` searches it: located as the project's block, from the scenario
flown on it (its sensor, error budget and requirement unless the bounds give one), over its own DEM when it
names one (`over_terrain`).  Each block's ranked plans meet the requirement over that block; the job then
flies, on every block, the plan that makes the *job's* bid lowest — the bid from the sorties when the job has
a base (`project.bidding.job_bid`): ferry, turns, on-line hours, standby and crew.

Start: every block's cheapest plan.  Then, block after block, each of its next cheapest plans (up to
``alternatives``) is tried with the other blocks' choices kept, and taken when the job's total drops (a
plan with fewer, longer lines can pack into fewer sorties, or save a day on site); passes repeat until none
changes a choice.  The result is never dearer than the per-block cheapest plans, and says which block left
its cheapest plan and what that saved.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import Any, Callable

from ..core.plan_error import PlanError
from ..project.bidding import JobBid, job_bid
from ..project.job import block_as_project, validate_job
from ..project.project import Project
from ..project.sortie_files import days_words, job_json
from ..project.terrain import project_dem, terrain_path
from ..textformat import counted, percent
from .optimiser import Plan, SearchBounds, SearchResult, plan_json, result_json, search
from .terrain import over_terrain

ALTERNATIVES = 4
"""Plans of each block (after its cheapest) tried for the job's total."""
MAX_PASSES = 4
"""Passes over the blocks at most (each pass that changes nothing ends the search earlier)."""


@dataclass(frozen=True)
class BlockSearch:
    """One block's search: the block's name, the scenario it started from, the (terrain-checked) result,
    and the plan the job flies on it (None when no plan meets the requirement)."""

    block: str
    base_scenario: str
    result: SearchResult
    chosen: Plan | None

    @property
    def rank(self) -> int | None:
        """The chosen plan's place in the block's own ranking (0: its cheapest), None without a plan."""
        if self.chosen is None:
            return None
        return next(i for i, plan in enumerate(self.result.plans) if plan is self.chosen)


@dataclass(frozen=True)
class JobSearch:
    """The search over the job: every block's search, the project flying the chosen plans (they appended as
    scenarios, each block flying its own), the job's bid, and what the search changed or why it failed."""

    blocks: tuple[BlockSearch, ...]
    project: Project | None
    bid: JobBid | None
    cheapest_total: float | None
    """The job's total with every block on its own cheapest plan (None when that job cannot be flown)."""
    reason: str = ""
    """Without a job plan: which block (or the sorties) stopped it."""

    @property
    def total(self) -> float | None:
        return None if self.bid is None else self.bid.bid.total


def chosen_name(block: str, plan: Plan) -> str:
    """The name of the scenario appended for ``block``'s chosen plan."""
    return f"{block}: {plan.scenario.name}"


def check_ceiling(project: Project, bounds: SearchBounds, option: str = "--altitude-max") -> None:
    """Refuse bounds above the job's aircraft ceiling (SPEC §17: the ceiling against each scenario's altitude)."""
    job = project.job
    if job is None or bounds.altitude_max_m is None or bounds.altitude_max_m <= job.aircraft.ceiling_m:
        return
    raise PlanError(option, bounds.altitude_max_m,
                    f"is above the ceiling of the job's aircraft ({job.aircraft.ceiling_m:,.0f} m): no plan above "
                    "it can be flown")


def search_block(project: Project, name: str, bounds: SearchBounds,
                 project_file: str | os.PathLike[str] | None,
                 progress: Callable[[float], None] | None = None,
                 cancelled: Callable[[], bool] | None = None) -> tuple[str, SearchResult]:
    """One block of the job searched (flat, then over the block's DEM when it names one): the name of the
    scenario it started from and the result."""
    check_ceiling(project, bounds)
    searched, index = block_as_project(project, name)
    base = searched.scenarios[index]
    report = progress or (lambda fraction: None)
    # With a DEM the flat search fills half of the block's progress and the check over the DEM the rest.
    flat_share = 0.5 if terrain_path(searched, project_file) is not None else 1.0
    result = search(base, searched.bid, bounds, progress=lambda f: report(flat_share * f), cancelled=cancelled,
                    block=searched.block)
    # The whole grid: the search tries plans whose swaths reach beyond the project's scenarios'.
    dem = project_dem(searched, project_file, whole=True)
    if dem is not None:
        result = over_terrain(result, searched.block, dem, searched.bid.run_in_m,
                              lambda f: report(flat_share + (1.0 - flat_share) * f), cancelled)
    return base.name, result


def job_flying(project: Project, choices: dict[str, Plan]) -> Project:
    """``project`` with each chosen plan appended as a scenario and its block flying it (the rules of the
    job checked again: the ceiling, every block's scenario existing)."""
    assert project.job is not None
    taken = {s.name for s in project.scenarios}
    added = []
    blocks = []
    for block in project.job.blocks:
        plan = choices.get(block.name)
        if plan is None:
            blocks.append(block)
            continue
        name = base_name = chosen_name(block.name, plan)
        copy = 2
        while name in taken:
            name, copy = f"{base_name} ({copy})", copy + 1
        taken.add(name)
        added.append(plan.scenario.with_changes(name=name))
        blocks.append(dataclasses.replace(block, scenario=name))
    job = dataclasses.replace(project.job, blocks=tuple(blocks))
    scenarios = list(project.scenarios) + added
    validate_job(job, scenarios)
    return dataclasses.replace(project, scenarios=scenarios, job=job)


def _priced(project: Project, choices: dict[str, Plan]) -> tuple[Project, JobBid] | PlanError:
    flying = job_flying(project, choices)
    try:
        return flying, job_bid(flying)
    except PlanError as error:  # a line no sortie can fly
        return error


def search_job(project: Project, bounds: SearchBounds, project_file: str | os.PathLike[str] | None,
               progress: Callable[[float], None] | None = None, cancelled: Callable[[], bool] | None = None,
               alternatives: int = ALTERNATIVES) -> JobSearch:
    """Every block of the job searched, and the plans that make the job's bid lowest (the module's docstring).

    Raises
    ------
    PlanError
        The project has no job with blocks; bounds above the ceiling; a block's DEM that cannot be read.
    SearchCancelled
        ``cancelled()`` returned True.
    """
    job = project.job
    if job is None or not job.blocks:
        raise PlanError("project.job.blocks", None, "is empty: the job search needs a job with blocks (file version 3)")
    check_ceiling(project, bounds)
    report = progress or (lambda fraction: None)
    count = len(job.blocks)
    searches: list[tuple[str, str, SearchResult]] = []
    for number, block in enumerate(job.blocks):
        def block_progress(fraction: float, number: int = number) -> None:
            report((number + fraction) / count)

        base, result = search_block(project, block.name, bounds, project_file, block_progress, cancelled)
        searches.append((block.name, base, result))
    report(1.0)
    missing = [(name, result) for name, _base, result in searches if result.best is None]
    if missing:
        words = "; ".join(f"“{name}”: {result.reason}" for name, result in missing)
        return JobSearch(tuple(BlockSearch(n, b, r, r.best) for n, b, r in searches), None, None, None,
                         f"no plan meets the requirement over {words}")
    choices = {name: result.plans[0] for name, _base, result in searches}
    first = _priced(project, choices)
    cheapest_total = None if isinstance(first, PlanError) else first[1].bid.total
    best = first
    for _ in range(MAX_PASSES):
        changed = False
        for name, _base, result in searches:
            for plan in result.plans[:alternatives + 1]:
                if plan is choices[name]:
                    continue
                trial = _priced(project, {**choices, name: plan})
                if isinstance(trial, PlanError):
                    continue
                if isinstance(best, PlanError) or trial[1].bid.total < best[1].bid.total - 1e-6:
                    choices, best, changed = {**choices, name: plan}, trial, True
        if not changed:
            break
    blocks = tuple(BlockSearch(n, b, r, choices[n]) for n, b, r in searches)
    if isinstance(best, PlanError):
        return JobSearch(blocks, None, None, None, f"the job cannot be flown with any of the blocks' plans: {best}")
    return JobSearch(blocks, best[0], best[1], cheapest_total)


def job_search_json(found: JobSearch) -> dict[str, Any]:
    """``optimise --json`` for a job: each block's search (SPEC §13's object) and the plan the job flies on
    it (``rank``: its place in the block's own ranking, 0 the cheapest), then the job's sorties and bid as
    ``evaluate --json``'s ``job``, or ``reason``."""
    data: dict[str, Any] = {"blocks": [{
        "block": b.block, "base_scenario": b.base_scenario,
        "chosen": None if b.chosen is None else {**plan_json(b.chosen), "rank": b.rank},
        "search": result_json(b.result)} for b in found.blocks]}
    data["job"] = None if found.project is None else job_json(found.project)
    data["cheapest_plans_total"] = found.cheapest_total
    if found.project is None:
        data["reason"] = found.reason
    return data


def job_search_text(project: Project, found: JobSearch) -> str:
    """``optimise``'s report for a job: each block's plan, then the job's total and what the sorties make."""
    currency = project.bid.currency
    lines = [project.name, f"The job's search: {len(found.blocks)} blocks, each from the scenario flown on it", ""]
    for block in found.blocks:
        result = block.result
        lines.append(f"{block.block} (from “{block.base_scenario}”): {result.candidates:,} candidate plans in "
                     f"{result.seconds:.1f} s, σz ≤ {result.required_sigma_z_m:,.1f} m over "
                     f"{percent(result.within)} of the block")
        plan = block.chosen
        if plan is None:
            lines.append(f"  no plan: {result.reason}")
            continue
        where = "the block" if plan.terrain is None else "the DEM"
        rank = "its cheapest plan" if block.rank == 0 else f"its plan {block.rank + 1} of {len(result.plans)} " \
            "by the block's own bid (cheaper for the job)"
        lines.append(f"  flies {plan.scenario.name}: {rank}")
        lines.append(f"  block bid {plan.bid_total:,.0f} {currency}, {plan.lines} lines, mean σz "
                     f"{plan.mean_sigma_z_m:.1f} m over {where}, {percent(plan.block_share_within_requirement)} "
                     "of the block within the requirement")
    lines.append("")
    lines += job_outcome_lines(found, currency)
    return "\n".join(lines)


def job_outcome_lines(found: JobSearch, currency: str) -> list[str]:
    """What the job's search came to: its total, its sorties and days, and what leaving the cheapest plans
    saved (or why there is no job plan).  `job_search_text` ends with them; the app's dialog shows them."""
    if found.bid is None:
        return [f"No job plan: {found.reason}"]
    bid = found.bid.bid
    lines = [f"Job total {bid.total:,.0f} {currency} (before margin and tax; grand total "
             f"{bid.grand_total:,.0f} {currency})"]
    plan = found.bid.sorties
    if plan is None:
        lines.append("  no base: the typed transit and turn time are priced")
    else:
        lines.append(f"  {counted(len(plan.sorties), 'sortie')} from {plan.base.name}, {plan.flight_hours:.2f} flight "
                     f"hours ({plan.ferry_hours:.2f} h ferry, {plan.on_line_hours:.2f} h on line, "
                     f"{plan.turn_hours:.2f} h turns); {days_words(plan.days)}")
    if found.cheapest_total is not None and found.cheapest_total > bid.total + 0.5:
        lines.append(f"  {found.cheapest_total - bid.total:,.0f} {currency} less than every block on its own "
                     f"cheapest plan ({found.cheapest_total:,.0f} {currency})")
    elif found.cheapest_total is None:
        lines.append("  every block on its own cheapest plan leaves a line no sortie can fly")
    else:
        lines.append("  every block flies its own cheapest plan: no other choice lowers the job's total")
    return lines
