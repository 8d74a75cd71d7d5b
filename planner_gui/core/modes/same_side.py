"""Parallel lines, same side: n lines every d, all looking the same way (the common mode)."""

from __future__ import annotations

import numpy as np

from ..geometry import Interval, Look, Mode, Reduction, StereoGeometry, has_two_altitudes
from ..plan import Block, LineSet, Track, lines_to_cover_array
from ..plan_error import PlanError
from .base import COMMON_FIELDS, BlockPart, ParallelMode, check_positive_spacing_within, uniform_block


class SameSide(ParallelMode):
    key = "same-side"
    label = "Parallel, same side"
    colour = "2A788E"
    fields = COMMON_FIELDS | {"look", "altitude2_m", "coverage", "reduction", "combination"}
    region_rule = ("n lines every d: the ground every line sees, G from near to near + W − (n − 1)·d "
                   "(n = 2, d = 15 km: 9–31 km, Figure 4).")
    pairs_rule = ("the nearest line paired with each farther one (spacings d, 2d, … (n − 1)·d); "
                  "\"all\" combines them by inverse variance, \"best-pair\" keeps the widest; "
                  "combination \"rigorous\" intersects all the images used at once by least squares instead.")
    lines_rule = "⌈B/d⌉ + (n − 1) lines along the block, every d, all looking the same way."
    cost_rule = "collection W/(4d); reduction n/4 for \"all\", 2/4 for \"best-pair\"."
    block_rule = ("every point of the block takes every line whose swath holds it (SPEC §16); it has stereo where "
                  "two of them converge ≥ 1°, so for d > W/2 part of every strip has none.")

    def claims(self, geometry: StereoGeometry) -> bool:
        return (geometry.mode == Mode.PARALLEL and geometry.look == Look.SAME_SIDE
                and not has_two_altitudes(geometry))

    def check(self, geometry: StereoGeometry) -> None:
        if geometry.spacing_m == 0:
            raise PlanError("spacing_m", geometry.spacing_m,
                            "must be greater than 0 unless the two lines fly at different altitudes "
                            "(altitude2_m)")
        check_positive_spacing_within(geometry, geometry.coverage, f"{geometry.coverage} lines")

    def lines_per_point(self, geometry: StereoGeometry) -> int:
        return geometry.coverage

    def lines_apart(self, geometry: StereoGeometry) -> list[int]:
        n = geometry.coverage
        return [n - 1] if geometry.reduction == Reduction.BEST_PAIR else list(range(1, n))

    def region(self, geometry: StereoGeometry) -> Interval:
        n, near = geometry.coverage, geometry.near_range_m
        return Interval(near, near + geometry.swath_m - (n - 1) * geometry.spacing_m)

    def images_reduced(self, geometry: StereoGeometry) -> int:
        return geometry.coverage if geometry.reduction == Reduction.ALL else 2

    def line_sets(self, geometry: StereoGeometry) -> tuple[LineSet, ...]:
        return (LineSet("A", "length", geometry.spacing_m, 1, geometry.coverage - 1),)

    def lattice(self, geometry, block, spacing_m, altitude_m, altitude2_m):
        # Line n − 1 (0-based) sees the block's edge x = 0 at the near range; the n − 1 lines before
        # it are the farther lines of the first strip.  ⌈B/d⌉ + (n − 1) lines.
        n = geometry.coverage
        count = lines_to_cover_array(block.width_m, spacing_m) + n - 1
        j = np.arange(count.max(initial=0), dtype=float)[:, None]
        first = -geometry.near_range_m - (n - 1) * spacing_m
        across = first + j * spacing_m
        return across, np.ones(across.shape), np.broadcast_to(altitude_m, across.shape), j < count

    def block_parts(self, geometry: StereoGeometry) -> tuple[BlockPart, ...]:
        h = geometry.altitude_m - geometry.terrain_m
        return uniform_block(geometry, geometry.spacing_m, self.region(geometry), [(h, h)])
