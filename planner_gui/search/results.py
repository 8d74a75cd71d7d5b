"""What the cheapest-plan search reports (SPEC §13).

`Plan` and `SearchResult`; the plans' names; each lane's plan (over a located
block: costed and checked over the polygon, the cheapest refined on a finer
spacing grid); the Pareto front on money and mean σz; what binds the best plan
(the requirement, the coverage, an altitude bound or the geometry) and, without
a plan, the best share reached; and the ``optimise --json`` objects.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.cost import BidInputs
from ..core.modes import viewing_mode
from ..core.pareto import non_dominated
from ..core.plan_error import PlanError
from ..geo.located import LocatedBlock
from ..project.bidding import block_result, scenario_bid
from ..project.scenario import MIN_HEIGHT_M, Scenario
from ..textformat import percent
from .bounds import SearchBounds
from .engine import _SHARE_SLACK, CancelFlag, SearchCancelled, _Engine
from .space import SPACING_STEP_SHARE, _changes, _Config, _Lane

if TYPE_CHECKING:
    from ..terrain.evaluate import TerrainFigures

REASON_LANES = 32
LOCATED_EXTRA_CLASSES = 2
"""With a located block: the bid classes after a lane's plan's whose spacings are costed over the polygon too."""
LOCATED_CHECKS_PER_LANE = 8
LOCATED_POLISHED_PLANS = 3
LOCATED_POLISH_STEP_M = 10.0


@dataclass(frozen=True)
class Plan:
    """One feasible plan: the scenario (validated), its bid total and its block figures.

    ``mean_sigma_z_m`` is the mean σz over the block's points that have stereo
    (sampled as the block figures are).
    """

    scenario: Scenario
    bid_total: float
    lines: int
    block_share_within_requirement: float
    stereo_share: float
    mean_sigma_z_m: float
    terrain: TerrainFigures | None = None
    """The figures over the DEM once re-checked there (`planner_gui.search.terrain`); the share and mean above
    are then those over the DEM."""


@dataclass(frozen=True)
class SearchResult:
    """What the search found.

    Attributes
    ----------
    plans : tuple of Plan
        The cheapest feasible plan of every mode, coverage, reduction and
        altitude, cheapest first (ties: the lower mean σz first).
    pareto : tuple of Plan
        The plans no other beats in both money and mean σz, cheapest first.
    binding : str or None
        What stops the best plan from being cheaper, judged on the next cheaper
        plan (the same mode and altitude with fewer lines; when the mode flies
        no fewer, the next cheaper plan of any mode): ``"requirement"`` (it
        misses the accuracy), ``"coverage"`` (it leaves part of the block
        without stereo), ``"altitude-max"``/``"altitude-min"`` (an altitude
        beyond the bound would give a cheaper plan of the same mode) or
        ``"geometry"`` (nothing within the bounds flies fewer lines).  None
        without a plan.
    reason : str
        Without a plan, what could not be met and the best share reached.
    """

    candidates: int
    seconds: float
    plans: tuple[Plan, ...]
    pareto: tuple[Plan, ...]
    required_sigma_z_m: float
    within: float
    best_share: float
    binding: str | None = None
    binding_words: str = ""
    reason: str = ""

    @property
    def best(self) -> Plan | None:
        return self.plans[0] if self.plans else None



def plan_name(scenario: Scenario) -> str:
    """A short name that says how the plan is flown: mode, n, reduction, altitudes, spacing."""
    mode = viewing_mode(scenario)
    words = [mode.label]
    if mode.applies("coverage"):
        words.append(f"n = {scenario.coverage}")
    if mode.applies("reduction") and mode.applies("coverage") and scenario.coverage > 2:
        words.append(str(scenario.reduction))
    altitude = f"{scenario.altitude_m:,.0f} m"
    if scenario.altitude2_m is not None and scenario.altitude2_m != scenario.altitude_m:
        altitude += f" and {scenario.altitude2_m:,.0f} m"
    words.append(altitude)
    if scenario.spacing_m > 0:
        words.append(f"d = {scenario.spacing_m:,.0f} m")
    return ", ".join(words)


def _plans(base: Scenario, engine: _Engine, lanes: list[_Lane], required: float) -> list[Plan]:
    plans = []
    for lane in lanes:
        if lane.found is None:
            continue
        index, share, stereo, mean = lane.found
        config = lane.config
        scenario = base.with_changes(**_changes(config, lane.altitudes, float(config.spacings[index])),
                                     required_sigma_z_m=required, requirement_source=engine.requirement_source)
        scenario = scenario.with_changes(name=plan_name(scenario))
        plans.append(Plan(scenario, float(config.costs[index]), int(config.lines[index]), share, stereo, mean))
    plans.sort(key=lambda p: (p.bid_total, p.mean_sigma_z_m, -p.scenario.altitude_m))
    return plans


def _located_plans(base: Scenario, bid: BidInputs, block: LocatedBlock, engine: _Engine, lanes: list[_Lane],
                   within: float, cancelled: CancelFlag | None) -> list[Plan]:
    """Every lane's plan costed and checked over the polygon, ranked on that bid (see the module's docstring).

    Over the polygon a line whose swath misses it is dropped and every line is
    clipped to it, so a spacing with more lines over the extent can cost less:
    each lane's feasible spacings of its plan's bid class and the next
    `LOCATED_EXTRA_CLASSES` classes are costed over the polygon (the cost does
    not depend on the altitude, as over the extent), cheapest first, and the
    first that meets ``within`` over the polygon is the lane's plan.  A lane
    with none gives no plan.
    """
    from ..core.evaluation import evaluate
    from ..geo.layout import PATTERN_RESOLUTION

    required = engine.required
    found_lanes = [lane for lane in lanes if lane.found is not None]
    candidates: dict[int, list[tuple[int, float, float, float]]] = {id(lane): list(lane.feasible)
                                                                    for lane in found_lanes}
    # The next classes' feasibility, vectorised per configuration as in the search.
    requests: dict[int, list[tuple[_Lane, np.ndarray]]] = {}
    for lane in found_lanes:
        extra = lane.config.classes[lane.next_class + 1 : lane.next_class + 1 + LOCATED_EXTRA_CLASSES]
        if extra:
            requests.setdefault(id(lane.config), []).append((lane, np.concatenate(extra)))
    for group in requests.values():
        if cancelled is not None and cancelled():
            raise SearchCancelled()
        config = group[0][0].config
        items = [(lane.altitudes, int(i)) for lane, indices in group for i in indices]
        share, stereo, mean = engine.figures(config, items)
        engine.extra_candidates += len(items)
        at = 0
        for lane, indices in group:
            for k, index in enumerate(indices):
                if share[at + k] >= within - _SHARE_SLACK:
                    candidates[id(lane)].append((int(index), float(share[at + k]), float(stereo[at + k]),
                                                 float(mean[at + k])))
            at += len(indices)
    costs: dict[tuple[int, int], Any] = {}

    def located_cost(config: _Config, index: int) -> Any:
        key = (id(config), index)
        if key not in costs:
            costs[key] = scenario_bid(config.prototypes[index], bid, block)
        return costs[key]

    plans = []
    for lane in found_lanes:
        if cancelled is not None and cancelled():
            raise SearchCancelled()
        config = lane.config
        ranked = sorted(candidates[id(lane)], key=lambda f: (located_cost(config, f[0]).total,
                                                            np.nan_to_num(f[3], nan=math.inf)))
        for found in ranked[:LOCATED_CHECKS_PER_LANE]:
            scenario = base.with_changes(**_changes(config, lane.altitudes, float(config.spacings[found[0]])),
                                         required_sigma_z_m=required,
                                         requirement_source=engine.requirement_source)
            scenario = scenario.with_changes(name=plan_name(scenario))
            figures = block_result(scenario, evaluate(scenario, PATTERN_RESOLUTION), bid, block)
            if figures.share_within_requirement >= within - _SHARE_SLACK:
                cost = scenario_bid(scenario, bid, block)
                lane.found = found
                plans.append(Plan(scenario, float(cost.total), int(cost.lines), figures.share_within_requirement,
                                  figures.stereo_share, found[3]))
                break
        else:
            lane.found = None
    plans.sort(key=_plan_rank)
    # Over the polygon the bid changes with the spacing between the grid's spacings too: the cheapest plans'
    # spacings are refined on a finer grid around them.
    for k, plan in enumerate(plans[:LOCATED_POLISHED_PLANS]):
        if cancelled is not None and cancelled():
            raise SearchCancelled()
        plans[k] = _polished(plan, bid, block, within, SPACING_STEP_SHARE * base.swath_m)
    plans.sort(key=_plan_rank)
    return plans


def _plan_rank(plan: Plan) -> tuple[float, float, float]:
    return plan.bid_total, float(np.nan_to_num(plan.mean_sigma_z_m, nan=math.inf)), -plan.scenario.altitude_m


def _polished(plan: Plan, bid: BidInputs, block: LocatedBlock, within: float, step_m: float) -> Plan:
    """The plan at the cheapest spacing, over the polygon, of a `LOCATED_POLISH_STEP_M` grid within a grid step."""
    from ..core.evaluation import evaluate
    from ..geo.layout import PATTERN_RESOLUTION

    spacing = plan.scenario.spacing_m
    if spacing <= 0:
        return plan
    fine = LOCATED_POLISH_STEP_M
    tried = np.arange(math.ceil((spacing - step_m) / fine), math.floor((spacing + step_m) / fine) + 1) * fine
    best = plan
    for candidate in tried:
        try:
            scenario = plan.scenario.with_changes(spacing_m=float(candidate))
            if viewing_mode(scenario) is not viewing_mode(plan.scenario):
                continue
            cost = scenario_bid(scenario, bid, block)
        except PlanError:
            continue
        if cost.total >= best.bid_total:
            continue
        evaluation = evaluate(scenario, PATTERN_RESOLUTION)
        figures = block_result(scenario, evaluation, bid, block)
        if figures.share_within_requirement >= within - _SHARE_SLACK:
            best = Plan(scenario.with_changes(name=plan_name(scenario)), float(cost.total), int(cost.lines),
                        figures.share_within_requirement, figures.stereo_share, float(plan.mean_sigma_z_m))
    return best


def _pareto(plans: list[Plan]) -> tuple[Plan, ...]:
    if not plans:
        return ()
    cost = np.array([p.bid_total for p in plans])
    sigma = np.array([p.mean_sigma_z_m for p in plans])
    front = non_dominated(cost, sigma)
    chosen = [p for p, keep in zip(plans, front) if keep]
    return tuple(sorted(chosen, key=lambda p: (p.bid_total, p.mean_sigma_z_m)))


def _lane_of(lanes: list[_Lane], plan: Plan) -> _Lane:
    # A plan refined over a located polygon (`_polished`) may lie between its lane's spacings.
    for same_spacing in (True, False):
        for lane in lanes:
            if lane.found is not None:
                s = plan.scenario
                if (lane.altitudes[0] == s.altitude_m and viewing_mode(s) is lane.config.mode
                        and (lane.config.spacings[lane.found[0]] == s.spacing_m or not same_spacing)
                        and (lane.altitudes[1] == s.altitude2_m)
                        and all(getattr(s, k) == v for k, v in lane.config.changes.items())):
                    return lane
    raise LookupError(plan.scenario.name)


def _binding(base: Scenario, bid: BidInputs, bounds: SearchBounds, engine: _Engine, lanes: list[_Lane],
             plans: list[Plan], altitudes: np.ndarray, block: LocatedBlock | None = None) -> tuple[str, str]:
    best = plans[0]
    lane = _lane_of(lanes, best)
    # The lanes' costs are over the block's extent: compare the best plan's on the same footing.
    best_total = float(lane.config.costs[lane.found[0]])  # type: ignore[index]

    def quoted(config: _Config, lane_altitudes, index: int) -> tuple[float, str]:
        """A plan's bid as the sentence quotes it: over the polygon with a located block (the best plan's
        footing), else over the extent; and its lines and money in words."""
        if block is None:
            return float(config.costs[index]), f"{int(config.lines[index])} lines, {float(config.costs[index]):,.0f}"
        cost = scenario_bid(_scenario_of(config, lane_altitudes, index), bid, block)
        return float(cost.total), f"{cost.lines} lines over the polygon, {cost.total:,.0f}"

    def _scenario_of(config: _Config, lane_altitudes, index: int) -> Scenario:
        return base.with_changes(**_changes(config, lane_altitudes, float(config.spacings[index])),
                                 required_sigma_z_m=engine.required)

    # Would an altitude beyond a bound give a cheaper plan of the same configuration?
    step = bounds.altitude_step_m
    low, high = float(altitudes[0]), float(altitudes[-1])
    for bound, beyond, key, word in ((high, step, "altitude-max", "highest"), (low, -step, "altitude-min", "lowest")):
        if bound not in lane.altitudes:
            continue
        moved = tuple(None if a is None else (a + beyond if a == bound else a) for a in lane.altitudes)
        if moved[0] < base.terrain_m + MIN_HEIGHT_M or (moved[1] is not None and
                                                        moved[1] < base.terrain_m + MIN_HEIGHT_M):
            continue
        if moved[1] is not None and moved[1] >= moved[0]:
            continue
        probe = _Lane(lane.config, moved)  # type: ignore[arg-type]
        engine.extra_candidates += engine.run([probe], None, None)
        if probe.found is not None and lane.config.costs[probe.found[0]] < best_total:
            total, _words = quoted(lane.config, moved, probe.found[0])
            if block is None or total < best.bid_total:
                return key, (f"the {word} altitude allowed ({bound:,.0f} m): at {bound + beyond:,.0f} m the same "
                             f"mode would cost {total:,.0f}")
    if lane.next_class > 0:
        # The same mode and altitude with the next fewer lines.
        cheaper_lane, cheaper_class = lane, lane.next_class - 1
    else:
        # The mode allows no fewer lines: the next cheaper plan of any other mode, n or altitude.
        tried = [(other.config.costs[other.config.classes[c][0]], other.failed_shares.get(c, 0.0), other, c)
                 for other in lanes for c in other.failed_shares
                 if other.config.costs[other.config.classes[c][0]] < best_total]
        if not tried:
            return "geometry", "nothing: no mode within the bounds flies the block with fewer lines"
        _cost, _share, cheaper_lane, cheaper_class = max(tried, key=lambda t: (t[0], t[1]))
    config = cheaper_lane.config
    cheaper = config.classes[cheaper_class]
    shares, stereos, _ = engine.figures(config, [(cheaper_lane.altitudes, int(i)) for i in cheaper], exact=True)
    engine.extra_candidates += len(cheaper)
    pick = int(np.argmax(shares))
    share, stereo = float(shares[pick]), float(stereos[pick])
    index = int(cheaper[pick])
    scenario = _scenario_of(config, cheaper_lane.altitudes, index)
    what = plan_name(scenario)
    total, words = quoted(config, cheaper_lane.altitudes, index)
    if block is not None:  # its shares over the polygon, as the best plan's
        from ..core.evaluation import evaluate
        from ..geo.layout import PATTERN_RESOLUTION

        figures = block_result(scenario, evaluate(scenario, PATTERN_RESOLUTION), bid, block)
        share, stereo = figures.share_within_requirement, figures.stereo_share
    # Over a polygon fewer lines over the extent need not cost less than the best plan's clipped lines.
    which = ("the next cheaper plan" if block is None or total < best.bid_total
             else "the next plan with fewer lines over the polygon's extent")
    fewer = f"{which} ({what}: {words})"
    if stereo < bounds.within - _SHARE_SLACK:
        return "coverage", f"the coverage: {fewer} leaves {percent(1 - stereo)} of the block without stereo"
    return "requirement", (f"the requirement: {fewer} meets σz ≤ {engine.required:,.1f} m over only "
                           f"{percent(share)} of the block")


def _best_share_and_reason(base: Scenario, bounds: SearchBounds, engine: _Engine, lanes: list[_Lane],
                           required: float, plans: list[Plan], altitudes: np.ndarray) -> tuple[float, str]:
    if plans:
        return plans[0].block_share_within_requirement, ""
    tried = sorted((lane for lane in lanes if lane.best_share >= 0), key=lambda lane: -lane.best_share)
    # Screened candidates carry an estimate of their share: the best few lanes' are evaluated in full.
    best_lane, best_share = None, 0.0
    for lane in tried[:REASON_LANES]:
        share = float(engine.figures(lane.config, [(lane.altitudes, lane.best_share_spacing)], exact=True)[0][0])
        engine.extra_candidates += 1
        if best_lane is None or share > best_share:
            best_lane, best_share = lane, share
        lane.best_share = share
    asked = f"σz ≤ {required:,.1f} m" if bounds.requirement_as == "sigma" else \
        f"LE90 ≤ {bounds.required_sigma_z_m or base.required_sigma_z_m:,.1f} m (σz ≤ {required:,.1f} m)"
    if best_lane is None:
        why = ("no altitude within the bounds" if len(altitudes) == 0 else
               "no mode within the bounds has a spacing its rules allow")
        return 0.0, f"no plan meets {asked} over {percent(bounds.within)} of the block: {why}"
    config = best_lane.config
    scenario = base.with_changes(**_changes(config, best_lane.altitudes,
                                            float(config.spacings[best_lane.best_share_spacing])))
    where = f"({plan_name(scenario)})" if best_share > 0 else "(no plan meets it anywhere in the block)"
    return best_share, (f"no plan within the bounds meets {asked} over {percent(bounds.within)} of the block: "
                        f"the best reached {percent(best_share)} {where}")


def plan_json(plan: Plan) -> dict[str, Any]:
    """A plan as SPEC §13's JSON: every scenario field, then its bid total and block figures (and, once
    re-checked over a DEM, its ``terrain`` figures as ``evaluate --json`` gives them)."""
    data = {**plan.scenario.to_dict(), "bid_total": plan.bid_total,
            "block_share_within_requirement": plan.block_share_within_requirement,
            "mean_sigma_z_m": plan.mean_sigma_z_m if math.isfinite(plan.mean_sigma_z_m) else None}
    if plan.terrain is not None:  # re-checked over a DEM: the share and mean above are the DEM's
        data["terrain"] = plan.terrain.to_json()
    return data


def result_json(result: SearchResult) -> dict[str, Any]:
    """The ``optimise --json`` object (SPEC §13)."""
    data: dict[str, Any] = {"candidates": result.candidates, "seconds": round(result.seconds, 3),
                            "best": None if result.best is None else plan_json(result.best)}
    if result.best is None:
        data["reason"] = result.reason
    else:
        data["binding"] = result.binding
    data["pareto"] = [plan_json(p) for p in result.pareto]
    return data
