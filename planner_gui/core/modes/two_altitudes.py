"""Parallel lines at two altitudes (Graham's alternate mode): stacked over one track, or offset."""

from __future__ import annotations

import numpy as np

from ..geometry import Interval, Look, Mode, StereoGeometry, has_two_altitudes, height_above_terrain
from ..plan import Block, LineSet, Track, lines_to_cover, lines_to_cover_array
from .base import COMMON_FIELDS, BlockPart, ParallelMode, check_positive_spacing_within, uniform_block


class _TwoAltitudes(ParallelMode):
    fields = COMMON_FIELDS | {"look", "altitude2_m"}
    pairs_rule = "one pair: the line at altitude_m and the farther line at altitude2_m (general pair of Eq. 1)."

    def region(self, geometry: StereoGeometry) -> Interval:
        near = geometry.near_range_m
        return Interval(near, near + geometry.swath_m - geometry.spacing_m)

    def _claims_two_altitudes(self, geometry: StereoGeometry) -> bool:
        return (geometry.mode == Mode.PARALLEL and geometry.look == Look.SAME_SIDE
                and has_two_altitudes(geometry))


class TwoAltitudesStacked(_TwoAltitudes):
    key = "two-altitudes-stacked"
    label = "Parallel, two altitudes stacked"
    colour = "3E9B36"
    region_rule = "two lines over one track at altitude_m and altitude2_m: G from near to near + W."
    lines_rule = "2·⌈B/W⌉ lines: a track every W, flown once at each altitude."
    cost_rule = "collection 0.5 (two lines per swath width); reduction 2/4."
    block_rule = "each track's two lines see the strip W wide beside it: stereo share 1, the block as the region."

    def claims(self, geometry: StereoGeometry) -> bool:
        return self._claims_two_altitudes(geometry) and geometry.spacing_m == 0

    def line_sets(self, geometry: StereoGeometry) -> tuple[LineSet, ...]:
        return (LineSet("A", "length", geometry.swath_m, 2, 0),)

    def lattice(self, geometry, block, spacing_m, altitude_m, altitude2_m):
        # A track every W flown at both altitudes: 2·⌈B/W⌉ lines.
        strips = lines_to_cover(block.width_m, geometry.swath_m)
        j = np.arange(2 * strips)[:, None]
        across = -geometry.near_range_m + (j // 2) * geometry.swath_m + 0.0 * spacing_m
        altitude = np.where(j % 2 == 0, altitude_m, altitude2_m)
        return across, np.ones(across.shape), altitude, np.ones(across.shape, dtype=bool)


class TwoAltitudesOffset(_TwoAltitudes):
    key = "two-altitudes-offset"
    label = "Parallel, two altitudes offset"
    colour = "7AB648"
    region_rule = "the farther line d behind at altitude2_m: G from near to near + W − d."
    lines_rule = "⌈B/d⌉ + 1 lines every d, alternating between altitude_m and altitude2_m."
    cost_rule = "collection W/(4d), as same-side lines every d; reduction 2/4."
    block_rule = ("lines alternate altitude; every point takes every line whose swath holds it, each at its own "
                  "altitude (SPEC §16): stereo where two of them converge ≥ 1°.")

    def claims(self, geometry: StereoGeometry) -> bool:
        return self._claims_two_altitudes(geometry) and geometry.spacing_m > 0

    def check(self, geometry: StereoGeometry) -> None:
        check_positive_spacing_within(geometry, 2, "2 lines")

    def line_sets(self, geometry: StereoGeometry) -> tuple[LineSet, ...]:
        return (LineSet("A", "length", geometry.spacing_m, 1, 1),)

    def lattice(self, geometry, block, spacing_m, altitude_m, altitude2_m):
        # Line 2 (index 1) is the near line of the block's first strip, at altitude_m; line 1 its farther
        # one; ⌈B/d⌉ + 1 lines alternating altitude.
        count = lines_to_cover_array(block.width_m, spacing_m) + 1
        j = np.arange(count.max(initial=0))[:, None]
        across = -geometry.near_range_m - spacing_m + j * spacing_m
        altitude = np.where(j % 2 == 0, altitude2_m, altitude_m)
        return across, np.ones(across.shape), altitude, j < count

    def block_parts(self, geometry: StereoGeometry) -> tuple[BlockPart, ...]:
        h1, h2 = height_above_terrain(geometry)
        return uniform_block(geometry, geometry.spacing_m, self.region(geometry), [(h1, h2), (h2, h1)])


