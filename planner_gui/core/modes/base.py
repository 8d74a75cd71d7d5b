"""What every viewing mode owns, and the machinery the parallel modes share."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..elevation_error import ErrorBudget, parallel_pair_variances
from ..geometry import Interval, StereoGeometry, height_above_terrain
from ..images import Images, on_earth, stack
from ..plan import MAX_PLAN_LINES, Block, BlockPlan, LineSet, Track, number_lines
from ..plan_error import PlanError
from ..redundancy import combine_inverse_variance

# Fields every mode reads; each mode adds its own (`ViewingMode.fields`).
COMMON_FIELDS: frozenset[str] = frozenset({
    "name", "mode", "altitude_m", "terrain_m", "near_range_m", "swath_m", "spacing_m",
    "sigma_range_m", "sigma_across_m", "sigma_vertical_m", "required_sigma_z_m", "requirement_source",
    "offer_to_client", "earth",
})


@dataclass(frozen=True)
class BlockPart:
    """A share of the block whose points see the same pair geometry.

    Over the part, a point's nearest line is at a ground range spread uniformly
    over ``[start_m, stop_m)``; it has stereo where that range is at most
    ``stereo_stop_m``.  ``heights_m`` are the near and far line's heights above
    the terrain.
    """

    weight: float
    start_m: float
    stop_m: float
    stereo_stop_m: float
    heights_m: tuple[float, float]


class ViewingMode:
    """One viewing mode: its region, pairs, cost, line layout, fields and rules.

    Subclasses set the class attributes and implement the methods; nothing
    outside `planner_gui.core.modes` compares a scenario's mode, look or
    altitudes to pick what to do: it asks ``viewing_mode(scenario)``.
    """

    key: str = ""
    label: str = ""
    colour: str = "808080"
    """The mode's colour where plans are drawn by mode (the workbook's cost charts), as RRGGBB hex."""
    is_2d: bool = False
    sigma_grows_with_range: bool = False
    """True when σz never decreases with the ground range from the lines (the search counts rows by bisection)."""
    fields: frozenset[str] = COMMON_FIELDS
    # The model in words, one sentence each (the Help, the README and the workbook read them).
    region_rule: str = ""
    pairs_rule: str = ""
    lines_rule: str = ""
    cost_rule: str = ""
    block_rule: str = ""

    # -- which scenarios are this mode's ---------------------------------------------------
    def claims(self, geometry: StereoGeometry) -> bool:
        raise NotImplementedError

    def applies(self, field: str) -> bool:
        """True when ``field`` means something in this mode."""
        return field in self.fields

    def check(self, geometry: StereoGeometry) -> None:
        """Raise `PlanError` for the first rule of this mode the scenario breaks."""

    # -- geometry and error ------------------------------------------------------------------
    def region(self, geometry: StereoGeometry) -> Interval:
        raise NotImplementedError

    def variances(self, spec, x_m: np.ndarray, y_m: np.ndarray | None,
                  budget: ErrorBudget) -> dict[str, np.ndarray]:
        """Per-source σz² at the region's sample points (see `evaluation.evaluate`)."""
        raise NotImplementedError

    def block_parts(self, geometry: StereoGeometry) -> tuple[BlockPart, ...] | None:
        """How the block's points are spread over pair geometries; None: as the region."""
        return None

    # -- lines and cost ------------------------------------------------------------------------
    def line_sets(self, geometry: StereoGeometry) -> tuple[LineSet, ...]:
        raise NotImplementedError

    def track_arrays(self, geometry: StereoGeometry, line_set: LineSet, block: Block
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where the plan lays the set's lines over ``block``: across positions (m), ground looks (±1) and
        altitudes (m), in order of position (set A of a parallel mode: its `lattice`)."""
        if not isinstance(self, ParallelMode):
            raise NotImplementedError
        second = geometry.altitude_m if geometry.altitude2_m is None else geometry.altitude2_m
        across, look, altitude, exists = self.lattice(geometry, block, np.array([float(geometry.spacing_m)]),
                                                      np.array([float(geometry.altitude_m)]),
                                                      np.array([float(second)]))
        keep = exists[:, 0]
        across, look, altitude = across[keep, 0], look[keep, 0], altitude[keep, 0]
        order = np.argsort(across, kind="stable")
        return across[order], look[order], altitude[order]

    def tracks(self, geometry: StereoGeometry, line_set: LineSet, block: Block) -> list[Track]:
        across, look, altitude = self.track_arrays(geometry, line_set, block)
        return [Track(float(a), int(g), float(h)) for a, g, h in zip(across, look, altitude)]

    def images_reduced(self, geometry: StereoGeometry) -> int:
        """k of the reduction cost k/4 (Table 1): the images reduced per point."""
        return 2

    def combines_pairs(self, geometry: StereoGeometry) -> bool:
        """True when several pairs sharing an image are combined as if independent (the paper's model)."""
        return False

    def layout(self, geometry: StereoGeometry, block: Block) -> BlockPlan:
        """Every line of the plan over ``block``, numbered in flying order."""
        line_sets = self.line_sets(geometry)
        total = sum(s.count(block) for s in line_sets)
        if total > MAX_PLAN_LINES:
            raise PlanError("spacing_m", geometry.spacing_m,
                            f"the plan has {total:,} lines over the block: more than the {MAX_PLAN_LINES:,} "
                            "the planner lays out one by one")
        sets = [(s, self.tracks(geometry, s, block)) for s in line_sets]
        lines = number_lines(sets, block, geometry.near_range_m, geometry.swath_m)
        return BlockPlan(lines, block, self.label)

    def lines_per_block_width(self, geometry: StereoGeometry) -> float:
        """Flight lines per metre of block width in steady state, Σ per strip / strip, 1/m."""
        return sum(s.per_strip / s.strip_m for s in self.line_sets(geometry))

    def __repr__(self) -> str:
        return f"<viewing mode {self.key}>"


def not_applicable(mode: ViewingMode, field: str, value: object, default: object) -> PlanError:
    if default is None:
        shown = "empty"
    elif isinstance(default, (int, float)):
        shown = f"{default:g}"
    else:
        shown = f'"{default}"'
    return PlanError(field, value, f"does not apply to {mode.label.lower()}: leave it {shown}")


class ParallelMode(ViewingMode):
    """Parallel lines: the nearest line of a point paired with farther ones (Eq. 1, general pair)."""

    far_sign: int = 1
    """+1: the farther line is behind the near one (same side); −1: across the point (opposite side)."""

    def lines_apart(self, geometry: StereoGeometry) -> list[int]:
        """The pairs combined at a point, as how many lines apart their two lines are."""
        return [1]

    def lines_per_point(self, geometry: StereoGeometry) -> int:
        return 2

    def combines_pairs(self, geometry: StereoGeometry) -> bool:
        return len(self.lines_apart(geometry)) > 1

    def pair_offsets(self, geometry: StereoGeometry, ground_range_m: np.ndarray,
                     lines_apart: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Signed offsets g1, g2 of each point (ground range from line 1) from a pair's two paths."""
        g1 = np.asarray(ground_range_m, dtype=float)
        return g1, g1 + self.partner_shift_m(geometry, lines_apart)

    def partner_shift_m(self, geometry: StereoGeometry, lines_apart: int = 1) -> float:
        """Signed offset of a pair's farther path from its near one, in the near line's look, m."""
        return self.far_sign * lines_apart * geometry.spacing_m

    def images_at(self, geometry: StereoGeometry, ground_range_m: np.ndarray,
                  heights_m: tuple[float, float] | None = None) -> tuple[list[np.ndarray], list[float]]:
        """Signed offsets gᵢ (m) and heights vᵢ (m) of every image the mode uses at the points.

        The nearest line first, then the farther line of each of `lines_apart`'s
        pairs: the images the rigorous estimate (`planner_gui.core.rigorous`)
        intersects at once.
        """
        h_near, h_far = heights_m if heights_m is not None else height_above_terrain(geometry)
        g1 = np.asarray(ground_range_m, dtype=float)
        offsets, heights = [g1], [h_near]
        for k in self.lines_apart(geometry):
            offsets.append(self.pair_offsets(geometry, g1, k)[1])
            heights.append(h_far)
        return offsets, heights

    def lattice(self, geometry: StereoGeometry, block: Block, spacing_m: np.ndarray, altitude_m: np.ndarray,
                altitude2_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The lines the plan lays over ``block`` for many spacings and altitudes at once (the one place
        each parallel mode's layout is written).

        ``geometry`` gives the fields the candidates share (coverage, near range, swath); ``spacing_m``,
        ``altitude_m`` and ``altitude2_m`` (the farther line's; ``altitude_m`` when it has none) have
        shape (C,).  Returns across positions (m), ground looks (±1), altitudes (m) and whether the line
        exists, each (N, C) with N the most lines of any candidate.
        """
        raise NotImplementedError

    def region_images(self, geometry: StereoGeometry, ground_range_m: np.ndarray, budget: ErrorBudget,
                      heights_m: tuple[float, float] | None = None) -> Images:
        """The images of the region's points (ground range from line 1): the nearest line and every
        farther line of the mode's combination (same side: all n), as `core.images.Images`."""
        h_near, h_far = heights_m if heights_m is not None else height_above_terrain(geometry)
        g1 = np.asarray(ground_range_m, dtype=float)
        offsets, heights = [g1], [h_near]
        for k in range(1, self.lines_per_point(geometry)):
            offsets.append(self.pair_offsets(geometry, g1, k)[1])
            heights.append(h_far)
        return on_earth(stack(offsets, heights, budget), geometry)

    def pair_variances_at(self, geometry: StereoGeometry, ground_range_m: np.ndarray,
                          budget: ErrorBudget, heights_m: tuple[float, float] | None = None
                          ) -> dict[str, np.ndarray]:
        """Per-source σz² of the mode's combination of pairs (inverse variance, as the paper)."""
        h_near, h_far = heights_m if heights_m is not None else height_above_terrain(geometry)
        pairs = []
        for k in self.lines_apart(geometry):
            g1, g2 = self.pair_offsets(geometry, ground_range_m, k)
            pairs.append(parallel_pair_variances(g1, h_near, g2, h_far, budget))
        variances = dict(combine_inverse_variance(pairs))
        variances["orthogonality"] = np.zeros(())
        return variances

    def variances(self, spec, x_m, y_m, budget):
        return self.pair_variances_at(spec, x_m, budget)


def check_positive_spacing_within(geometry: StereoGeometry, lines: int, what: str) -> None:
    """(lines − 1)·d < W: every line of the combination sees the region."""
    if not (lines - 1) * geometry.spacing_m < geometry.swath_m:
        limit = geometry.swath_m / (lines - 1)
        raise PlanError(
            "spacing_m", geometry.spacing_m,
            f"(coverage − 1) × spacing must be less than the swath: below {limit:,.0f} m for {what}",
        )


def uniform_block(geometry: StereoGeometry, strip_m: float, region: Interval,
                  heights: list[tuple[float, float]]) -> tuple[BlockPart, ...]:
    """Parts for lines every ``strip_m`` whose near line sees a point at G ∈ [near, near + strip)."""
    weight = 1.0 / len(heights)
    start = geometry.near_range_m
    return tuple(BlockPart(weight, start, start + strip_m, region.stop_m, h) for h in heights)
