"""Right angle: two sets of lines crossing at 90°, each point measured by its nearest crossing pair (Eq. 11)."""

from __future__ import annotations

import numpy as np

from ..elevation_error import ErrorBudget, right_angle_variances
from ..geometry import Interval, Mode, StereoGeometry, height_above_terrain
from ..plan import Block, LineSet, Track, lines_to_cover_array
from ..plan_error import PlanError
from .base import COMMON_FIELDS, ViewingMode


class RightAngle(ViewingMode):
    key = "right-angle"
    label = "Right angle"
    colour = "D9822B"
    is_2d = True
    sigma_grows_with_range = True  # Eq. 11 grows with x and y (x, y ≥ 0)
    fields = (COMMON_FIELDS - {"earth"}) | {"sigma_ortho_deg"}  # Eq. 11 is flat
    region_rule = "lines every d in both directions: x, y from near to near + d (d = W: single coverage)."
    pairs_rule = "the nearest line of each set (Eq. 11); coverage and reduction do not apply."
    lines_rule = "⌈B/d⌉ + 1 lines along the block and ⌈L/d⌉ + 1 across it, every d."
    cost_rule = "collection W/(2d); reduction 2/4 (single coverage, d = W, costs 1)."
    block_rule = "a crossing for every cell d × d: stereo share 1, the block as the region."

    def claims(self, geometry: StereoGeometry) -> bool:
        return geometry.mode == Mode.RIGHT_ANGLE

    def check(self, geometry: StereoGeometry) -> None:
        if not 0 < geometry.spacing_m <= geometry.swath_m:
            raise PlanError(
                "spacing_m", geometry.spacing_m,
                f"right-angle spacing must be greater than 0 and at most the swath ({geometry.swath_m:,.0f} m)",
            )

    def region(self, geometry: StereoGeometry) -> Interval:
        return Interval(geometry.near_range_m, geometry.near_range_m + geometry.spacing_m)

    def variances(self, spec, x_m: np.ndarray, y_m: np.ndarray | None,
                  budget: ErrorBudget) -> dict[str, np.ndarray]:
        h = height_above_terrain(spec)[0]
        return right_angle_variances(x_m, x_m if y_m is None else y_m, h, budget)

    def line_sets(self, geometry: StereoGeometry) -> tuple[LineSet, ...]:
        d = geometry.spacing_m
        return (LineSet("A", "length", d, 1, 1), LineSet("B", "width", d, 1, 1))

    def track_arrays(self, geometry: StereoGeometry, line_set: LineSet, block: Block):
        j = np.arange(line_set.count(block), dtype=float)
        return (-geometry.near_range_m + j * geometry.spacing_m, np.ones(j.shape),
                np.full(j.shape, float(geometry.altitude_m)))

    def nearest_track_candidates(self, geometry: StereoGeometry, set_index: int, block: Block,
                                 spacing_m: np.ndarray, points_m: np.ndarray) -> np.ndarray:
        """Across positions (m), shape (5, C, P), of the tracks of line set ``set_index`` that can be the
        nearest line of each point, for C spacings and P positions across the set.

        A point at p sees line j of `track_arrays` at ground range p + near − j·d, so its nearest line is
        the largest j with that range at least the near range: j = ⌊p/d⌋ (one more or less where float
        rounding or the swath's slack moves the edge); lines ⌊p/d⌋ − 2 … + 2, clipped to the set's lines,
        hold it.  The positions are computed as `track_arrays` computes them (the same to the bit).
        """
        line_set = self.line_sets(geometry)[set_index]
        spacing = np.asarray(spacing_m, dtype=float)[:, None]
        count = line_set.per_strip * lines_to_cover_array(line_set.extent_m(block), spacing[:, 0]) + line_set.extra
        j = np.floor(np.asarray(points_m, dtype=float)[None, :] / spacing)[None] + np.arange(-2.0, 3.0)[:, None, None]
        j = np.clip(j, 0.0, (count - 1.0)[None, :, None])
        return -geometry.near_range_m + j * spacing[None]
