"""Statistics over the block (SPEC §10): the stereo share and the block's share within the requirement.

The paper's statistics are over one stereo region.  A bid is for a block, and
the plan must give every point of it the scenario's stereo combination.  For
lines laid every d across the block, a point's nearest line sees it at a
ground range spread uniformly over one strip; where the strip is wider than
the region the farther lines no longer reach and there is no stereo.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .elevation_error import ErrorBudget, total_variance
from .geometry import Interval, sample_points
from ..textformat import percent
from .modes import ParallelMode, ViewingMode
from .rigorous import combined_variances_at


@dataclass(frozen=True)
class BlockFigures:
    """The block's stereo share and share within the requirement (fractions 0–1).

    ``strip_m`` is the width of the strip that repeats across the block and
    ``gap_m`` the width of ground in each strip without stereo (0 when none).
    """

    stereo_share: float
    share_within_requirement: float
    strip_m: float = 0.0
    gap_m: float = 0.0

    @property
    def has_gaps(self) -> bool:
        return self.stereo_share < 1.0

    def gap_words(self, stereo_share: float | None = None, where: str = "the block") -> str:
        """The gap in words, or "" when the whole block has stereo.

        ``stereo_share`` and ``where`` let a located block say its own share of its polygon.
        """
        if not self.has_gaps:
            return ""
        missing = 1.0 - (self.stereo_share if stereo_share is None else stereo_share)
        return (f"{percent(missing)} of {where} has no stereo: a gap {self.gap_m / 1000:,.1f} km wide "
                f"in every {self.strip_m / 1000:,.1f} km strip")


def block_figures(spec, mode: ViewingMode, budget: ErrorBudget, resolution: int,
                  region_share_within: float) -> BlockFigures:
    """The block figures of a scenario (SPEC §10).

    Modes that lay a pair or a crossing for every strip as wide as their region
    (opposite side, stacked, right angle) give the block the region's
    distribution: stereo share 1 and the region's share within the requirement.
    Lines every d (same side, two altitudes offset) give each point a nearest
    line at G ∈ [near, near + d), uniformly: σz is sampled at ``resolution``
    cell centres of that strip for each of the mode's `BlockPart`s, and points
    without stereo count as failing the requirement.  σz is the scenario's
    combination's (``paper`` or ``rigorous``, SPEC §15).
    """
    parts = mode.block_parts(spec)
    if parts is None or not isinstance(mode, ParallelMode):
        return BlockFigures(1.0, region_share_within)
    stereo = within = 0.0
    strip = gap = 0.0
    for part in parts:
        strip = part.stop_m - part.start_m
        covered = min(max(part.stereo_stop_m - part.start_m, 0.0), strip)
        gap = strip - covered
        ground_range = sample_points(Interval(part.start_m, part.stop_m), resolution)
        sigma = np.sqrt(total_variance(combined_variances_at(mode, spec, ground_range, budget, part.heights_m)))
        meets = (ground_range <= part.stereo_stop_m) & (sigma <= spec.required_sigma_z_m)
        stereo += part.weight * covered / strip
        within += part.weight * np.count_nonzero(meets) / ground_range.size
    return BlockFigures(min(stereo, 1.0), float(within), strip, gap)


MAX_STRIPS = 20_000


def stereo_intervals(figures: BlockFigures, width_m: float
                     ) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
    """Across-block intervals (m, from the block's edge) with and without stereo.

    Strip k of the block starts at k·strip; its first ``strip − gap`` metres
    have the stereo combination (the nearest line sees them from near range
    on), the rest does not.  Without gaps the whole width has stereo.
    """
    if not figures.has_gaps or figures.strip_m <= 0 or width_m / figures.strip_m > MAX_STRIPS:
        return [(0.0, width_m)], []
    stereo, gaps = [], []
    covered = figures.strip_m - figures.gap_m
    start = 0.0
    while start < width_m:
        stereo.append((start, min(start + covered, width_m)))
        if start + covered < width_m:
            gaps.append((start + covered, min(start + figures.strip_m, width_m)))
        start += figures.strip_m
    return stereo, gaps


def within_intervals(spec, mode: ViewingMode, budget: ErrorBudget, width_m: float, resolution: int = 512
                     ) -> list[tuple[float, float]] | None:
    """Across-block intervals (m) where σz ≤ the requirement, for modes with lines every d; None for modes
    whose block is distributed as their region (the region's share holds anywhere in the block).

    Strip k of the block is seen as the mode's block part ``k mod (number of parts)`` (two altitudes
    offset alternate their pairing from strip to strip); σz is sampled at ``resolution`` cell centres of
    each strip and contiguous runs that meet the requirement become intervals.
    """
    parts = mode.block_parts(spec)
    if parts is None or not isinstance(mode, ParallelMode):
        return None
    runs_by_part = []
    for part in parts:
        step = (part.stop_m - part.start_m) / resolution
        ground_range = sample_points(Interval(part.start_m, part.stop_m), resolution)
        sigma = np.sqrt(total_variance(combined_variances_at(mode, spec, ground_range, budget, part.heights_m)))
        meets = (ground_range <= part.stereo_stop_m) & (sigma <= spec.required_sigma_z_m)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], meets.view(np.int8), [0]])))
        runs_by_part.append([(a * step, b * step) for a, b in zip(edges[::2], edges[1::2])])
    strip = parts[0].stop_m - parts[0].start_m
    if width_m / strip > MAX_STRIPS:
        return None
    intervals: list[tuple[float, float]] = []
    k = 0
    while k * strip < width_m:
        for a, b in runs_by_part[k % len(parts)]:
            lo, hi = k * strip + a, min(k * strip + b, width_m)
            if hi > lo:
                intervals.append((lo, hi))
        k += 1
    return intervals


@dataclass(frozen=True)
class BlockProfile:
    """σz across the block, sampled at cell centres (a parallel mode's σz is the same all along the block).

    ``ground_range_m`` is the ground range from each point's nearest line,
    ``stereo`` is False where the point has no stereo combination, and
    ``sigma_z_m`` is NaN there; ``sources_m`` holds each source's σz (m).
    """

    across_m: np.ndarray
    ground_range_m: np.ndarray
    stereo: np.ndarray
    sigma_z_m: np.ndarray
    sources_m: dict[str, np.ndarray]
    strip_m: float


def block_profile(spec, mode: ViewingMode, budget: ErrorBudget, width_m: float, samples: int
                  ) -> BlockProfile | None:
    """σz at ``samples`` cell centres across a block ``width_m`` wide, from each point's nearest line.

    A point at across position u in strip k (strips of width s from the block's
    edge) is seen from near range on: G = start + (u − k·s).  Modes with lines
    every d (`ViewingMode.block_parts`) see strip k as part ``k mod (number of
    parts)`` (two altitudes offset alternate their heights) and have stereo
    where G ≤ the part's ``stereo_stop_m``; modes whose block is their region
    repeated (opposite side, stacked) tile the region, strip s = its width.
    None for modes that are not parallel (right angle's region is 2-D).
    """
    if not isinstance(mode, ParallelMode):
        return None
    parts = mode.block_parts(spec)
    if parts is None:
        region = mode.region(spec)
        starts, stops, heights = [region.start_m], [region.stop_m], [None]
        strip = region.width_m
    else:
        starts = [p.start_m for p in parts]
        stops = [p.stereo_stop_m for p in parts]
        heights = [p.heights_m for p in parts]
        strip = parts[0].stop_m - parts[0].start_m
    across = sample_points(Interval(0.0, width_m), samples)
    strip_index = np.floor(across / strip).astype(np.int64)
    which = strip_index % len(starts)
    ground_range = np.empty_like(across)
    stereo = np.empty(across.shape, dtype=bool)
    sources: dict[str, np.ndarray] = {}
    total = np.full(across.shape, np.nan)
    for part, (start, stop, part_heights) in enumerate(zip(starts, stops, heights)):
        mask = which == part
        if not mask.any():
            continue
        g = start + (across[mask] - strip_index[mask] * strip)
        ground_range[mask] = g
        stereo[mask] = g <= stop * (1 + 1e-12)
        variances = combined_variances_at(mode, spec, g, budget, part_heights)
        for source, variance in variances.items():
            values = sources.setdefault(source, np.full(across.shape, np.nan))
            values[mask] = np.sqrt(np.broadcast_to(np.asarray(variance, dtype=float), g.shape))
        total[mask] = np.sqrt(np.broadcast_to(total_variance(variances), g.shape))
    total[~stereo] = np.nan
    for values in sources.values():
        values[~stereo] = np.nan
    return BlockProfile(across, ground_range, stereo, total, sources, float(strip))
