"""The cheapest plan that meets the client's accuracy over the whole block (SPEC §13).

From a base scenario (its sensor's near range and swath, its error budget, its
terrain and requirement) and the project's bid inputs, the search tries every
registered viewing mode with every coverage n and reduction that applies,
every altitude (and second altitude) of the bounds and spacings on a grid no
coarser than 0.5 % of the swath, plus the exact spacings where the plan's line
count changes.  A plan is feasible when the block's share within the
requirement (SPEC §10, as `evaluate` computes it) reaches ``within``; its cost
is the bid total in money (`bid_cost`).

How it is organised:

- a *configuration* is a mode with its coverage and reduction; its spacings
  are validated once (at the bounds' altitudes) and costed once: cost does not
  depend on the altitude, and the altitude rules do not depend on the
  spacing, so each candidate's rules are those two checks of
  `Scenario.with_changes`;
- a *lane* is a configuration at one altitude (or pair of altitudes); its
  spacings are grouped by bid total (whole lines) and tried from the cheapest
  group up, until a group has a feasible spacing: that group is the lane's
  cheapest plan, the feasible spacing with the lowest mean σz its plan;
- every round evaluates the next groups of all open lanes at once: the block
  figures of all candidates are the core's (`core.block.parallel_block_figures`:
  the images of every line the plan lays, at the block's samples, combined by
  the scenario's combination — rigorous unless it names paper, SPEC §16), the
  same computation `evaluate` makes, split into parts over the engine's
  threads (one unless asked).

With a located block (`planner_gui.geo`), the strips over the polygon's extent
are a fast first pass: every lane's plan, and the other feasible spacings of
the cheapest lanes' plans, are then costed over the polygon (`scenario_bid`:
the lines laid over it, its area) and checked there (`block_result`: the
shares are areas of the polygon), and ranked on that bid.

The modules: `planner_gui.search.bounds` (what may be tried and must be
reached), `planner_gui.search.space` (the configurations and lanes),
`planner_gui.search.engine` (the vectorised evaluation) and
`planner_gui.search.results` (the plans, the Pareto front, what binds, the
JSON).  This module holds `search` and re-exports the public types
(`SearchBounds`, `Plan`, `SearchResult`, `SearchCancelled`): import them from
here.
"""

from __future__ import annotations

import time

from ..core.cost import BidInputs
from ..geo.located import LocatedBlock
from ..project.scenario import Scenario
from .bounds import (
    DEFAULT_ALTITUDE_ABOVE_TERRAIN_M,
    DEFAULT_ALTITUDE_STEP_M,
    DEFAULT_MAX_COVERAGE,
    SearchBounds,
    _requirement,
    altitude_levels,
    requirement_source_of,
)
from .engine import CancelFlag, ProgressCallback, SearchCancelled, _Engine
from .results import (
    Plan,
    SearchResult,
    _best_share_and_reason,
    _binding,
    _located_plans,
    _pareto,
    _plans,
    plan_json,
    plan_name,
    result_json,
)
from .space import _configs, _lanes, check_search_size

__all__ = [
    "DEFAULT_ALTITUDE_ABOVE_TERRAIN_M", "DEFAULT_ALTITUDE_STEP_M", "DEFAULT_MAX_COVERAGE", "CancelFlag", "Plan",
    "ProgressCallback", "SearchBounds", "SearchCancelled", "SearchResult", "_pareto", "altitude_levels",
    "check_search_size", "plan_json", "plan_name", "requirement_source_of", "result_json", "search",
]


def search(base: Scenario, bid: BidInputs, bounds: SearchBounds = SearchBounds(),
           progress: ProgressCallback | None = None, cancelled: CancelFlag | None = None,
           workers: int | None = None, block: LocatedBlock | None = None) -> SearchResult:
    """The cheapest plans that meet the requirement over the block, ranked, with the Pareto front.

    Parameters
    ----------
    base : Scenario
        Its near range, swath, terrain, error budget and (unless the bounds
        give one) requirement are kept; everything else is searched.
    bid : BidInputs
        The project's bid inputs (the block and the money).
    bounds : SearchBounds
        What may be tried and what must be reached.
    progress : callable, optional
        Called with the fraction done (0–1) after every round.
    cancelled : callable, optional
        Returns True to stop: the search raises `SearchCancelled`.
    workers : int, optional
        Threads for the numerical work (default `engine.DEFAULT_WORKERS`).
    block : LocatedBlock, optional
        The project's located block: plans are costed and checked over its
        polygon (`planner_gui.project.bidding`).  ``bid``'s L × B should be
        the polygon's extent, as `commands.locate_block` sets it.

    Returns
    -------
    SearchResult
        ``best`` is None when no plan within the bounds is feasible; ``reason``
        says what could not be met and the best share reached.

    Raises
    ------
    PlanError
        A bound is out of range (named by its `SearchBounds` field).
    """
    started = time.perf_counter()
    required = _requirement(base, bounds)
    altitudes = altitude_levels(base, bounds)
    configs = _configs(base, bid, bounds, altitudes)
    check_search_size(configs, altitudes, bounds.altitude_step_m)
    lanes = _lanes(configs, altitudes)
    engine = _Engine(base, required, bounds, workers, bid.block)
    try:
        candidates = engine.run(lanes, progress, cancelled)
        plans = _plans(base, engine, lanes, required)
        if block is not None:
            plans = _located_plans(base, bid, block, engine, lanes, bounds.within, cancelled)
        binding, binding_words = _binding(base, bid, bounds, engine, lanes, plans, altitudes, block) \
            if plans else (None, "")
        best_share, reason = _best_share_and_reason(base, bounds, engine, lanes, required, plans, altitudes)
    finally:
        engine.close()
    pareto = _pareto(plans)
    return SearchResult(candidates + engine.extra_candidates, time.perf_counter() - started, tuple(plans),
                        pareto, required, bounds.within, best_share, binding, binding_words, reason)
