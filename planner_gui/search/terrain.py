"""The search with terrain (SPEC §13: "with terrain the block figures over the DEM are used"; §19).

The search ranks plans on the flat block's figures; over a DEM a plan can lose ground to shadow and layover
and to the heights of its lines above the terrain.  `over_terrain` screens every ranked plan on an overview
of the DEM (`terrain.overview.overview`: cells `screen_factor` × as large, their mean height, more than `SCREEN_CELLS`
in the block), then checks the finalists — the plans the overview puts within `SCREEN_SLACK` of the share asked
for — cheapest first with σz at every DEM cell of the located block (`evaluate_terrain`), keeps those that
still reach it, re-ranks them on the terrain's figures and says when the terrain dropped a cheaper plan
(``binding = "terrain"``) or every plan (``reason``), and how many plans it screened and checked.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Callable

from ..core.plan_error import PlanError
from ..geo.located import LocatedBlock
from ..terrain.dem import Dem
from ..terrain.evaluate import TerrainCancelled, TerrainFigures
from ..terrain.overview import overview_factor
from ..terrain.source import DemSource, cell_probe, dem_overview, reach, terrain_figures
from ..textformat import counted, percent
from .optimiser import Plan, SearchCancelled, SearchResult, _pareto

TERRAIN_BINDING = "terrain"
KEEP_PLANS = 8
"""Plans kept once re-checked: the cheapest that pass over the DEM (each check is a full DEM evaluation)."""
_SHARE_SLACK = 1e-12
SCREEN_CELLS = 10_000
"""The screen's overview holds more than this many of the block's cells and at most 4 × as many
(`screen_factor`); a DEM with at most 4 × this many in the block is not screened: every plan is checked."""
SCREEN_SLACK = 0.05
"""How far below the share asked for a plan's share on the overview may fall and the plan still be checked
at full resolution (the overview smooths the ridges: its shadow and layover are not the DEM's)."""


@dataclass(frozen=True)
class TerrainSearchResult(SearchResult):
    """`SearchResult` over the DEM, with how the plans were screened and checked."""

    screened: int = 0
    """Plans evaluated on the DEM's overview (0: the DEM is small enough to check every plan)."""
    checked: int = 0
    """Plans evaluated at the DEM's full resolution."""
    overview_factor: int = 1
    """The overview's cells are this many DEM cells a side."""


def screen_factor(dem: DemSource, block: LocatedBlock) -> int:
    """The screen's overview cell in DEM cells a side (1: no overview): `terrain.overview.overview_factor`'s
    one rule asked for at most 4 × `SCREEN_CELLS` cells in the block, so it holds more than `SCREEN_CELLS`
    (its guarantee when k > 1) — enough for the screen to keep the finalists (SPEC §19)."""
    return overview_factor(cell_probe(dem, block), block.frame.polygon_en.area, 4 * SCREEN_CELLS)


def over_terrain(result: SearchResult, block: LocatedBlock, dem: DemSource, run_in_m: float = 0.0,
                 progress: Callable[[float], None] | None = None, cancelled: Callable[[], bool] | None = None,
                 keep: int = KEEP_PLANS, screen: bool = True) -> TerrainSearchResult:
    """``result`` with its plans re-checked and re-ranked over ``dem`` at the located ``block``.

    Parameters
    ----------
    result : SearchResult
        The flat search's result (`planner_gui.search.optimiser.search`).
    block : LocatedBlock
        The project's located block (polygon, heading, planning CRS).
    dem : Dem or DemFile
        The project's DEM (a `DemFile`: its overview read under the plans' ground, the checks by windows).
    run_in_m : float
        The bid's run-in plus run-out (passed on to the located plan).
    progress, cancelled : callable, optional
        As `search`: ``progress(fraction)``, 0 … 1, rising within each plan's evaluation too (the screen on the
        overview fills the first half when there is one, the checks at full resolution the rest; 1 at the
        end, also when the checks stop early at ``keep`` plans); ``cancelled()`` True stops with
        `SearchCancelled`.
    keep : int
        Stop once this many plans pass over the DEM (the ranking's cheapest).
    screen : bool
        Screen the plans on the DEM's overview first (False: check them all in order at full resolution).

    Returns
    -------
    TerrainSearchResult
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

    def within(low: float, high: float) -> Callable[[float], None]:
        """One plan's evaluation reported as the share ``low`` … ``high`` of the whole."""
        return lambda fraction: report(high if fraction >= 1.0 else low + (high - low) * max(fraction, 0.0))

    report(0.0)
    kept: list[Plan] = []
    dropped: list[tuple[Plan, TerrainFigures]] = []
    unchecked: list[tuple[Plan, PlanError]] = []  # plans whose swaths the DEM does not cover (modes differ)
    checked = 0
    factor = screen_factor(dem, block) if screen else 1
    finalists = list(result.plans)
    screened_out: set[int] = set()
    if factor > 1:
        under = None if isinstance(dem, Dem) else reach(block, [plan.scenario for plan in result.plans], run_in_m)
        coarse = dem_overview(dem, factor, under)
        finalists = []
        share = 0.5 / len(result.plans)
        for number, plan in enumerate(result.plans):
            try:
                figures = terrain_figures(plan.scenario, block, coarse, run_in_m,
                                          within(number * share, (number + 1) * share), stop)
            except TerrainCancelled:
                raise SearchCancelled() from None
            except PlanError:  # the overview's edge: the full resolution says
                finalists.append(plan)
            else:
                if figures.share_within_requirement >= result.within - SCREEN_SLACK:
                    finalists.append(plan)
                else:
                    dropped.append((plan, figures))
                    screened_out.add(id(plan))
            report((number + 1) * share)
    start = 0.5 if factor > 1 else 0.0
    step = (1.0 - start) / max(len(finalists), 1)
    for number, plan in enumerate(finalists):
        if len(kept) >= keep:
            break
        try:
            figures = terrain_figures(plan.scenario, block, dem, run_in_m,
                                      within(start + number * step, start + (number + 1) * step), stop)
        except TerrainCancelled:
            raise SearchCancelled() from None
        except PlanError as error:
            unchecked.append((plan, error))
            report(start + (number + 1) * step)
            continue
        checked += 1
        if figures.share_within_requirement >= result.within - _SHARE_SLACK:
            kept.append(dataclasses.replace(plan, block_share_within_requirement=figures.share_within_requirement,
                                            mean_sigma_z_m=figures.mean_sigma_z_m, terrain=figures))
        else:
            dropped.append((plan, figures))
        report(start + (number + 1) * step)
    dropped.sort(key=lambda item: result.plans.index(item[0]))
    kept.sort(key=lambda p: (p.bid_total, p.mean_sigma_z_m if math.isfinite(p.mean_sigma_z_m) else math.inf))
    cheaper_dropped = [(p, f) for p, f in dropped if not kept or p.bid_total < kept[0].bid_total]
    binding, words, reason = result.binding, result.binding_words, result.reason
    best_share = kept[0].block_share_within_requirement if kept else max(
        (f.share_within_requirement for _p, f in dropped), default=0.0)
    if cheaper_dropped:
        plan, figures = cheaper_dropped[0]
        over = f"the DEM's overview (1/{factor})" if id(plan) in screened_out else "the DEM"
        said = (f"{plan.scenario.name} ({plan.bid_total:,.0f}) meets σz ≤ {result.required_sigma_z_m:,.1f} m "
                f"over {percent(plan.block_share_within_requirement)} of the flat block but over {over} only "
                f"{percent(figures.share_within_requirement)} (shadow "
                f"{percent(figures.share_shadow)}, layover {percent(figures.share_layover)}, no stereo "
                f"{percent(figures.share_no_stereo)})")
        if kept:
            binding = TERRAIN_BINDING
            words = (f"the terrain: {counted(len(cheaper_dropped), 'cheaper plan')} "
                     f"{'fails' if len(cheaper_dropped) == 1 else 'fail'} over the DEM; the cheapest, "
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
        note = (f"{counted(len(cheaper_unchecked), 'cheaper plan')} could not be checked over the DEM; the cheapest, "
                f"{plan.scenario.name} ({plan.bid_total:,.0f}): {error.message}")
        if kept:
            words = f"{words}; {note}" if words else note
        else:
            reason = f"{reason}; {note}"
    report(1.0)  # also when the checks stopped at `keep` plans before the last finalist
    fields = {field.name: getattr(result, field.name) for field in dataclasses.fields(SearchResult)}
    return TerrainSearchResult(**{**fields, "candidates": result.candidates + checked,
                                  "seconds": result.seconds + time.perf_counter() - started, "plans": tuple(kept),
                                  "pareto": _pareto(kept), "best_share": best_share, "binding": binding,
                                  "binding_words": words, "reason": reason},
                               screened=len(result.plans) if factor > 1 else 0, checked=checked,
                               overview_factor=factor)
