"""Parallel lines, opposite side: two lines d apart looking toward each other."""

from __future__ import annotations

import numpy as np

from ..geometry import Interval, Look, Mode, StereoGeometry
from ..plan import Block, LineSet, Track, lines_to_cover_array
from ..plan_error import PlanError
from .base import COMMON_FIELDS, ParallelMode

MIN_REGION_M = 10.0


class OppositeSide(ParallelMode):
    key = "opposite-side"
    label = "Parallel, opposite side"
    colour = "482576"
    far_sign = -1
    fields = COMMON_FIELDS | {"look", "altitude2_m"}
    region_rule = ("two facing lines d apart: where both swaths reach, G1 from max(near, d − near − W) "
                   "to min(near + W, d − near).")
    pairs_rule = "one pair: line 1 and the facing line 2 (at altitude2_m when given), G2 = d − G1."
    lines_rule = "2·⌈B/w⌉ lines: a facing pair for every strip as wide as the region (w)."
    cost_rule = "collection W/(2·w); reduction 2/4."
    block_rule = "a facing pair for every strip w wide: stereo share 1, the block as the region."

    def claims(self, geometry: StereoGeometry) -> bool:
        return geometry.mode == Mode.PARALLEL and geometry.look == Look.OPPOSITE_SIDE

    def region(self, geometry: StereoGeometry) -> Interval:
        near, swath, d = geometry.near_range_m, geometry.swath_m, geometry.spacing_m
        return Interval(max(near, d - near - swath), min(near + swath, d - near))

    def check(self, geometry: StereoGeometry) -> None:
        region = self.region(geometry)
        if region.is_empty or region.width_m < MIN_REGION_M:
            lo, hi = 2 * geometry.near_range_m, 2 * (geometry.near_range_m + geometry.swath_m)
            raise PlanError(
                "spacing_m", geometry.spacing_m,
                f"facing swaths do not overlap: opposite-side spacing must be between {lo:,.0f} and {hi:,.0f} m",
            )

    def line_sets(self, geometry: StereoGeometry) -> tuple[LineSet, ...]:
        return (LineSet("A", "length", self.region(geometry).width_m, 2, 0),)

    def lattice(self, geometry, block, spacing_m, altitude_m, altitude2_m):
        # A facing pair for every strip as wide as the region (w): 2·⌈B/w⌉ lines.
        near, swath, d = geometry.near_range_m, geometry.swath_m, spacing_m
        start = np.maximum(near, d - near - swath)
        width = np.minimum(near + swath, d - near) - start
        strips = lines_to_cover_array(block.width_m, width)
        j = np.arange(2 * strips.max(initial=0))[:, None]
        near_track = (j // 2) * width - start
        far = j % 2 == 1
        across = np.where(far, near_track + d, near_track)
        look = np.where(far, -1.0, 1.0)
        altitude = np.where(far, altitude2_m, altitude_m)
        return across, look, altitude, j < 2 * strips
