"""The search with terrain (SPEC §13: "with terrain the block figures over the DEM are used").

The search ranks plans on the flat block's figures; over a DEM a plan can lose ground to shadow and layover
and to the heights of its lines above the terrain.  `over_terrain` re-checks the ranked plans, cheapest
first, with σz at every DEM cell of the located block (`evaluate_terrain`), keeps those that still reach
the share asked for, re-ranks them on the terrain's figures and says when the terrain dropped a cheaper
plan (``binding = "terrain"``) or every plan (``reason``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Callable

from ..core.plan_error import PlanError
from ..geo.located import LocatedBlock
from ..terrain.dem import Dem
from ..terrain.evaluate import TerrainCancelled, TerrainFigures, evaluate_terrain
from ..textformat import percent
from .optimiser import Plan, SearchCancelled, SearchResult, _pareto

TERRAIN_BINDING = "terrain"
KEEP_PLANS = 8
"""Plans kept once re-checked: the cheapest that pass over the DEM (each check is a full DEM evaluation)."""
_SHARE_SLACK = 1e-12


def over_terrain(result: SearchResult, block: LocatedBlock, dem: Dem, run_in_m: float = 0.0,
                 progress: Callable[[float], None] | None = None, cancelled: Callable[[], bool] | None = None,
                 keep: int = KEEP_PLANS) -> SearchResult:
    """``result`` with its plans re-checked and re-ranked over ``dem`` at the located ``block``.

    Parameters
    ----------
    result : SearchResult
        The flat search's result (`planner_gui.search.optimiser.search`).
    block : LocatedBlock
        The project's located block (polygon, heading, planning CRS).
    dem : Dem
        The project's DEM.
    run_in_m : float
        The bid's run-in plus run-out (passed on to the located plan).
    progress, cancelled : callable, optional
        As `search`: the fraction of the plans checked; True stops with `SearchCancelled`.
    keep : int
        Stop once this many plans pass over the DEM (the ranking's cheapest).

    Returns
    -------
    SearchResult
        Plans that reach ``result.within`` over the DEM, cheapest first, their block share and mean σz those
        over the DEM, their ``terrain`` the figures there (LE90, shadow, layover …); the Pareto front of those.
        When the terrain drops the flat search's best, ``binding`` is ``"terrain"`` and ``binding_words``
        names the cheapest dropped plan and its figures; when it drops every plan, no best and ``reason``
        says so with the best share reached over the DEM.  A plan whose swaths the DEM does not cover (the
        modes' footprints differ) is left unchecked and out, and the words name the cheapest such plan.

    Raises
    ------
    PlanError
        The DEM covers none of the plans' swaths (the first plan's message): nothing could be checked.
    SearchCancelled
        ``cancelled()`` returned True.
    """
    if not result.plans:
        return result
    started = time.perf_counter()
    report = progress or (lambda fraction: None)
    stop = cancelled or (lambda: False)
    kept: list[Plan] = []
    dropped: list[tuple[Plan, TerrainFigures]] = []
    unchecked: list[tuple[Plan, PlanError]] = []  # plans whose swaths the DEM does not cover (modes differ)
    checked = 0
    for number, plan in enumerate(result.plans):
        if len(kept) >= keep:
            break
        try:
            figures = evaluate_terrain(plan.scenario, block, dem, run_in_m, cancelled=stop).figures
        except TerrainCancelled:
            raise SearchCancelled() from None
        except PlanError as error:
            unchecked.append((plan, error))
            report((number + 1) / max(len(result.plans), 1))
            continue
        checked += 1
        if figures.share_within_requirement >= result.within - _SHARE_SLACK:
            kept.append(dataclasses.replace(plan, block_share_within_requirement=figures.share_within_requirement,
                                            mean_sigma_z_m=figures.mean_sigma_z_m, terrain=figures))
        else:
            dropped.append((plan, figures))
        report((number + 1) / max(len(result.plans), 1))
    kept.sort(key=lambda p: (p.bid_total, p.mean_sigma_z_m if math.isfinite(p.mean_sigma_z_m) else math.inf))
    cheaper_dropped = [(p, f) for p, f in dropped if not kept or p.bid_total < kept[0].bid_total]
    binding, words, reason = result.binding, result.binding_words, result.reason
    best_share = kept[0].block_share_within_requirement if kept else max(
        (f.share_within_requirement for _p, f in dropped), default=0.0)
    if cheaper_dropped:
        plan, figures = cheaper_dropped[0]
        said = (f"{plan.scenario.name} ({plan.bid_total:,.0f}) meets σz ≤ {result.required_sigma_z_m:,.1f} m "
                f"over {percent(plan.block_share_within_requirement)} of the flat block but over the DEM only "
                f"{percent(figures.share_within_requirement)} (shadow "
                f"{percent(figures.share_shadow)}, layover {percent(figures.share_layover)}, no stereo "
                f"{percent(figures.share_no_stereo)})")
        if kept:
            binding = TERRAIN_BINDING
            words = (f"the terrain: {len(cheaper_dropped)} cheaper plan(s) fail over the DEM; the cheapest, "
                     + said)
        else:
            binding, words = None, ""
            best = max(dropped, key=lambda item: item[1].share_within_requirement)
            reason = (f"no plan checked over the DEM meets σz ≤ {result.required_sigma_z_m:,.1f} m over "
                      f"{percent(result.within)} of the block: the best reached "
                      f"{percent(best[1].share_within_requirement)} ({best[0].scenario.name}); the cheapest, "
                      + said)
    if unchecked and not (kept or dropped):
        raise unchecked[0][1]  # the DEM covers no plan: the caller keeps the flat ranking, with the reason
    cheaper_unchecked = [(p, e) for p, e in unchecked if not kept or p.bid_total < kept[0].bid_total]
    if cheaper_unchecked:
        plan, error = cheaper_unchecked[0]
        note = (f"{len(cheaper_unchecked)} cheaper plan(s) could not be checked over the DEM; the cheapest, "
                f"{plan.scenario.name} ({plan.bid_total:,.0f}): {error.message}")
        if kept:
            words = f"{words}; {note}" if words else note
        else:
            reason = f"{reason}; {note}"
    return dataclasses.replace(result, candidates=result.candidates + checked,
                               seconds=result.seconds + time.perf_counter() - started, plans=tuple(kept),
                               pareto=_pareto(kept), best_share=best_share, binding=binding,
                               binding_words=words, reason=reason)
