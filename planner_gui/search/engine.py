"""The cheapest-plan search's vectorised evaluation (SPEC §13, §16).

`_Engine` gives the block figures (share within the requirement, stereo share,
mean σz) of many candidates of one configuration at once: those of
`core.block.parallel_block_figures` and `core.block.rectangle_figures_batch`,
the same computation `evaluate` makes (the images of every line the plan lays,
at the block's samples, combined by the scenario's combination — rigorous
unless it names paper, SPEC §16), split into parts over the threads.  Its
rounds try every open lane's next bid classes (`planner_gui.search.space`)
until each lane has a feasible spacing or none is left; a screen on a subset of
the samples first rejects the candidates that could not reach ``within``.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Sequence

import numpy as np

from ..core.block import block_sample_count, parallel_block_figures, rectangle_figures_batch, reduction_of
from ..core.elevation_error import ErrorBudget
from ..core.evaluation import error_budget
from ..core.geometry import Combination, Interval, Reduction, sample_points
from ..core.modes import ParallelMode, ViewingMode
from ..core.plan import Block
from ..project.scenario import Scenario
from .bounds import SearchBounds, requirement_source_of
from .space import _Config, _Lane

DEFAULT_WORKERS = 1
"""Threads of the search's engine unless asked (`search`'s ``workers``)."""

PARTS_PER_WORKER = 2
MIN_PART = 64
"""Candidates below which one call takes them all (the threads' hand-over costs more than it saves)."""
MAX_CANDIDATES_PER_LANE_ROUND = 32
MAX_ITEMS_PER_CALL = 8_192
"""Candidates evaluated in one vectorised call: the transient arrays stay bounded whatever the lane count."""
SCREEN_STRIDE = 8
SCREEN_STRIDES = (64, SCREEN_STRIDE)
_SHARE_SLACK = 1e-12

ProgressCallback = Callable[[float], None]
CancelFlag = Callable[[], bool]


class SearchCancelled(Exception):
    """The cancel flag was raised: the search stopped and returned nothing."""


class _Engine:
    """Block figures of many candidates at once (share within, stereo share, mean σz)."""

    def __init__(self, base: Scenario, required: float, bounds: SearchBounds, workers: int | None,
                 block: Block) -> None:
        self.block = block
        self.required = required
        self.requirement_source = requirement_source_of(base, bounds)
        self.within = bounds.within
        self.resolution = bounds.resolution
        self.budget: ErrorBudget = error_budget(base)
        self.terrain = base.terrain_m
        # One thread by default: the engine's numpy steps are short, so a second thread mostly waits for the
        # GIL (measured: the default search 1.3–1.8 s on one thread, 1.5–1.9 s and 40 % more CPU on two).
        count = workers if workers is not None else DEFAULT_WORKERS
        self.workers = max(1, count)
        self.pool = ThreadPoolExecutor(max_workers=count) if count > 1 else None
        self.extra_candidates = 0

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True)

    def _map(self, function, items):
        if self.pool is None or len(items) < 2:
            return [function(item) for item in items]
        return list(self.pool.map(function, items))

    def run(self, lanes: list[_Lane], progress: ProgressCallback | None, cancelled: CancelFlag | None) -> int:
        """Try every open lane's cheapest untried spacing groups until each has a plan or none is left."""
        total = sum(len(lane.config.spacings) for lane in lanes) or 1
        done_candidates = 0
        while True:
            if cancelled is not None and cancelled():
                raise SearchCancelled()
            open_lanes = [lane for lane in lanes if not lane.done]
            if not open_lanes:
                break
            requests: dict[int, list[tuple[_Lane, list[np.ndarray]]]] = {}
            for lane in open_lanes:
                classes, taken = [], 0
                while lane.next_class + len(classes) < len(lane.config.classes) and taken < lane.take:
                    cls = lane.config.classes[lane.next_class + len(classes)]
                    classes.append(cls)
                    taken += len(cls)
                lane.take = min(2 * lane.take, MAX_CANDIDATES_PER_LANE_ROUND)
                requests.setdefault(id(lane.config), []).append((lane, classes))
            for group in requests.values():
                config = group[0][0].config
                chosen = [(lane, cls) for lane, classes in group for cls in classes]
                index = np.concatenate([cls for _lane, cls in chosen]).astype(np.intp)
                first = np.concatenate([np.full(len(cls), lane.altitudes[0]) for lane, cls in chosen])
                second = np.concatenate([np.full(len(cls), lane.altitudes[0] if lane.altitudes[1] is None
                                                 else lane.altitudes[1]) for lane, cls in chosen])
                parts = [self.figures_of(config, index[k: k + MAX_ITEMS_PER_CALL], first[k: k + MAX_ITEMS_PER_CALL],
                                         second[k: k + MAX_ITEMS_PER_CALL])
                         for k in range(0, len(index), MAX_ITEMS_PER_CALL)] or [self.figures(config, [])]
                share, stereo, mean = (np.concatenate([p[n] for p in parts]) for n in range(3))
                done_candidates += len(index)
                at = 0
                for lane, classes in group:
                    for cls in classes:
                        part = slice(at, at + len(cls))
                        at += len(cls)
                        if lane.done:
                            continue
                        self._judge(lane, cls, share[part], stereo[part], mean[part])
                    if not lane.done and lane.next_class >= len(lane.config.classes):
                        lane.done = True
            if progress is not None:
                progress(min(done_candidates / total, 1.0))
        if progress is not None:
            progress(1.0)
        return done_candidates

    def _judge(self, lane: _Lane, cls: np.ndarray, share: np.ndarray, stereo: np.ndarray,
               mean: np.ndarray) -> None:
        best = int(np.argmax(share))
        if share[best] > lane.best_share:
            lane.best_share, lane.best_share_spacing = float(share[best]), int(cls[best])
        feasible = share >= self.within - _SHARE_SLACK
        if feasible.any():
            ranked = np.where(feasible, np.nan_to_num(mean, nan=np.inf), np.inf)
            pick = int(np.argmin(ranked))
            lane.found = (int(cls[pick]), float(share[pick]), float(stereo[pick]), float(mean[pick]))
            lane.feasible = [(int(cls[k]), float(share[k]), float(stereo[k]), float(mean[k]))
                             for k in np.flatnonzero(feasible)]
            lane.done = True
        else:
            lane.failed_shares[lane.next_class] = float(share[best])
            lane.next_class += 1

    def figures(self, config: _Config, items: Sequence[tuple[tuple[float, float | None], int]],
                exact: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Block share within the requirement, stereo share and mean σz of (altitudes, spacing index) items.

        Unless ``exact``, a candidate that a screen on a subset of its samples proves infeasible gets the
        screen's share (an estimate, below ``within``) and a NaN mean.
        """
        index = np.fromiter((i for _alt, i in items), dtype=np.intp, count=len(items))
        altitude = np.fromiter((alt[0] for alt, _i in items), dtype=float, count=len(items))
        altitude2 = np.fromiter((alt[0] if alt[1] is None else alt[1] for alt, _i in items), dtype=float,
                                count=len(items))
        return self.figures_of(config, index, altitude, altitude2, exact)

    def figures_of(self, config: _Config, index: np.ndarray, altitude: np.ndarray, altitude2: np.ndarray,
                   exact: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`figures` of the candidates given as arrays: spacing indices, altitudes and second altitudes (the
        first where the lane has none)."""
        # The prototypes are validated scenarios; a candidate differs only in its altitudes, whose rules
        # were checked lane by lane, so its spacing and altitudes are all the mode reads.
        mode = config.mode
        if isinstance(mode, ParallelMode):
            return self._parallel(mode, config.prototypes[0], config.spacings[index], altitude, altitude2, exact)
        return self._two_dimensional(mode, config.prototypes[0], config.spacings[index], altitude, exact)

    def _parallel(self, mode: ParallelMode, geometry: Scenario, spacing: np.ndarray, altitude: np.ndarray,
                  altitude2: np.ndarray, exact: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The block figures of `core.block.parallel_block_figures` (what `evaluate` gives), in parts over
        the threads.

        Unless ``exact``, a screen on every `SCREEN_STRIDE`-th sample first: a candidate whose share could
        not reach ``within`` even if every unscreened sample passed is infeasible for certain.
        """
        x = sample_points(Interval(0.0, self.block.width_m), block_sample_count(self.resolution))
        count = len(spacing)
        share = np.zeros(count)
        stereo = np.zeros(count)
        mean = np.full(count, np.nan)
        budget, required, block = self.budget, self.required, self.block

        def part_figures(indices: np.ndarray, samples: np.ndarray, bound: bool) -> tuple[np.ndarray, ...]:
            # ``bound``: the least squares of all the images (a bound on best-pair's share within).
            return parallel_block_figures(geometry, mode, budget, block, samples, required, spacing[indices],
                                          altitude[indices], altitude2[indices],
                                          combination=Combination.RIGOROUS if bound else None,
                                          reduction=Reduction.ALL if bound else None)

        def run(indices: np.ndarray, samples: np.ndarray, bound: bool = False) -> tuple[np.ndarray, ...]:
            pieces = min(len(indices), self.workers * PARTS_PER_WORKER) if len(indices) >= MIN_PART else 1
            parts = np.array_split(indices, max(pieces, 1))
            results = self._map(lambda part: part_figures(part, samples, bound), parts)
            return tuple(np.concatenate([r[k] for r in results]) for k in range(3))

        everyone = np.arange(count)
        full = everyone
        if not exact:
            # Screens on the same cells, coarse first: the block's two edge cells (where fewest lines reach)
            # and every stride-th; a candidate that could not reach ``within`` even if every unscreened cell
            # passed is infeasible for certain.  Best-pair (every pair of a point's images tried) is first
            # screened by the least squares of all its images, never less accurate than any pair of them
            # at any point (its share within is an upper bound), at a cost linear in the images.
            screens = [(stride, False) for stride in SCREEN_STRIDES]
            if count and reduction_of(geometry) == Reduction.BEST_PAIR:
                screens = [(stride, True) for stride in (*SCREEN_STRIDES, 1)] + screens
            for stride, bound in screens:
                if len(full) == 0 or (stride > 1 and len(x) < 8 * stride):
                    continue
                cells = (np.arange(len(x)) if stride == 1 else
                         np.unique(np.concatenate([[0, len(x) - 1], np.arange(stride // 2, len(x), stride)])))
                sub_share, sub_stereo, _sub_mean = run(full, x[cells], bound)
                upper = (sub_share * len(cells) + (len(x) - len(cells))) / len(x)
                passed = upper >= self.within - _SHARE_SLACK
                rejected = full[~passed]
                share[rejected], stereo[rejected] = sub_share[~passed], sub_stereo[~passed]
                full = full[passed]
        if len(full):
            share[full], stereo[full], mean[full] = run(full, x)
        return share, stereo, mean

    def _two_dimensional(self, mode: ViewingMode, geometry: Scenario, spacing: np.ndarray, altitude: np.ndarray,
                         exact: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A 2-D mode: the block figures of `core.block.rectangle_figures_batch` (what `evaluate` gives); unless
        ``exact``, the mean σz only of the plans whose share reaches ``within`` (NaN for the others, as the
        parallel modes' screen)."""
        mean_from = None if exact else self.within - _SHARE_SLACK
        indices = np.arange(len(spacing))
        pieces = min(len(indices), self.workers * PARTS_PER_WORKER) if len(indices) >= MIN_PART else 1
        results = self._map(lambda part: rectangle_figures_batch(
            geometry, mode, self.budget, self.block, self.resolution, self.required, spacing[part], altitude[part],
            mean_from), np.array_split(indices, max(pieces, 1)))
        return tuple(np.concatenate([r[k] for r in results]) for k in range(3))  # type: ignore[return-value]

