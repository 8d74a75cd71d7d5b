"""The cheapest-plan search's space: configurations and lanes (SPEC §13).

A *configuration* (`_Config`) is a registered viewing mode with its coverage
and reduction; its spacings, on a grid no coarser than 0.5 % of the swath plus
the exact spacings where the line count changes, are validated once (at the
bounds' altitudes) and costed once (`bid_cost`: the cost does not depend on the
altitude), and grouped by bid total into classes.  A *lane* (`_Lane`) is a
configuration at one altitude (or pair of altitudes): the unit the engine
(`planner_gui.search.engine`) tries class by class, cheapest first.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..core.cost import BidInputs, bid_cost
from ..core.geometry import Look, Mode, Reduction
from ..core.modes import ParallelMode, ViewingMode, viewing_mode
from ..core.plan import plan_totals
from ..core.plan_error import PlanError
from ..project.scenario import Scenario, with_spacing
from .bounds import SearchBounds, _allowed_modes

SPACING_STEP_SHARE = 0.005
"""The spacing grid's step as a share of the swath (0.5 %)."""
BOUNDARY_TOLERANCE_M = 0.1
"""Where the line count changes between two grid spacings, the spacing is found to this (bisection on cost)."""
MAX_SEARCH_CANDIDATES = 5_000_000
"""The most candidate plans (lanes × their spacings, at worst) one search takes on: 4.2 million (100
altitudes with the two-altitude modes) run in about 0.6 GB and two minutes; 400 altitudes would be 65 million."""


@dataclass(frozen=True)
class _Template:
    """One way of flying, in the file's words; the registry says which mode it is."""

    mode: Mode
    look: Look
    second_altitude: bool
    stacked: bool


TEMPLATES: tuple[_Template, ...] = (
    _Template(Mode.PARALLEL, Look.SAME_SIDE, False, False),
    _Template(Mode.PARALLEL, Look.SAME_SIDE, True, True),
    _Template(Mode.PARALLEL, Look.SAME_SIDE, True, False),
    _Template(Mode.PARALLEL, Look.OPPOSITE_SIDE, False, False),
    _Template(Mode.PARALLEL, Look.OPPOSITE_SIDE, True, False),
    _Template(Mode.RIGHT_ANGLE, Look.SAME_SIDE, False, False),
)


def template_mode(template: _Template) -> ViewingMode | None:
    """The registered mode that claims ``template`` (None if none does)."""
    probe = SimpleNamespace(mode=template.mode, look=template.look, altitude_m=2_000.0,
                            altitude2_m=1_000.0 if template.second_altitude else None, terrain_m=0.0,
                            spacing_m=0.0 if template.stacked else 1_000.0, coverage=2, reduction=Reduction.ALL)
    try:
        return viewing_mode(probe)
    except PlanError:
        return None


@dataclass
class _Config:
    mode: ViewingMode
    template: _Template
    changes: dict[str, Any]
    spacings: np.ndarray
    costs: np.ndarray
    lines: np.ndarray
    prototypes: list[Scenario]
    classes: list[np.ndarray] = field(default_factory=list)


@dataclass
class _Lane:
    config: _Config
    altitudes: tuple[float, float | None]
    next_class: int = 0
    take: int = 4
    done: bool = False
    found: tuple[int, float, float, float] | None = None  # spacing index, share, stereo share, mean σz
    feasible: list[tuple[int, float, float, float]] = field(default_factory=list)  # the found class's, as found
    best_share: float = -1.0
    best_share_spacing: int = -1
    failed_shares: dict[int, float] = field(default_factory=dict)  # class index: best share (or estimate)



def _configs(base: Scenario, bid: BidInputs, bounds: SearchBounds, altitudes: np.ndarray) -> list[_Config]:
    if not isinstance(bounds.max_coverage, int) or not 2 <= bounds.max_coverage <= 20:
        raise PlanError("max_coverage", bounds.max_coverage, "must be a whole number from 2 to 20")
    allowed = _allowed_modes(bounds)
    configs: list[_Config] = []
    seen: set[tuple] = set()
    if len(altitudes) == 0:
        return configs
    for template in TEMPLATES:
        mode = template_mode(template)
        if mode is None or mode not in allowed:
            continue
        if template.second_altitude and len(altitudes) < 2:
            continue
        coverages = range(2, bounds.max_coverage + 1) if mode.applies("coverage") else [None]
        reductions = list(Reduction) if mode.applies("reduction") else [None]
        for n in coverages:
            for reduction in reductions:
                changes: dict[str, Any] = {"mode": template.mode, "look": template.look}
                if n is not None:
                    changes["coverage"] = n
                if reduction is not None:
                    changes["reduction"] = reduction
                if mode.applies("combination"):
                    changes["combination"] = bounds.combination
                # A configuration that pairs and reduces the same images as another is the same plan
                # (best-pair of 2 lines is "all"): search it once.
                probe = SimpleNamespace(**{**vars(base), **changes})
                pairs = (tuple(mode.lines_apart(probe)), mode.lines_per_point(probe)) \
                    if isinstance(mode, ParallelMode) else ()
                key = (mode.key, template, pairs, mode.images_reduced(probe))
                if key in seen:
                    continue
                seen.add(key)
                config = _config(base, bid, mode, template, changes, altitudes)
                if config is not None:
                    configs.append(config)
    return configs


def _prototype_altitudes(template: _Template, altitudes: np.ndarray) -> dict[str, Any]:
    if template.second_altitude:
        return {"altitude_m": float(altitudes[-1]), "altitude2_m": float(altitudes[0])}
    return {"altitude_m": float(altitudes[-1]), "altitude2_m": None}


def _spacing_grid(base: Scenario, template: _Template) -> np.ndarray:
    if template.stacked:
        return np.array([0.0])
    step = SPACING_STEP_SHARE * base.swath_m
    top = 2.0 * (base.near_range_m + base.swath_m)
    return step * np.arange(1, int(top / step) + 1, dtype=float)


def _config(base: Scenario, bid: BidInputs, mode: ViewingMode, template: _Template, changes: dict[str, Any],
            altitudes: np.ndarray) -> _Config | None:
    heights = _prototype_altitudes(template, altitudes)
    spacings, costs, lines, protos = [], [], [], []

    quick = SimpleNamespace(**{**vars(base), **changes, **heights})
    # The bid depends on the spacing only through the lines and line-km of the mode's sets (`bid_cost`):
    # priced once per count, so that the boundaries below cost a line count per step.
    priced: dict[tuple[int, float], Any] = {}

    def cost_at(spacing: float) -> Any:
        quick.spacing_m = float(spacing)
        totals = plan_totals(mode.line_sets(quick), bid.block)
        if totals not in priced:
            priced[totals] = bid_cost(quick, bid, totals)
        return priced[totals]

    def add(spacing: float) -> float | None:
        # The mode's own rules first (cheap, and they refuse most of the grid), then the whole validation.
        quick.spacing_m = float(spacing)
        try:
            if viewing_mode(quick) is not mode:
                return None
            mode.check(quick)
            # The whole validation once per configuration; then only the rules the spacing enters.
            proto = (base.with_changes(**changes, **heights, spacing_m=float(spacing)) if not protos
                     else with_spacing(protos[0], float(spacing)))
        except PlanError:
            return None
        if viewing_mode(proto) is not mode:
            return None
        bid_figures = cost_at(spacing)
        spacings.append(float(spacing))
        costs.append(bid_figures.total)
        lines.append(bid_figures.lines)
        protos.append(proto)
        return bid_figures.total

    grid = _spacing_grid(base, template)
    grid_costs = [add(s) for s in grid]
    # Where the line count changes between two valid grid spacings, find the spacing to 0.1 m.
    for i in range(len(grid) - 1):
        low_cost, high_cost = grid_costs[i], grid_costs[i + 1]
        if low_cost is None or high_cost is None or low_cost == high_cost:
            continue
        low, high = float(grid[i]), float(grid[i + 1])
        while high - low > BOUNDARY_TOLERANCE_M:
            middle = 0.5 * (low + high)
            if cost_at(middle).total == low_cost:
                low = middle
            else:
                high = middle
        for edge in (low, high):
            # A round number of the same line count reads better in a plan (48,000 m, not 48,000.0024 m).
            target = cost_at(edge).total
            for rounded in (round(edge), round(edge, 1), round(edge, 2)):
                if cost_at(float(rounded)).total == target:
                    edge = float(rounded)
                    break
            if edge not in (float(grid[i]), float(grid[i + 1])):
                add(edge)
    if not spacings:
        return None
    order = np.argsort(spacings, kind="stable")
    config = _Config(mode, template, changes, np.asarray(spacings)[order], np.asarray(costs)[order],
                     np.asarray(lines)[order], [protos[i] for i in order])
    unique = np.unique(config.costs)
    config.classes = [np.flatnonzero(config.costs == c) for c in unique]
    return config


def check_search_size(configs: list[_Config], altitudes: np.ndarray, step_m: float) -> int:
    """The most candidates the search could try, refused above `MAX_SEARCH_CANDIDATES` before any work.

    Raises
    ------
    PlanError
        On ``altitude_step_m``: how many altitudes and candidates, and what makes fewer.
    """
    n = len(altitudes)
    pairs = n * (n - 1) // 2
    total = sum(len(c.spacings) * (pairs if c.template.second_altitude else n) for c in configs)
    if total > MAX_SEARCH_CANDIDATES:
        raise PlanError("altitude_step_m", step_m, f"{n} altitudes give up to {total:,} candidate plans (the "
                        f"two-altitude modes try every pair): more than the {MAX_SEARCH_CANDIDATES:,} a search "
                        "holds in memory; use a larger altitude step, a narrower altitude range or fewer modes")
    return total


def _lanes(configs: list[_Config], altitudes: np.ndarray) -> list[_Lane]:
    lanes = []
    levels = [float(a) for a in altitudes]
    for config in configs:
        if config.template.second_altitude:
            # The block figures and the cost are the same whichever line of a pair flies higher
            # (the pair formula is symmetric, the block holds both orders): the higher is altitude_m.
            pairs = [(high, low) for high in levels for low in levels if low < high]
        else:
            pairs = [(a, None) for a in levels]
        lanes.extend(_Lane(config, p) for p in pairs)
    return lanes


def _changes(config: _Config, altitudes: tuple[float, float | None], spacing: float) -> dict[str, Any]:
    return {**config.changes, "altitude_m": altitudes[0], "altitude2_m": altitudes[1], "spacing_m": spacing}

